"""The MCAP report of a run: JSON messages with jsonschema schemas, for Foxglove's plots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..record import MetricsRecord
from ._atomic import atomic_file
from ._bode import FREQUENCY_SCHEMA, bode_messages
from ._doc import alpha_info, residual_summary, search_info, validation_text
from ._mcap_bulk import fixed_payload
from ._mcap_common import JSON_SCHEMA_DRAFT, bulk_writer
from ._mcap_samples import SCHEMA_NAME, cdr_rows, ros2msg_schema, signal_fields
from ._summary import summary_markdown

if TYPE_CHECKING:
    from ..record import FitRecord

__all__ = ["write_report_mcap", "REPORT_TOPICS", "VALIDATION_TOPICS"]

# /fid/signals: one CDR message per sample of every series (_mcap_samples); /fid/summary:
# one message
REPORT_TOPICS = ("/fid/signals", "/fid/summary")
# one message per estimate with a residual test; one α-search message when α was searched
VALIDATION_TOPICS = ("/fid/residual_test", "/fid/alpha_profile")
# one dead-time-search message when the delay was searched
DELAY_TOPIC = "/fid/delay_profile"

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


def profile_schema(key: str) -> dict:
    """The JSON schema of /fid/KEY_profile (``alpha``: the α search, ``delay``: the
    dead-time search, in s)."""
    return {
        "$schema": JSON_SCHEMA_DRAFT,
        "title": f"/fid/{key}_profile",
        "description": f"the {key} search: the output-error mean square at each evaluated "
        f"{key} (sorted), the estimate, its std and 95 % interval, corr({key}, a1)",
        "type": "object",
        "properties": {
            key: _NUMS,
            **{k: v for k, v in _ALPHA_PROPERTIES.items() if k != "alpha"},
        },
        "required": [key, "mean_square_error", "estimate"],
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


_ALPHA_PROPERTIES: dict = ALPHA_SCHEMA["properties"]  # type: ignore[assignment]


def _validation_summary(doc: FitRecord) -> dict:
    """The validation facts of the run in one flat object (all of fit.json is in ``fit``)."""
    mt = doc.metrics or MetricsRecord()
    sel = doc.selected
    est = doc.estimate
    rs = residual_summary(doc)
    a = alpha_info(doc)
    s_a = est.std_alpha if est is not None else None
    return {
        "selected": sel,
        "selection_reason": doc.selection_reason,
        "fit_percent": mt.fit_percent,
        "validation_fit_percent": mt.validation_fit_percent,
        "validation": validation_text(doc),
        "residual_test_passed": None if not rs else bool(rs[1].passed),
        "residual_test_on": None if not rs else rs[1].on,
        "residual_test": None if not rs else rs[1].summary,
        "alpha_mode": a.mode,
        "alpha": doc.structure.alpha,
        "std_alpha": a.std if s_a is None else s_a,
        "n": doc.structure.n,
        "m": doc.structure.m,
        "order_searched": doc.structure_search is not None,
        "sampling_uniform": doc.sampling is None or doc.sampling.uniform,
    }


def _residual_messages(doc: FitRecord) -> list[dict]:
    on = "validation" if doc.validation else "estimation"
    out = []
    for method, est in doc.estimates.items():
        rt = est.residual_test
        if not rt:
            continue
        auto, cross = list(rt.auto or []), list(rt.cross or [])
        m = {
            "method": method,
            "selected": method == doc.selected,
            "on": on,
            "passed": bool(rt.passed),
            "white": bool(rt.white),
            "independent": bool(rt.independent),
            "summary": rt.summary or "",
            "auto_lags": list(range(len(auto))),
            "auto": auto,
            "cross_lags": [int(v) for v in rt.cross_lags or []]
            or [k - (len(cross) - 1) // 2 for k in range(len(cross))],
            "cross": cross,
        }
        fields = rt.to_json()
        for k in RESIDUAL_TEST_SCHEMA["properties"]:
            if k not in m and k in fields:
                m[k] = fields[k]
        out.append(m)
    return out


def _alpha_message(doc: FitRecord, key: str = "alpha") -> dict | None:
    """The /fid/KEY_profile message of a search (``alpha`` or ``delay``), None when given."""
    a = search_info(doc, key)
    prof = sorted(
        (p for p in a.profile or () if len(p) == 2 and p[0] is not None), key=lambda p: p[0] or 0
    )
    if a.mode != "auto":
        return None
    return {
        key: [p[0] for p in prof],
        "mean_square_error": [p[1] for p in prof],
        "estimate": a.estimate,
        "std": a.std,
        "ci95": None if a.ci95 is None else list(a.ci95),
        "corr_a1": a.corr_a1,
        "hit_bound": a.hit_bound,
        "evaluations": a.evaluations,
        "note": a.note,
    }


def write_report_mcap(
    path: Path, doc: FitRecord, cols: dict, *, force: bool, progress=None
) -> Path:
    """Write /fid/signals (one CDR message per sample of every series, at the sample's time,
    see ``_mcap_samples``), /fid/summary (one message: markdown, the whole fit.json, a flat
    ``validation`` object), /fid/residual_test (one message per estimate that has a residual
    test), /fid/alpha_profile (one message, when α was searched), /fid/delay_profile (one
    message, when the dead time was) and /fid/frequency_response.

    A sample's log and publish time is its time in integer nanoseconds from the log's t0
    (clamped at 0: MCAP times are unsigned); the single messages are at the first sample's
    time. ``progress(done, total)`` is called as the file is made.
    """
    t = np.asarray(cols["t"], dtype=float)
    t0 = doc.input.t0 or 0.0
    stamps = np.round((t + max(t0, 0.0)) * 1e9).astype(np.int64)
    stamps = np.maximum(stamps, 0)
    fields = signal_fields(doc, cols)
    tick = progress or (lambda done, total: None)
    with atomic_file(Path(path), force=force, kind="report") as tmp, open(tmp, "wb") as f:
        w = bulk_writer(f)
        single = [
            (
                "/fid/summary",
                SUMMARY_SCHEMA,
                [
                    {
                        "markdown": summary_markdown(doc),
                        "fit": doc.to_json(),
                        "validation": _validation_summary(doc),
                    }
                ],
            ),
            ("/fid/residual_test", RESIDUAL_TEST_SCHEMA, _residual_messages(doc)),
            ("/fid/alpha_profile", ALPHA_SCHEMA, [m for m in [_alpha_message(doc)] if m]),
            (
                DELAY_TOPIC,
                profile_schema("delay"),
                [m for m in [_alpha_message(doc, "delay")] if m],
            ),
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
        sid = w.register_schema(name=SCHEMA_NAME, encoding="ros2msg", data=ros2msg_schema(fields))
        signals = w.register_channel(topic="/fid/signals", message_encoding="cdr", schema_id=sid)
        blob, offsets = fixed_payload(cdr_rows(fields, cols))
        w.add_messages(signals, np.arange(t.size), stamps, blob, offsets)
        tick(t.size // 2, t.size)
        w.finish()
        tick(t.size, t.size)
    return Path(path)
