"""The MCAP report of a run: JSON messages with jsonschema schemas, for Foxglove's plots."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ._atomic import atomic_file
from ._bode import FREQUENCY_SCHEMA, bode_messages
from ._doc import alpha_info, residual_summary, validation_text
from ._summary import summary_markdown

__all__ = ["write_report_mcap", "REPORT_TOPICS", "VALIDATION_TOPICS"]

REPORT_TOPICS = (
    "/fid/y_hat",
    "/fid/theta",
    "/fid/x_hat",
    "/fid/innovation",
    "/fid/summary",
    "/fid/u",
    "/fid/y",
)
# one message per estimate with a residual test; one α-search message when α was searched
VALIDATION_TOPICS = ("/fid/residual_test", "/fid/alpha_profile")

_NUM = {"type": ["number", "null"]}
_INT = {"type": ["integer", "null"]}
_STR = {"type": ["string", "null"]}
_BOOL = {"type": ["boolean", "null"]}
_NUMS = {"type": "array", "items": {"type": ["number", "null"]}}
_INTS = {"type": "array", "items": {"type": "integer"}}

SUMMARY_SCHEMA = {
    "$schema": "http://json-schema.org/draft-07/schema#",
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
    "$schema": "http://json-schema.org/draft-07/schema#",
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
    "$schema": "http://json-schema.org/draft-07/schema#",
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
    /fid/summary (one message: markdown, the whole fit.json, a flat ``validation`` object),
    /fid/residual_test (one message per estimate that has a residual test), /fid/alpha_profile
    (one message, when α was searched) and, for logs that were not MCAP, /fid/u and /fid/y.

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
