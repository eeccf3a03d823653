"""What fid's two MCAP writers share: the library string, the JSON-schema draft, the writer."""

from __future__ import annotations

__all__ = ["CHUNK_SIZE", "JSON_SCHEMA_DRAFT", "bulk_writer", "library"]

# one draft for every jsonschema schema fid writes (ajv: Ajv2020; python: Draft202012Validator)
JSON_SCHEMA_DRAFT = "https://json-schema.org/draft/2020-12/schema"
# uncompressed bytes per chunk: zstd compresses better over larger chunks; an indexed reader
# decompresses one chunk at a time, so a few MiB stay cheap to seek in
CHUNK_SIZE = 4 * 1024 * 1024


def library() -> str:
    """The header's ``library``: ``fid/VERSION mcap-python/VERSION`` for both writers."""
    from mcap.writer import LIBRARY_IDENTIFIER

    from .._version import __version__

    return f"fid/{__version__} {LIBRARY_IDENTIFIER}"


def bulk_writer(f, *, profile: str = ""):
    """A :class:`~fid.report._mcap_bulk.BulkWriter` with the header's ``library``: zstd
    chunks of ``CHUNK_SIZE`` with every index (message indexes included: the spec makes them
    optional, but @mcap/core's McapIndexedReader, which Foxglove-lineage players take whenever
    the summary opens, refuses a chunk index without them) and CRCs."""
    from ._mcap_bulk import BulkWriter

    return BulkWriter(f, profile=profile, library=library(), chunk_size=CHUNK_SIZE)
