"""What the reports say of a joint run: one row per log, and the logs one after another on
one time axis (the recordings' timeline)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._doc import _fmt, _pm, residual_verdict

if TYPE_CHECKING:
    from ..record import FitRecord

__all__ = ["LOG_HEADS", "joined_columns", "log_labels_of", "log_rows", "log_starts"]

#: the columns of the per-log table (report.html, the terminal, the recordings' summary)
LOG_HEADS = ("log", "samples", "dt s", "y0", "start", "fit %", "resid. rms", "resid.",
             "alone")  # fmt: skip

#: the recordings' time axis: each log starts this fraction of the longest log after the
#: previous one ends
GAP_SHARE = 0.05


def log_labels_of(doc: FitRecord) -> tuple[str, ...]:
    """Each log's name in a joint run (as :func:`fid.pipeline.joint.log_labels` gave them)."""
    from ..pipeline.joint import unique_labels

    return unique_labels([(d.input.path, d.input.selection.get("window")) for d in doc.logs])


def _start(d: FitRecord, compact: bool = False) -> str:
    """How log ``d`` starts in the joint fit: at rest, with x(0), or a held past input."""
    ic = d.initial_state
    e = d.estimates.get("joint")
    if ic is not None and ic.mode == "past":
        if compact:
            return f"past {_fmt(ic.past_s, 3)} s"
        return f"past {_fmt(ic.past_s, 3)} s at {_pm(ic.past_level, ic.std_past_level, 3)}"
    if e is not None and e.x0 is not None:
        return "x(0)" if compact else "x(0) " + ", ".join(_fmt(v, 3) for v in e.x0)
    return "rest"


def _alone(d: FitRecord) -> str:
    """The log's own most refined fit (the method table's last: oe, else srivc …) and its
    fit %."""
    from ..methods import METHOD_NAMES

    for name in reversed(METHOD_NAMES):
        e = d.estimates.get(name)
        if name != "joint" and e is not None and e.stable and e.fit_percent is not None:
            return f"{name} {_fmt(e.fit_percent, 4)} %"
    return "—"


def log_rows(doc: FitRecord, *, compact: bool = False) -> list[list[str]]:
    """One row of :data:`LOG_HEADS` per log of a joint run (``compact``: without standard
    errors and x(0)'s values, for the terminal)."""
    rows = []
    for label, d in zip(log_labels_of(doc), doc.logs, strict=True):
        e = d.estimates.get("joint")
        sampling = d.sampling
        dt = _fmt(d.input.dt, 4) if sampling is None or sampling.uniform else "non-uniform"
        rows.append([
            label,
            str(d.input.n_samples),
            dt,
            "—" if e is None or e.y0 is None
            else (_fmt(e.y0, 5) if compact else _pm(e.y0, e.std_y0, 5)),
            _start(d, compact),
            "—" if e is None else _fmt(e.fit_percent, 4),
            "—" if e is None else _fmt(e.residual_rms, 3),
            residual_verdict(e).split(" (")[0] if compact else residual_verdict(e),
            _alone(d),
        ])  # fmt: skip
    return rows


def log_starts(cols: dict) -> list[tuple[int, float]]:
    """(log, offset s) of each log on the joined time axis of :func:`joined_columns`."""
    logs = np.asarray(cols["log"]).astype(int)
    t = np.asarray(cols["t"], dtype=float)
    ks = list(dict.fromkeys(logs.tolist()))
    spans = [float(np.ptp(t[logs == k])) for k in ks]
    gap = GAP_SHARE * max(spans)
    out, at = [], 0.0
    for k, span in zip(ks, spans, strict=True):
        out.append((k, at))
        at += span + gap
    return out


def joined_columns(cols: dict) -> dict:
    """A joint run's signals.parquet with the logs one after another on one time axis (each
    ``GAP_SHARE`` of the longest log after the previous one) and a NaN row between two logs
    so that no line joins them: what the recordings (report.rrd, report.mcap) plot."""
    logs = np.asarray(cols["log"]).astype(int)
    parts: dict[str, list[np.ndarray]] = {c: [] for c in cols}
    for i, (k, at) in enumerate(log_starts(cols)):
        rows = logs == k
        for c, v in cols.items():
            part = np.asarray(v, dtype=float)[rows]
            if c == "t":
                part = part - part[0] + at
            if i:  # a break: the row before holds NaN (t just before the log starts)
                head = at - 1e-9 * max(abs(at), 1.0) if c == "t" else (k if c == "log" else np.nan)
                part = np.concatenate([[head], part])
            parts[c].append(part)
    return {c: np.concatenate(v) for c, v in parts.items()}
