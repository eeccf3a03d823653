"""A front-to-back scan of an MCAP file: the pure-Python reference reader.

It needs no summary or index (it reads every record in order), checks chunk CRCs, and turns
every failure of the ``mcap`` library — bad magic, a truncated record, a chunk that does not
decompress or fails its CRC — into one description. With ``recover`` the scan keeps what it
read before the failure (and skips chunks that are damaged in themselves); without it the
caller raises :class:`~fid.errors.DataError` offering ``--recover``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import DataError

if TYPE_CHECKING:  # mcap is imported where it is used
    from mcap.records import Header, McapRecord, Statistics

__all__ = ["MAGIC", "Scan", "check_mcap_file"]

MAGIC = b"\x89MCAP0\r\n"


def check_mcap_file(path: Path) -> None:
    """Exists, is a file and starts with the MCAP magic bytes — else DataError."""
    if not path.exists():
        raise DataError(f"input {str(path)!r} does not exist")
    if not path.is_file():
        raise DataError(f"input {str(path)!r} is not a file")
    with open(path, "rb") as f:
        head = f.read(200)
    if head[: len(MAGIC)] != MAGIC:
        if head.startswith(b"version https://git-lfs"):
            raise DataError(
                f"{path.name} is not an MCAP file but a Git LFS pointer to one "
                "(fetch the data with git lfs pull)"
            )
        what = "it is empty" if not head else f"it starts with {head[:8]!r}"
        raise DataError(
            f"{path.name} is not an MCAP file: expected the magic bytes {MAGIC!r}, {what}"
        )


class Scan:
    """One pass over the records of an MCAP file.

    Iterate :meth:`messages` for the Message records; schemas, channels and the file-level
    records are collected on the way (``schemas``, ``channels``, ``header``, counts).
    """

    def __init__(self, path, *, recover: bool = False) -> None:
        self.path = Path(path)
        self.recover = recover
        self.header: Header | None = None
        self.schemas: dict = {}
        self.channels: dict = {}
        self.statistics: Statistics | None = None
        self.n_messages = 0
        self.n_attachments = 0
        self.n_metadata = 0
        self.n_bad_chunks = 0
        self.has_summary = False
        self.complete = False
        self.error: str | None = None

    def messages(self) -> Iterator:
        from mcap.records import (
            Attachment,
            Channel,
            Chunk,
            ChunkIndex,
            Footer,
            Header,
            Message,
            Metadata,
            Schema,
            Statistics,
        )
        from mcap.stream_reader import StreamReader, breakup_chunk

        check_mcap_file(self.path)
        size = os.path.getsize(self.path)
        saw_footer = False
        with open(self.path, "rb") as f:
            records = StreamReader(f, emit_chunks=True, record_size_limit=size).records
            while True:
                try:
                    rec = next(records)
                except StopIteration:
                    self.complete = saw_footer
                    break
                except Exception as exc:  # mcap raises EndOfFile, struct.error, McapError …
                    self.error = _describe(exc, self.n_messages)
                    break
                batch: Sequence[McapRecord] = (rec,)
                if isinstance(rec, Chunk):
                    try:
                        batch = breakup_chunk(rec, validate_crc=True)
                    except Exception as exc:
                        self.n_bad_chunks += 1
                        if self.error is None:
                            self.error = _describe(exc, self.n_messages, chunk=True)
                        if self.recover:
                            continue
                        break
                # records inside a chunk and at the top level go through the same dispatch
                for r in batch:
                    if isinstance(r, Message):
                        self.n_messages += 1
                        yield r
                    elif isinstance(r, Channel):
                        self.channels.setdefault(r.id, r)
                    elif isinstance(r, Schema):
                        self.schemas.setdefault(r.id, r)
                    elif isinstance(r, Header):
                        self.header = r
                    elif isinstance(r, Attachment):
                        self.n_attachments += 1
                    elif isinstance(r, Metadata):
                        self.n_metadata += 1
                    elif isinstance(r, Statistics):
                        self.statistics = r
                        self.has_summary = True
                    elif isinstance(r, ChunkIndex):
                        self.has_summary = True
                    elif isinstance(r, Footer):
                        saw_footer = True
                        self.has_summary = self.has_summary or r.summary_start != 0
        if not self.complete and self.error is None:
            self.error = "it ends without a footer (truncated)"

    def schema_of(self, channel):
        return self.schemas.get(channel.schema_id) if channel.schema_id else None

    def damaged(self) -> bool:
        return self.error is not None

    def raise_unless_recovering(self) -> None:
        """DataError for a damaged file, unless ``recover``."""
        if self.error is not None and not self.recover:
            raise DataError(
                f"{self.path.name} is truncated or corrupt: {self.error}; pass --recover to "
                f"use the messages that can be read ({self.n_messages} before the damage)"
            )

    def recovery_note(self) -> str | None:
        if self.error is None:
            return None
        return (
            f"--recover: {self.path.name} is truncated or corrupt ({self.error}); "
            f"read {self.n_messages} messages"
            + (f", skipped {self.n_bad_chunks} damaged chunks" if self.n_bad_chunks else "")
        )


def _describe(exc: BaseException, n_read: int, chunk: bool = False) -> str:
    """One line saying what went wrong, from the mcap library's exception."""
    name = type(exc).__name__
    text = " ".join(str(exc).split())
    if name == "EndOfFile" or (name == "error" and "unpack" in text):
        return f"it ends part-way through a record after {n_read} messages"
    if name == "InvalidMagic":
        return "the magic bytes after the footer are missing or wrong"
    if name == "CRCValidationError":
        return f"a chunk after {n_read} messages fails its CRC check"
    if name == "RecordLengthLimitExceeded":
        return f"a record after {n_read} messages claims more bytes than the file holds"
    if chunk:
        return f"a chunk after {n_read} messages cannot be read ({name}: {text or 'no detail'})"
    return f"a record after {n_read} messages cannot be read ({name}: {text or 'no detail'})"
