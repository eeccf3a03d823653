"""The MCAP report of a run: JSON messages with jsonschema schemas, for Foxglove's plots."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ._atomic import atomic_file
from ._summary import summary_markdown

__all__ = ["write_report_mcap", "REPORT_TOPICS"]

REPORT_TOPICS = (
    "/fid/y_hat",
    "/fid/theta",
    "/fid/x_hat",
    "/fid/innovation",
    "/fid/summary",
    "/fid/u",
    "/fid/y",
)


def _schema(title: str, fields: list[str]) -> bytes:
    return json.dumps(
        {
            "title": title,
            "type": "object",
            "properties": {f: {"type": "number"} for f in fields},
            "required": list(fields),
        }
    ).encode()


def write_report_mcap(path: Path, doc: dict, cols: dict, *, force: bool) -> Path:
    """Write /fid/y_hat, /fid/theta, /fid/x_hat, /fid/innovation (one message per sample),
    /fid/summary (one message) and, for logs that were not MCAP, /fid/u and /fid/y.

    Log and publish times are the sample times in integer nanoseconds from the log's t0
    (clamped at 0: MCAP times are unsigned).
    """
    from mcap.writer import Writer

    t = np.asarray(cols["t"], dtype=float)
    t0 = doc["input"].get("t0") or 0.0
    stamps = np.round((t + max(t0, 0.0)) * 1e9).astype(np.int64)
    stamps = np.maximum(stamps, 0)
    groups: dict[str, dict[str, np.ndarray]] = {
        "/fid/y_hat": {
            k[len("y_hat_") :]: cols[k]
            for k in cols
            if k.startswith("y_hat_") and k != "y_hat_observer"
        },
        "/fid/theta": {k[len("theta_") :]: cols[k] for k in cols if k.startswith("theta_")},
        "/fid/x_hat": {
            k: cols[k] for k in cols if k.startswith("x_hat") and not k.startswith("x_hat_fixed")
        },
        "/fid/innovation": {"innovation": cols["innovation"]} if "innovation" in cols else {},
    }
    if doc["input"]["format"] != "mcap":
        groups["/fid/u"] = {"u": cols["u"]}
        groups["/fid/y"] = {"y": cols["y"]}
    groups = {k: v for k, v in groups.items() if v}
    with atomic_file(Path(path), force=force, kind="report") as tmp, open(tmp, "wb") as f:
        w = Writer(f)
        w.start(profile="", library=f"fid {doc['fid_version']}")
        channels = {}
        for topic, fields in groups.items():
            names = ["t", *fields]
            sid = w.register_schema(
                name=f"fid{topic.replace('/', '.')}",
                encoding="jsonschema",
                data=_schema(topic, names),
            )
            channels[topic] = (
                w.register_channel(topic=topic, message_encoding="json", schema_id=sid),
                list(fields),
            )
        sid = w.register_schema(
            name="fid.summary",
            encoding="jsonschema",
            data=json.dumps(
                {
                    "title": "/fid/summary",
                    "type": "object",
                    "properties": {"markdown": {"type": "string"}, "fit": {"type": "object"}},
                }
            ).encode(),
        )
        summary_ch = w.register_channel(
            topic="/fid/summary", message_encoding="json", schema_id=sid
        )
        w.add_message(
            summary_ch,
            log_time=int(stamps[0]),
            publish_time=int(stamps[0]),
            data=json.dumps({"markdown": summary_markdown(doc), "fit": doc}).encode(),
        )
        for topic, (cid, fields) in channels.items():
            arrays = [t] + [np.asarray(groups[topic][f], dtype=float) for f in fields]
            # %r of a float is its shortest round-trip repr, valid JSON for finite values
            fmt = "{" + ", ".join(f'"{name}": %r' for name in ("t", *fields)) + "}"
            rows = zip(*(a.tolist() for a in arrays), strict=True)
            add = w.add_message
            for k, (ts, row) in enumerate(zip(stamps.tolist(), rows, strict=True)):
                add(cid, log_time=ts, publish_time=ts, sequence=k, data=(fmt % row).encode())
        w.finish()
    return Path(path)
