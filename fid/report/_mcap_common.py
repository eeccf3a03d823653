"""What fid's two MCAP writers share: the library string, the JSON-schema draft, the Writer."""

from __future__ import annotations

import contextlib
import threading

__all__ = ["CHUNK_SIZE", "JSON_SCHEMA_DRAFT", "dense_zstd", "library", "mcap_writer"]

# one draft for every jsonschema schema fid writes (ajv: Ajv2020; python: Draft202012Validator)
JSON_SCHEMA_DRAFT = "https://json-schema.org/draft/2020-12/schema"
# uncompressed bytes per chunk: zstd compresses better over larger chunks; an indexed reader
# decompresses one chunk at a time, so a few MiB stay cheap to seek in
CHUNK_SIZE = 4 * 1024 * 1024


def library() -> str:
    """The header's ``library``: ``fid/VERSION mcap-python/VERSION`` for both writers."""
    from mcap.writer import LIBRARY_IDENTIFIER

    from .. import __version__

    return f"fid/{__version__} {LIBRARY_IDENTIFIER}"


_DENSE = threading.local()


class _Zstd:
    """Stands in for the ``zstandard`` module inside ``mcap.writer``, whose one call is
    ``zstandard.compress(chunk)``: inside :func:`dense_zstd` (this thread only) a chunk is
    compressed with optimal parsing and 3-byte matches, otherwise as zstandard does.

    mcap's Writer has no compression-level setting. The dense parameters matter for float
    arrays: on report.mcap's blocks at 1e5 samples (11.6 MB of floats) zstd's default level
    gives 10.15 MB, these 9.28 MB in 0.42 s of CPU; level 19 gives about 9.1 MB in ~6 s, and
    the same parameters with 4-byte matches 9.8 MB (the gain is the 3-byte matches of the
    optimal parser, on the sign, exponent and leading mantissa bytes of smooth series).
    """

    def __init__(self, module):
        self._zstd = module
        self._params = module.ZstdCompressionParameters(
            compression_level=19,
            strategy=module.STRATEGY_BTOPT,
            min_match=3,
            search_log=1,
            window_log=15,
            chain_log=12,
            hash_log=15,
        )

    def compress(self, data: bytes) -> bytes:
        if getattr(_DENSE, "on", False):
            # a compressor per chunk: ZstdCompressor objects are not thread-safe
            return self._zstd.ZstdCompressor(compression_params=self._params).compress(data)
        return self._zstd.compress(data)


@contextlib.contextmanager
def dense_zstd():
    """mcap Writers in this block (this thread) compress their chunks with :class:`_Zstd`'s
    dense parameters. The output is ordinary zstd, read by every zstd decoder."""
    import mcap.writer as mw

    if not isinstance(mw.zstandard, _Zstd) and mw.zstandard is not None:
        mw.zstandard = _Zstd(mw.zstandard)  # type: ignore[assignment]
    before = getattr(_DENSE, "on", False)
    _DENSE.on = True
    try:
        yield
    finally:
        _DENSE.on = before


def mcap_writer(f, *, profile: str = ""):
    """An mcap Writer: zstd chunks with every index, message indexes included. The spec makes
    them optional, but the official indexed readers (@mcap/core's McapIndexedReader, which
    Foxglove-lineage players take whenever the summary opens) refuse a chunk index without
    them."""
    from mcap.writer import CompressionType, IndexType, Writer

    w = Writer(
        f, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD, index_types=IndexType.ALL
    )
    w.start(profile=profile, library=library())
    return w
