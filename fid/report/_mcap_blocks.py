"""report.mcap's ``/fid/signals``: blocks of samples as ROS 2 CDR messages of arrays.

One message holds ``BLOCK`` consecutive samples of every series, one ``float64[]`` (or
``float32[]``) field per series, named after its column in signals.parquet. Wide messages are
what makes the file small: per-sample messages cost a 31-byte record and a 16-byte message
index entry each (the index is not compressed), and zstd compresses a run of one series'
float64 values better than rows of unlike values. CDR is decoded by every Foxglove-lineage
reader (the ros2msg schema is in the file); the arrays are little-endian IEEE floats, so the
values read back bit for bit, NaN and ±inf included.

Foxglove plots a series of these messages with the Plot panel's X-axis "Message path"
(``/fid/signals.t[:]``), Y ``/fid/signals.y_hat_rls[:]``, time range "All".
"""

from __future__ import annotations

import re
import struct

import numpy as np

__all__ = ["BLOCK", "SCHEMA_NAME", "cdr_block", "ros2msg_schema", "signal_fields"]

BLOCK = 1000  # samples per message: ~120 kB, a few dozen messages per 4 MiB chunk
SCHEMA_NAME = "fid_msgs/msg/Signals"
# display-only series derived from stored ones (the innovation is y − x̂1: fid's observer
# has ŷ = x̂1), written as float32: half the bytes, and a plot cannot show the difference
FLOAT32 = frozenset({"innovation"})
_FIELD = re.compile(r"^[a-z][a-z0-9_]*$")  # a ROS 2 field name
_CDR_LE = b"\x00\x01\x00\x00"  # encapsulation header: plain CDR, little-endian


def signal_fields(doc: dict, cols: dict) -> dict[str, str]:
    """The fields of a /fid/signals message, in order: field name → signals column.

    ``t`` (s from the log's start); ``u`` and ``y`` unless the log is MCAP (it holds them
    already, and the report opens beside it), with a several-input log's ``u2 …``;
    ``y_hat_METHOD`` of each estimate and each input's share ``y_uI_METHOD`` of it;
    ``theta_NAME`` (the recursive estimate θ̂(t)); ``x_hatI`` (the observer's states);
    ``innovation``. A field is named after its column (lowercase, ``[a-z0-9_]``).
    """
    names = ["t"] if doc["input"]["format"] == "mcap" else ["t", "u", "y"]
    if doc["input"]["format"] != "mcap":  # several inputs: u2, u3 … (u is the first)
        names += [k for k in cols if re.fullmatch(r"u\d+", k)]
    for m in doc["estimates"]:
        names.append(f"y_hat_{m.replace('-', '_')}")
    names += [k for k in cols if re.fullmatch(r"y_u\d+_\w+", k)]  # each input's share of ŷ
    names += [k for k in cols if k.startswith("theta_")]
    names += [k for k in cols if re.fullmatch(r"x_hat\d+", k)]
    names.append("innovation")
    out: dict[str, str] = {}
    for col in names:
        if col not in cols:
            continue
        field = re.sub(r"[^a-z0-9_]", "_", col.lower())
        if not _FIELD.match(field) or field in out:
            field = f"s{len(out)}_{field}"  # never happens with fid's own column names
        out[field] = col
    return out


def ros2msg_schema(fields: dict[str, str]) -> bytes:
    """The ros2msg definition of the block message."""
    lines = [
        f"# {SCHEMA_NAME}: {BLOCK} consecutive samples (fewer in the last message) of the",
        "# run's series, one array per series named after its signals.parquet column;",
        "# t in s from the log's start. float32: display-only series derived from others.",
    ]
    lines += [f"{'float32' if f in FLOAT32 else 'float64'}[] {f}" for f in fields]
    return ("\n".join(lines) + "\n").encode()


def cdr_block(fields: dict[str, str], cols: dict, rows: slice) -> bytes:
    """One message: the CDR encoding of every field's values over ``rows``.

    Each array is a uint32 count aligned to 4, then its elements aligned to their size
    (alignment is counted from the end of the 4-byte encapsulation header).
    """
    parts, pos = [_CDR_LE], 0
    for f, col in fields.items():
        dtype = "<f4" if f in FLOAT32 else "<f8"
        size = np.dtype(dtype).itemsize
        v = np.asarray(cols[col][rows], dtype=float).astype(dtype)
        pad = -pos % 4
        head = b"\x00" * pad + struct.pack("<I", v.size)
        pos += len(head)
        head += b"\x00" * (-pos % size)
        pos = (pos + (-pos % size)) + v.nbytes
        parts += [head, v.tobytes()]
    return b"".join(parts)
