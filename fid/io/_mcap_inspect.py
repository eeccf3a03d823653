"""What an MCAP log holds: channels, schemas, encodings, counts, time ranges, rates and the
numeric fields a signal can be read from (``fid inspect``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import printable
from ._mcap_decode import Unsupported, describe_fields, make_decoder, numeric_fields
from ._mcap_scan import Scan

__all__ = ["inspect_mcap", "format_inspect"]

#: Messages decoded per channel to list its numeric fields (the union, in order of appearance).
PROBES = 3


def inspect_mcap(path, *, recover: bool = False) -> dict:
    """A description of an MCAP file (JSON-ready).

    Every record is read front to back, so files without a summary or index work. Numeric
    fields are found by decoding each channel's first :data:`PROBES` messages. A truncated or
    corrupt file is a :class:`~fid.errors.DataError` unless ``recover``, which describes what
    could be read (``error`` says what stopped the scan).

    Parameters
    ----------
    path : str or os.PathLike
        The MCAP file.
    recover : bool, optional
        Describe what can be read of a truncated or corrupt file instead of refusing it.

    Returns
    -------
    dict
        ``path``, ``format``, ``size_bytes``, ``profile``, ``library``, ``messages``,
        ``schemas``, ``attachments``, ``metadata``, ``summary``, ``complete``, ``error``,
        ``recovered``, the first and last log time (ns) and ``channels``: per channel its
        ``topic``, ``schema``, ``message_encoding``, ``message_count``, log times, ``rate_hz``,
        ``jitter``, ``numeric_fields`` (dot paths) and ``decode_error``.

    Raises
    ------
    DataError
        Not an MCAP file, or truncated or corrupt without ``recover``.
    """
    path = Path(path)
    scan = Scan(path, recover=recover)
    per: dict[int, tuple[list, list]] = {}
    for m in scan.messages():
        st = per.get(m.channel_id)
        if st is None:
            st = per[m.channel_id] = ([], [])
        st[0].append(m.log_time)
        if len(st[1]) < PROBES:
            st[1].append(m.data)
    scan.raise_unless_recovering()
    channels = [_channel(scan, ch, *per.get(cid, ([], []))) for cid, ch in scan.channels.items()]
    channels.sort(key=lambda c: (c["topic"], c["id"]))
    orphans = sum(len(v[0]) for cid, v in per.items() if cid not in scan.channels)
    starts = [c["log_time_first_ns"] for c in channels if c["log_time_first_ns"] is not None]
    ends = [c["log_time_last_ns"] for c in channels if c["log_time_last_ns"] is not None]
    header = scan.header
    return {
        "path": str(path),
        "format": "mcap",
        "size_bytes": os.path.getsize(path),
        "profile": header.profile if header is not None else None,
        "library": header.library if header is not None else None,
        "messages": scan.n_messages,
        "messages_without_channel": orphans,
        "schemas": len(scan.schemas),
        "attachments": scan.n_attachments,
        "metadata": scan.n_metadata,
        "summary": scan.has_summary,
        "complete": scan.complete and scan.error is None,
        "error": scan.error,
        "recovered": bool(recover and scan.error is not None),
        "log_time_first_ns": min(starts) if starts else None,
        "log_time_last_ns": max(ends) if ends else None,
        "channels": channels,
    }


def _channel(scan: Scan, ch, logs: list, probes: list) -> dict:
    schema = scan.schema_of(ch)
    n = len(logs)
    t = np.sort(np.array(logs, dtype=np.uint64))  # read only when n ≥ 1
    rate = jitter = None
    if n >= 2 and t[-1] > t[0]:
        rate = (n - 1) / (float(t[-1] - t[0]) / 1e9)
        d = np.diff(t).astype(float)
        med = float(np.median(d))
        jitter = float(np.std(d) / med) if med > 0 else None
    fields, error = None, None
    if probes:
        try:
            dec = make_decoder(ch, schema)
            seen: dict[str, None] = {}
            for data in probes:
                for f in numeric_fields(dec(data)):
                    seen.setdefault(f, None)
            fields = list(seen)
        except Unsupported as exc:
            error = str(exc)
        except Exception as exc:  # a message that does not decode with its schema
            text = " ".join(str(exc).split())[:100] or type(exc).__name__
            error = f"cannot decode its messages: {text}"
    return {
        "id": ch.id,
        "topic": ch.topic,
        "schema": schema.name if schema is not None else None,
        "schema_encoding": schema.encoding if schema is not None else None,
        "message_encoding": ch.message_encoding,
        "message_count": n,
        "log_time_first_ns": int(t[0]) if n else None,
        "log_time_last_ns": int(t[-1]) if n else None,
        "rate_hz": rate,
        "jitter": jitter,
        "numeric_fields": fields,
        "decode_error": error,
    }


def _secs(ns) -> str:
    if ns is None:
        return "-"
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def _short(fields: list[str], shown: int = 12) -> str:
    return describe_fields(fields, limit=shown, more="; --json lists them all", none="(none)")


def format_inspect(doc: dict) -> str:
    """A readable table of :func:`inspect_mcap`'s result.

    Parameters
    ----------
    doc : dict
        What :func:`inspect_mcap` returned.

    Returns
    -------
    str
        A header line about the file, then one row per channel with its numeric fields
        (what ``fid inspect`` prints).
    """
    head = (
        f"{Path(doc['path']).name}: MCAP, profile {doc['profile'] or '(none)'!s}, library "
        f"{doc['library'] or '(none)'!s}; {doc['messages']} messages on "
        f"{len(doc['channels'])} channels, {doc['schemas']} schemas, {doc['attachments']} "
        f"attachments, {doc['metadata']} metadata records; "
        + ("summary present" if doc["summary"] else "no summary")
    )
    lines = [printable(head)]  # names, profile and library come from the file: escaped
    if doc["error"]:
        lines.append(printable(f"recovered: the file is truncated or corrupt ({doc['error']})"))
    if doc["log_time_first_ns"] is not None:
        span = (doc["log_time_last_ns"] - doc["log_time_first_ns"]) / 1e9
        lines.append(
            f"log time {_secs(doc['log_time_first_ns'])} to {_secs(doc['log_time_last_ns'])} s "
            f"({span:.9g} s)"
        )
    cols = ["topic", "schema", "encoding", "count", "first (s)", "last (s)", "rate (Hz)"]
    rows = []
    for c in doc["channels"]:
        if c["numeric_fields"] is not None:
            fields = _short(c["numeric_fields"])
        elif c["decode_error"]:
            fields = f"(cannot decode: {c['decode_error']})"
        else:
            fields = "(no messages)"
        rows.append(
            [
                printable(c["topic"]),
                printable(c["schema"] or "(none)"),
                printable(c["message_encoding"] or "(none)"),
                str(c["message_count"]),
                _secs(c["log_time_first_ns"]),
                _secs(c["log_time_last_ns"]),
                f"{c['rate_hz']:.6g}" if c["rate_hz"] is not None else "-",
                printable(fields),
            ]
        )
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(cols)]
    lines.append("")

    def row(values: list[str], last: str) -> str:
        cells = [v.ljust(w) for v, w in zip(values, widths, strict=True)]
        return "  ".join([*cells, last])

    lines.append(row(cols, "numeric fields"))
    lines.extend(row(r[:-1], r[-1]) for r in rows)
    if not rows:
        lines.append("(no channels)")
    return "\n".join(lines)
