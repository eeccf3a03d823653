"""What fid's two MCAP writers share: the library string, the JSON-schema draft, the Writer."""

from __future__ import annotations

__all__ = ["CHUNK_SIZE", "JSON_SCHEMA_DRAFT", "library", "mcap_writer"]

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
