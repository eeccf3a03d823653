"""Byte-level integrity of an MCAP file before the Rust fast path may read it.

rerun-sdk 0.41's MCAP reader neither stops on a chunk that fails its CRC (it logs the failure
and hands back what it decoded) nor always returns on damaged compressed data: one flipped byte
in a zstd chunk of a 6 MB file made it spin for more than ten minutes. So the fast path reads
only files that pass this check, and everything else goes to the Python reader, which refuses
damage with exit 4 (or recovers what it can with ``--recover``).

The check walks the top-level records from the magic to the footer (they must tile the file),
decompresses every chunk and compares its CRC-32 and size with those the chunk declares, and
checks the data-section and summary CRCs where the writer gave them. A chunk without a CRC
(``uncompressed_crc = 0``) cannot be checked, so such a file is not read by the fast path either.
It costs one pass over the file (about 10 ms per MB of zstd chunks).
"""

from __future__ import annotations

import mmap
import struct
import zlib
from pathlib import Path

__all__ = ["verify_mcap"]

_MAGIC = b"\x89MCAP0\r\n"
_OP_FOOTER, _OP_CHUNK, _OP_DATA_END = 0x02, 0x06, 0x0F


def verify_mcap(path: Path) -> str | None:
    """None when every chunk and CRC checks out, else one line saying why not."""
    with open(path, "rb") as f:
        size = f.seek(0, 2)
        if size < 2 * len(_MAGIC) + 9:
            return "the file is too short to be a complete MCAP file"
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            return _walk(memoryview(mm), size)


def _walk(buf: memoryview, size: int) -> str | None:
    if bytes(buf[: len(_MAGIC)]) != _MAGIC or bytes(buf[size - len(_MAGIC) :]) != _MAGIC:
        return "the magic bytes at the start or end are missing"
    pos, n_chunks = len(_MAGIC), 0
    try:
        while True:
            if pos + 9 > size:
                return f"a record header at byte {pos} runs past the end of the file"
            op = buf[pos]
            (length,) = struct.unpack_from("<Q", buf, pos + 1)
            body = pos + 9
            end = body + length
            if end > size:
                return f"a record at byte {pos} claims {length} bytes; the file holds fewer"
            if op == _OP_CHUNK:
                reason = _check_chunk(buf[body:end], pos)
                if reason:
                    return reason
                n_chunks += 1
            elif op == _OP_DATA_END and length >= 4:
                (crc,) = struct.unpack_from("<I", buf, body)
                if crc and zlib.crc32(buf[:pos]) != crc:
                    return "the data section fails its CRC check"
            elif op == _OP_FOOTER:
                if end + len(_MAGIC) != size or length < 20:
                    return "the footer is not where the file ends"
                summary_start, _, summary_crc = struct.unpack_from("<QQI", buf, body)
                if summary_crc and summary_start:
                    if summary_start > pos:
                        return "the footer points to a summary beyond it"
                    if zlib.crc32(buf[summary_start : body + 16]) != summary_crc:
                        return "the summary section fails its CRC check"
                return None
            pos = end
    except (struct.error, ValueError, IndexError) as exc:
        return f"a record at byte {pos} cannot be parsed ({type(exc).__name__})"


def _check_chunk(rec: memoryview, at: int) -> str | None:
    # start u64, end u64, uncompressed_size u64, uncompressed_crc u32, compression str,
    # records (u64 length + bytes)
    _, _, usize, crc, clen = struct.unpack_from("<QQQII", rec, 0)
    comp = bytes(rec[32 : 32 + clen]).decode("ascii", "replace")
    (rlen,) = struct.unpack_from("<Q", rec, 32 + clen)
    start = 40 + clen
    if start + rlen > len(rec):
        return f"the chunk at byte {at} claims more bytes than it holds"
    data = rec[start : start + rlen]
    if crc == 0:
        return f"the chunk at byte {at} has no CRC to check it by"
    raw: bytes | memoryview
    try:
        if comp == "":
            raw = data
        elif comp == "zstd":
            import zstandard

            raw = zstandard.ZstdDecompressor().decompress(data, max_output_size=usize)
        elif comp == "lz4":
            import lz4.frame

            raw = lz4.frame.decompress(bytes(data))
        else:
            return f"the chunk at byte {at} uses compression {comp!r}"
    except Exception as exc:  # zstd.ZstdError, RuntimeError from lz4 …
        return f"the chunk at byte {at} does not decompress ({type(exc).__name__})"
    if len(raw) != usize:
        return f"the chunk at byte {at} decompresses to {len(raw)} bytes, not {usize}"
    if zlib.crc32(raw) != crc:
        return f"the chunk at byte {at} fails its CRC check"
    return None
