"""report.mcap's ``/fid/signals``: one ROS 2 CDR message per sample, logged at its time.

A message holds sample i of every series, one ``float64`` (or ``float32``) field per series,
named after its column in signals.parquet; its log and publish time are the sample's time.
That is the layout Foxglove's Plot panel (a field against the message's time), PlotJuggler
and ``mcap cat`` read as they are: ``/fid/signals.y_hat_rls`` plots against log time with the
panel's defaults. CDR is decoded by every Foxglove-lineage reader (the ros2msg schema is in
the file); the fields are little-endian IEEE floats, so the values read back bit for bit, NaN
and ±inf included. Every message has the same size, so the whole topic is one (N, L) byte
array (:func:`cdr_rows`), written by ``_mcap_bulk``.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..record import FitRecord

__all__ = ["SCHEMA_NAME", "cdr_rows", "ros2msg_schema", "signal_fields"]

SCHEMA_NAME = "fid_msgs/msg/Signals"
# display-only series derived from stored ones (the innovation is y − x̂1: fid's observer
# has ŷ = x̂1), written as float32: half the bytes, and a plot cannot show the difference
FLOAT32 = frozenset({"innovation"})
_FIELD = re.compile(r"^[a-z][a-z0-9_]*$")  # a ROS 2 field name
_CDR_LE = b"\x00\x01\x00\x00"  # encapsulation header: plain CDR, little-endian


def signal_fields(doc: FitRecord, cols: dict) -> dict[str, str]:
    """The fields of a /fid/signals message, in order: field name → signals column.

    ``u`` and ``y`` unless the log is MCAP (it holds them already, and the report opens beside
    it), with a several-input log's ``u2 …``;
    ``y_hat_METHOD`` of each estimate and each input's share ``y_uI_METHOD`` of it;
    ``theta_NAME`` (the recursive estimate θ̂(t)); ``x_hatI`` (the observer's states);
    ``innovation`` (float32, last). A field is named after its column (lowercase,
    ``[a-z0-9_]``). The time is the message's log time, not a field.
    """
    names = [] if doc.input.format == "mcap" else ["u", "y"]
    if doc.input.format != "mcap":  # several inputs: u2, u3 … (u is the first)
        names += [k for k in cols if re.fullmatch(r"u\d+", k)]
    for m in doc.estimates:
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


def _ordered(fields: dict[str, str]) -> list[str]:
    # the float64 fields first: each is then 8-aligned without padding, the float32 ones 4-aligned
    return [f for f in fields if f not in FLOAT32] + [f for f in fields if f in FLOAT32]


def ros2msg_schema(fields: dict[str, str]) -> bytes:
    """The ros2msg definition of a /fid/signals message (float64 fields, then float32)."""
    lines = [
        f"# {SCHEMA_NAME}: one sample of the run's series, logged at the sample's time;",
        "# one field per series, named after its signals.parquet column.",
        "# float32: display-only series derived from others.",
    ]
    lines += [f"{'float32' if f in FLOAT32 else 'float64'} {f}" for f in _ordered(fields)]
    return ("\n".join(lines) + "\n").encode()


def cdr_rows(fields: dict[str, str], cols: dict) -> np.ndarray:
    """Every message of /fid/signals: row i is the CDR encoding of sample i, shape (N, L).

    The 4-byte encapsulation header, then the float64 fields (8-aligned: alignment counts from
    the end of the header) and the float32 ones, in :func:`ros2msg_schema`'s order.
    """
    order = _ordered(fields)
    dtype = np.dtype([("head", "V4")] + [(f, "<f4" if f in FLOAT32 else "<f8") for f in order])
    n = len(np.asarray(cols["t"]))
    rows = np.zeros(n, dtype=dtype)
    rows["head"] = np.void(_CDR_LE)
    for f in order:
        rows[f] = np.asarray(cols[fields[f]], dtype=float)
    return rows.view(np.uint8).reshape(n, dtype.itemsize)
