"""A joint run's record: fit.json with every log's own record in ``logs``, and one
signals.parquet with a ``log`` column (docs/formats.md, docs/joint.md)."""

from __future__ import annotations

import hashlib
import math
from typing import TYPE_CHECKING

import numpy as np

from ._json import json_num as _num
from ._run import fit_json, signals_columns

if TYPE_CHECKING:
    from ..pipeline.joint import JointRunRecord

__all__ = ["joint_fit_json", "joint_signals_columns", "log_columns"]


def joint_fit_json(rec: JointRunRecord, *, version: str) -> dict:
    """fit.json of a joint run: the common model at the top, each log's record in ``logs``.

    The top's ``estimates.joint`` and ``model`` are the first log's view of the common model
    (its rest levels and dead time: what ``fid predict`` and ``fid export`` use); each log's
    own levels, x(0) or held past and residual verdict are in its ``logs`` entry."""
    docs = [fit_json(r, version=version) for r in rec.logs]
    first = docs[0]
    sig = [r.signals for r in rec.logs]
    K = len(sig)
    fmts = {s.source.format for s in sig}
    dts = {s.dt for s in sig}
    digest = hashlib.sha256()
    for s in sig:  # the set of logs (and their windows) the run was fitted to
        digest.update(f"{s.source.sha256}:{s.source.selection.get('window')}\n".encode())
    e = rec.joint.estimate
    st = rec.structure
    alpha: dict = {"mode": "given", "estimate": st.alpha}
    if rec.alpha_mode == "auto":
        std = e.std_alpha
        alpha = {
            "mode": "auto",
            "estimate": st.alpha,
            "std": _num(std),
            "ci95": None
            if std is None
            else [max(st.alpha - 1.96 * std, 0.0), min(st.alpha + 1.96 * std, 1.0)],  # fmt: skip
            "corr_a1": _num(e.correlation("alpha", "a1")),
            "note": f"refined with the model on the joint cost from log {rec.start_log + 1}'s "
            "fit; each log's own α search is in its logs entry",
        }
    delay = first["delay"]
    if rec.spec.delay == "auto":
        delay = {
            "mode": "auto",
            "estimate": _num(rec.logs[0].results["joint"].estimate.delays[0]),
            "note": "each log's dead time is its own, from its own search (logs[k].delay)",
        }
    rts = [r.results["joint"].residual_test for r in rec.logs]
    passed = [t is not None and t.passed for t in rts]
    r2 = sum(float(p.residuals @ p.residuals) for p in rec.joint.logs)
    N = rec.n_samples
    labels = rec.labels
    warnings = list(rec.warnings) + [
        f"log {k + 1} ({labels[k]}): {w}" for k, r in enumerate(rec.logs) for w in r.warnings
    ]
    return {
        **{k: first[k] for k in ("schema", "fid_version")},
        "input": {
            "path": " + ".join(s.source.path for s in sig),
            "sha256": digest.hexdigest(),
            "format": fmts.pop() if len(fmts) == 1 else "mixed",
            "n_samples": N,
            "dt": dts.pop() if len(dts) == 1 else None,
            "t0": None,
            "columns": first["input"]["columns"],
            "selection": {"logs": K},
            "notes": [f"one model from {K} logs: " + ", ".join(labels)],
        },
        "structure": {"alpha": st.alpha, "n": st.n, "m": st.m, "direct_term": st.biproper},
        "alpha": alpha,
        "delay": delay,
        "structure_search": None if rec.order_search is None else rec.order_search.to_dict(),
        "sampling": {
            "uniform": all(d["sampling"]["uniform"] for d in docs),
            "note": "; ".join(
                f"{labels[k]}: {d['sampling']['note']}"
                for k, d in enumerate(docs)
                if d["sampling"]["note"]
            )
            or None,  # fmt: skip
        },
        "validation": None,
        "prefilter": {
            **first["prefilter"],
            "note": "each log's own fits' prefilter (the first log's shown); the joint fit is "
            "output error on the samples, unfiltered",
        },
        "intersample": first["intersample"],
        "operating_point": None,
        "initial_state": None,
        "estimates": {"joint": first["estimates"]["joint"]},
        "selected": "joint",
        "selection_rule": "joint",
        "selection_reason": f"one model fitted to {K} logs jointly (joint output error); the "
        "rest levels shown with it are the first log's, each log's own are in its row",
        "model": first["model"],
        "metrics": {
            "fit_percent": _num(rec.fit_percent),
            "residual_rms": _num(math.sqrt(r2 / N)),
            "validation_fit_percent": None,
            "residual_test": {
                "passed": all(passed),
                "white": all(t is not None and t.white for t in rts),
                "independent": all(t is not None and t.independent for t in rts),
                "on": "estimation",
                "summary": f"{sum(passed)} of {K} logs pass the residual test"
                + _failing(labels, passed),
            },
        },
        "observer": None,
        "truth": first["truth"],
        "frequency_response": first["frequency_response"],
        "pipeline": first["pipeline"],
        "warnings": warnings,
        "timings_s": rec.timings,
        "logs": docs,
    }


def _failing(labels, passed) -> str:
    bad = [labels[k] for k, ok in enumerate(passed) if not ok]
    if not bad:
        return ""
    return f": {', '.join(bad)} {'does' if len(bad) == 1 else 'do'} not"


def joint_signals_columns(rec: JointRunRecord) -> dict:
    """signals.parquet of a joint run: every log's columns one after another, ``log`` the log's
    number (from 1); a column one log lacks (its own method, its observer) is NaN there."""
    parts = [signals_columns(r) for r in rec.logs]
    names: list[str] = ["log"]
    for p in parts:
        names += [c for c in p if c not in names]
    out = {}
    for c in names:
        if c == "log":
            out[c] = np.concatenate([np.full(len(p["t"]), k + 1, dtype=np.int32)
                                     for k, p in enumerate(parts)])  # fmt: skip
        else:
            out[c] = np.concatenate([np.asarray(p[c], dtype=float) if c in p
                                     else np.full(len(p["t"]), np.nan) for p in parts])  # fmt: skip
    return out


def log_columns(cols: dict, k: int) -> dict:
    """Log k's (from 1) rows of a joint run's signals.parquet, without the columns that are
    NaN throughout them (another log's methods)."""
    rows = np.asarray(cols["log"]) == k
    out = {}
    for c, v in cols.items():
        if c == "log":
            continue
        part = np.asarray(v)[rows]
        if c in ("t", "u", "y") or not np.all(np.isnan(part)):
            out[c] = part
    return out
