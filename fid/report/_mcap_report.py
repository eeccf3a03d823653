"""The MCAP report of a run: JSON messages with jsonschema schemas, for Foxglove's plots."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

from ._atomic import atomic_file
from ._bode import FREQUENCY_SCHEMA, bode_messages
from ._doc import (
    alpha_info,
    contribution_series,
    extra_input_series,
    residual_summary,
    validation_text,
)
from ._mcap_common import JSON_SCHEMA_DRAFT, mcap_writer
from ._summary import summary_markdown

__all__ = ["write_report_mcap", "REPORT_TOPICS", "VALIDATION_TOPICS"]

# /fid/signals: one message per sample with every series (Foxglove plots nested fields by
# message path, /fid/signals.y_hat.rls); /fid/summary: one message
REPORT_TOPICS = ("/fid/signals", "/fid/summary")
# one message per estimate with a residual test; one α-search message when α was searched
VALIDATION_TOPICS = ("/fid/residual_test", "/fid/alpha_profile")

_NUM = {"type": ["number", "null"]}
_INT = {"type": ["integer", "null"]}
_STR = {"type": ["string", "null"]}
_BOOL = {"type": ["boolean", "null"]}
_NUMS = {"type": "array", "items": {"type": ["number", "null"]}}
_INTS = {"type": "array", "items": {"type": "integer"}}

SUMMARY_SCHEMA = {
    "$schema": JSON_SCHEMA_DRAFT,
    "title": "/fid/summary",
    "type": "object",
    "properties": {
        "markdown": {"type": "string"},
        "fit": {"type": "object"},
        "validation": {
            "type": "object",
            "properties": {
                "selected": _STR,
                "selection_reason": _STR,
                "fit_percent": _NUM,
                "validation_fit_percent": _NUM,
                "validation": {"type": "string"},
                "residual_test_passed": _BOOL,
                "residual_test_on": _STR,
                "residual_test": _STR,
                "alpha_mode": {"type": "string"},
                "alpha": _NUM,
                "std_alpha": _NUM,
                "n": {"type": "integer"},
                "m": {"type": "integer"},
                "order_searched": {"type": "boolean"},
                "sampling_uniform": {"type": "boolean"},
            },
        },
    },
    "required": ["markdown", "fit"],
}

RESIDUAL_TEST_SCHEMA = {
    "$schema": JSON_SCHEMA_DRAFT,
    "title": "/fid/residual_test",
    "description": "the residual whiteness and input-independence test of one estimate: "
    "autocorrelation of e = y - y_hat at auto_lags, cross-correlation of e with u at "
    "cross_lags (> 0: e lags u), their per-lag and peak (Bonferroni) bounds",
    "type": "object",
    "properties": {
        "method": {"type": "string"},
        "selected": {"type": "boolean"},
        "on": {"type": "string", "enum": ["validation", "estimation"]},
        "passed": {"type": "boolean"},
        "white": {"type": "boolean"},
        "independent": {"type": "boolean"},
        "summary": {"type": "string"},
        "lags": _INT,
        "level": _NUM,
        "n_samples": _INT,
        "auto_lags": _INTS,
        "auto": _NUMS,
        "auto_bound": _NUM,
        "auto_peak_bound": _NUM,
        "auto_outside": _INT,
        "max_allowed_auto": _INT,
        "cross_lags": _INTS,
        "cross": _NUMS,
        "cross_bound": _NUM,
        "cross_peak_bound": _NUM,
        "cross_outside": _INT,
        "max_allowed_cross": _INT,
    },
    "required": ["method", "passed", "white", "independent", "auto_lags", "auto", "cross_lags"]
    + ["cross"],
}

ALPHA_SCHEMA = {
    "$schema": JSON_SCHEMA_DRAFT,
    "title": "/fid/alpha_profile",
    "description": "the alpha search: the output-error mean square at each evaluated alpha "
    "(sorted), the estimate, its std and 95 % interval, corr(alpha, a1)",
    "type": "object",
    "properties": {
        "alpha": _NUMS,
        "mean_square_error": _NUMS,
        "estimate": _NUM,
        "std": _NUM,
        "ci95": {"type": ["array", "null"], "items": {"type": "number"}},
        "corr_a1": _NUM,
        "hit_bound": _STR,
        "evaluations": _INT,
        "note": _STR,
    },
    "required": ["alpha", "mean_square_error", "estimate"],
}


def _validation_summary(doc: dict) -> dict:
    """The validation facts of the run in one flat object (all of fit.json is in ``fit``)."""
    mt = doc.get("metrics") or {}
    sel = doc.get("selected")
    est = (doc["estimates"].get(sel) or {}) if sel else {}
    rs = residual_summary(doc)
    a = alpha_info(doc)
    s_a = est.get("std_alpha")
    return {
        "selected": sel,
        "selection_reason": doc.get("selection_reason"),
        "fit_percent": mt.get("fit_percent"),
        "validation_fit_percent": mt.get("validation_fit_percent"),
        "validation": validation_text(doc),
        "residual_test_passed": None if not rs else bool(rs[1].get("passed")),
        "residual_test_on": None if not rs else rs[1].get("on"),
        "residual_test": None if not rs else rs[1].get("summary"),
        "alpha_mode": a.get("mode", "given"),
        "alpha": doc["structure"]["alpha"],
        "std_alpha": a.get("std") if s_a is None else s_a,
        "n": doc["structure"]["n"],
        "m": doc["structure"]["m"],
        "order_searched": doc.get("structure_search") is not None,
        "sampling_uniform": bool((doc.get("sampling") or {}).get("uniform", True)),
    }


def _residual_messages(doc: dict) -> list[dict]:
    on = "validation" if doc.get("validation") else "estimation"
    out = []
    for method, est in doc["estimates"].items():
        rt = est.get("residual_test")
        if not rt:
            continue
        auto, cross = list(rt.get("auto") or []), list(rt.get("cross") or [])
        m = {
            "method": method,
            "selected": method == doc.get("selected"),
            "on": on,
            "passed": bool(rt.get("passed")),
            "white": bool(rt.get("white")),
            "independent": bool(rt.get("independent")),
            "summary": str(rt.get("summary", "")),
            "auto_lags": list(range(len(auto))),
            "auto": auto,
            "cross_lags": [int(v) for v in rt.get("cross_lags") or []]
            or [k - (len(cross) - 1) // 2 for k in range(len(cross))],
            "cross": cross,
        }
        for k in RESIDUAL_TEST_SCHEMA["properties"]:
            if k not in m and k in rt:
                m[k] = rt[k]
        out.append(m)
    return out


def _alpha_message(doc: dict) -> dict | None:
    a = alpha_info(doc)
    prof = sorted((p for p in a.get("profile") or [] if p and len(p) == 2), key=lambda p: p[0])
    if a.get("mode") != "auto":
        return None
    return {
        "alpha": [p[0] for p in prof],
        "mean_square_error": [p[1] for p in prof],
        "estimate": a.get("estimate"),
        "std": a.get("std"),
        "ci95": a.get("ci95"),
        "corr_a1": a.get("corr_a1"),
        "hit_bound": a.get("hit_bound"),
        "evaluations": a.get("evaluations"),
        "note": a.get("note"),
    }


_NUMBER = {"type": ["number", "null"]}


def signal_groups(doc: dict, cols: dict) -> dict[str, object]:
    """The fields of a /fid/signals message: a name → signals column, or a name → {field →
    column} for the nested groups (``y_hat`` per method, ``theta``, ``x_hat``)."""
    fields: dict[str, object] = {"t": "t"}
    if doc["input"]["format"] != "mcap":
        # an MCAP log holds u and y already; the report opens beside it in Foxglove
        fields["u"], fields["y"] = "u", "y"
        fields.update({c: c for _, c in extra_input_series(doc, cols)})  # u2 … (several inputs)
    groups = {
        "y_hat": {
            m: f"y_hat_{m.replace('-', '_')}"
            for m in doc["estimates"]
            if f"y_hat_{m.replace('-', '_')}" in cols
        },
        "theta": {k[len("theta_") :]: k for k in cols if k.startswith("theta_")},
        "x_hat": {k: k for k in cols if k.startswith("x_hat") and not k.startswith("x_hat_fixed")},
        # several inputs: each input's share N_i/D u_i of the selected ŷ, by input (u1, u2 …)
        "y_contribution": {c.split("_")[1]: c for _, c in contribution_series(doc, cols)},
    }
    fields.update({k: v for k, v in groups.items() if v})
    if "innovation" in cols:
        fields["innovation"] = "innovation"
    return fields


def _signals_schema(fields: dict) -> bytes:
    props: dict[str, object] = {}
    for name, col in fields.items():
        if isinstance(col, dict):
            props[name] = {
                "type": "object",
                "properties": {k: _NUMBER for k in col},
                "required": list(col),
            }
        else:
            props[name] = _NUMBER
    doc = {
        "$schema": JSON_SCHEMA_DRAFT,
        "title": "fid.signals",
        "description": "one sample of the run: t in s from the log's start, the input u and "
        "output y (logs that were not MCAP), the simulated output y_hat of each estimate, the "
        "recursive estimate theta(t), the observer's states x_hat and its innovation y - y_hat; "
        "null where a value is not finite",
        "type": "object",
        "properties": props,
        "required": list(fields),
    }
    return json.dumps(doc).encode()


def _key(name: str) -> bytes:
    """A JSON object key, quoted and escaped, with % doubled for the %-format."""
    return json.dumps(name).replace("%", "%%").encode()


def _signal_messages(fields: dict, cols: dict, rows: slice) -> list[bytes]:
    """The /fid/signals messages of ``rows``. orjson writes the numbers: the shortest
    round-trip repr of each float64 (what ``repr`` gives), null where not finite, ten times
    faster than ``repr`` one value at a time."""
    import orjson

    parts, columns = [], []
    for name, col in fields.items():
        if isinstance(col, dict):
            inner = b", ".join(_key(k) + b": %s" for k in col)
            parts.append(_key(name) + b": {" + inner + b"}")
            columns += list(col.values())
        else:
            parts.append(_key(name) + b": %s")
            columns.append(col)
    fmt = b"{" + b", ".join(parts) + b"}"
    block = np.column_stack([np.asarray(cols[c][rows], dtype=float) for c in columns])
    text = orjson.dumps(block, option=orjson.OPT_SERIALIZE_NUMPY)  # [[a,b,…],[…],…]
    return [fmt % tuple(row.split(b",")) for row in text[2:-2].split(b"],[")]


_HEAD = struct.Struct("<BQHIQQ")  # a Message record: opcode, length, channel, sequence, times


def _add_messages(w, channel: int, times: list[int], datas: list[bytes], first_seq: int):
    """Add messages of one channel as the mcap Writer would, a block at a time.

    ``Writer.add_message`` costs ~7 µs a message in Python (a Message object, five packed
    writes, the index). When the Writer's chunk builder is where mcap 1.x keeps it, the
    records are packed here in one pass and appended to the open chunk with their message
    index entries and statistics; otherwise (another mcap) ``add_message`` is called."""
    cb = getattr(w, "_Writer__chunk_builder", None)
    stats = getattr(w, "_Writer__statistics", None)
    finalize = getattr(w, "_Writer__maybe_finalize_chunk", None)
    fast = all(
        hasattr(o, a)
        for o, a in (
            (cb, "record_writer"),
            (cb, "message_indices"),
            (cb, "num_messages"),
            (stats, "channel_message_counts"),
        )
    )
    if not fast or cb is None or stats is None or finalize is None:
        for k, (ts, data) in enumerate(zip(times, datas, strict=True), first_seq):
            w.add_message(channel, log_time=ts, publish_time=ts, sequence=k, data=data)
        return
    from mcap.records import MessageIndex

    step = 2000
    for start in range(0, len(datas), step):
        ts_block, data_block = times[start : start + step], datas[start : start + step]
        records = [
            _HEAD.pack(5, 22 + len(d), channel, first_seq + start + k, t, t) + d
            for k, (t, d) in enumerate(zip(ts_block, data_block, strict=True))
        ]
        base = cb.count
        offsets = np.cumsum([0] + [len(r) for r in records[:-1]]) + base
        cb.record_writer.write(b"".join(records))
        index = cb.message_indices.get(channel)
        if index is None:
            index = cb.message_indices[channel] = MessageIndex(channel_id=channel, records=[])
        index.records.extend(zip(ts_block, offsets.tolist(), strict=True))
        lo, hi = min(ts_block), max(ts_block)
        if cb.num_messages == 0:
            cb.message_start_time = lo
        cb.message_start_time = min(cb.message_start_time, lo)
        cb.message_end_time = max(cb.message_end_time, hi)
        cb.num_messages += len(records)
        if stats.message_count == 0:
            stats.message_start_time = lo
        stats.message_start_time = min(stats.message_start_time, lo)
        stats.message_end_time = max(stats.message_end_time, hi)
        stats.channel_message_counts[channel] += len(records)
        stats.message_count += len(records)
        finalize()


def write_report_mcap(path: Path, doc: dict, cols: dict, *, force: bool, progress=None) -> Path:
    """Write /fid/signals (one message per sample, see ``signal_groups``), /fid/summary (one
    message: markdown, the whole fit.json, a flat ``validation`` object), /fid/residual_test
    (one message per estimate that has a residual test) and /fid/alpha_profile (one message,
    when α was searched).

    Log and publish times are the sample times in integer nanoseconds from the log's t0
    (clamped at 0: MCAP times are unsigned). ``progress(done, total)`` is called as samples
    are written.
    """
    t = np.asarray(cols["t"], dtype=float)
    t0 = doc["input"].get("t0") or 0.0
    stamps = np.round((t + max(t0, 0.0)) * 1e9).astype(np.int64)
    stamps = np.maximum(stamps, 0)
    fields = signal_groups(doc, cols)
    tick = progress or (lambda done, total: None)
    with atomic_file(Path(path), force=force, kind="report") as tmp, open(tmp, "wb") as f:
        w = mcap_writer(f)
        sid = w.register_schema(
            name="fid.signals", encoding="jsonschema", data=_signals_schema(fields)
        )
        signals = w.register_channel(topic="/fid/signals", message_encoding="json", schema_id=sid)
        single = [
            (
                "/fid/summary",
                SUMMARY_SCHEMA,
                [
                    {
                        "markdown": summary_markdown(doc),
                        "fit": doc,
                        "validation": _validation_summary(doc),
                    }
                ],
            ),
            ("/fid/residual_test", RESIDUAL_TEST_SCHEMA, _residual_messages(doc)),
            ("/fid/alpha_profile", ALPHA_SCHEMA, [m for m in [_alpha_message(doc)] if m]),
            ("/fid/frequency_response", FREQUENCY_SCHEMA, [m for m in [bode_messages(doc)] if m]),
        ]
        for topic, schema, messages in single:
            if not messages:
                continue
            sid = w.register_schema(
                name=f"fid.{topic.rsplit('/', 1)[-1]}",
                encoding="jsonschema",
                data=json.dumps(schema).encode(),
            )
            ch = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
            for k, m in enumerate(messages):
                w.add_message(
                    ch,
                    log_time=int(stamps[0]),
                    publish_time=int(stamps[0]),
                    sequence=k,
                    data=json.dumps(m).encode(),
                )
        n, step = t.size, 20_000
        for start in range(0, n, step):
            rows = slice(start, min(start + step, n))
            datas = _signal_messages(fields, cols, rows)
            _add_messages(w, signals, stamps[rows].tolist(), datas, start)
            tick(rows.stop, n)
        w.finish()
    return Path(path)
