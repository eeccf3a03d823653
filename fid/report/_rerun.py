"""The Rerun recording (.rrd) of a run: columnar signals, parameters, states, a blueprint.

The only module that imports rerun.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._atomic import atomic_file
from ._bode import log_bode_rerun, rerun_bode_views
from ._doc import (
    SEARCHES,
    contribution_series,
    extra_input_params,
    extra_input_series,
    param_rows,
    recursive_method,
    search_info,
    tested_input,
)
from ._summary import summary_markdown

if TYPE_CHECKING:
    from ..record import FitRecord, ResidualTestRecord

__all__ = ["write_rrd"]

TIMELINE = "time"
PASS, FAIL = [40, 160, 60], [210, 50, 50]
BOUND, PEAK = [130, 130, 130, 90], [200, 160, 60, 50]


def _floats(values) -> np.ndarray:
    return np.asarray([np.nan if v is None else v for v in values], dtype=float)


def _log_residual_test(rec, rr, method: str, rt: ResidualTestRecord) -> None:
    """residual_test/METHOD/{autocorrelation,cross_correlation}: bar charts over the lag, green
    when the test passed, red when not, over a grey band of ± the per-lag bound and a paler one
    of ± the peak (Bonferroni) bound; the numbers as AnyValues on residual_test/METHOD.

    The autocorrelation chart starts at lag 1: ρ(0) = 1 would set the scale and hide the rest.
    """
    auto, cross = _floats(rt.auto or []), _floats(rt.cross or [])
    parts = (
        ("autocorrelation", np.arange(1, auto.size), auto[1:], "auto", rt.white),
        (
            "cross_correlation",
            np.asarray(rt.cross_lags or np.arange(cross.size) - (cross.size - 1) // 2),
            cross,
            "cross",
            rt.independent,
        ),
    )
    for name, lags, values, key, ok in parts:
        if values.size == 0:
            continue
        lags = lags.astype(float)
        base = f"residual_test/{method}/{name}"
        for band, colour in (("peak_bound", PEAK), ("bound", BOUND)):
            b = getattr(rt, f"{key}_{band}")
            if b is None:
                continue
            for side, sgn in (("upper", 1.0), ("lower", -1.0)):
                rec.log(
                    f"{base}/{band}/{side}",
                    rr.BarChart(np.full(values.size, sgn * b), abscissa=lags, color=colour),
                    static=True,
                )
        rec.log(base, rr.BarChart(values, abscissa=lags, color=PASS if ok else FAIL), static=True)
    numbers = {
        k: getattr(rt, k)
        for k in (
            "lags",
            "level",
            "n_samples",
            "auto_bound",
            "auto_peak_bound",
            "auto_outside",
            "max_allowed_auto",
            "cross_bound",
            "cross_peak_bound",
            "cross_outside",
            "max_allowed_cross",
        )
        if getattr(rt, k) is not None
    }
    numbers.update(
        {
            "white": bool(rt.white),
            "independent": bool(rt.independent),
            "passed": bool(rt.passed),
            "summary": rt.summary or "",
            "auto": auto,
            "cross": cross,
        }
    )
    rec.log(f"residual_test/{method}", rr.AnyValues(**numbers), static=True)


def _log_alpha(rec, rr, doc: FitRecord, key: str = "alpha") -> bool:
    """KEY/profile: a search's output-error mean square as its increase over the minimum, in
    %, a bar per evaluated value; KEY: the estimate, std, interval, corr(·, a1), note, the raw
    profile (``key``: ``alpha`` for the α search, ``delay`` for the dead-time one)."""
    a = search_info(doc, key)
    prof = [p for p in a.profile or [] if p and len(p) == 2]
    if a.mode != "auto" or not prof:
        return False
    al = np.asarray([p[0] for p in prof], dtype=float)
    cost = _floats([p[1] for p in prof])
    order = np.argsort(al)
    al, cost = al[order], cost[order]
    finite = np.isfinite(cost)
    if finite.any():
        best = np.nanmin(cost)
        gap = np.diff(al)
        near = np.minimum(np.r_[gap, np.inf], np.r_[np.inf, gap]) if al.size > 1 else np.ones(1)
        top = 0.05 if key == "alpha" else max(float(np.ptp(al)), 1e-6) / 4
        widths = np.clip(0.8 * near, min(1e-4, top), top)
        rel = np.where(finite, 100.0 * (cost / best - 1.0), 0.0)
        rec.log(
            f"{key}/profile",
            rr.BarChart(rel, abscissa=al, widths=widths, color=[60, 110, 200]),
            static=True,
        )
    values = {
        "estimate": a.estimate,
        "std": a.std,
        "ci95_low": (a.ci95 or [None, None])[0],
        "ci95_high": (a.ci95 or [None, None])[1],
        "corr_a1": a.corr_a1,
        "evaluations": a.evaluations,
        "hit_bound": a.hit_bound or "",
        "note": a.note or "",
        f"profile_{key}": al,
        "profile_mean_square_error": cost,
    }
    rec.log(key, rr.AnyValues(**{k: v for k, v in values.items() if v is not None}), static=True)
    return True


def _time_ns(t: np.ndarray) -> np.ndarray:
    # integer nanoseconds: the SDK truncates float seconds
    return np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def _fits(doc: FitRecord, cols: dict) -> list[tuple[str, str]]:
    """(method, signals column) of every estimate whose ŷ is in signals.parquet."""
    keys = ((m, f"y_hat_{m.replace('-', '_')}") for m in doc.estimates)
    return [(m, k) for m, k in keys if k in cols]


def entities(doc: FitRecord, cols: dict) -> dict[str, list[str]]:
    """The time-series entities of the recording and the series each one holds, in order.

    Series drawn in one view share one entity, named per instance with SeriesLines: one row
    of k scalars per sample. An entity's time column and row ids cost 1.4 MB at 1e5 samples
    after rerun's LZ4, more than a series' own 0.8 MB of float64: u, y and the fits are one
    entity, the residuals and the innovation another. The blueprint selects these paths
    exactly: rerun's entity queries take a trailing ``/**`` only, never ``*`` inside a path.
    """
    fits = [m for m, _ in _fits(doc, cols)]
    rec, rls = _trajectory(doc)
    out = {
        "signals": ["u", "y"]
        + [n for n, _ in extra_input_series(doc, cols)]
        + [f"ŷ {m}" for m in fits]
        + [n for n, _ in contribution_series(doc, cols)],
        "residuals": [f"y − ŷ {m}" for m in fits]
        + (["innovation y − ŷ"] if "innovation" in cols else []),
        f"params/{rec}": [f"{n} {rec}" for n in rls if f"theta_{n}" in cols],
        "observer/x_hat": [],
    }
    i = 1
    while f"x_hat{i}" in cols:
        out["observer/x_hat"].append(f"x̂{i}")
        i += 1
    return {k: v for k, v in out.items() if v}


def _trajectory(doc: FitRecord) -> tuple[str, list[str]]:
    """The recursive method (its θ̂(t) is in the theta_* columns) and its parameter names."""
    rec = recursive_method(doc)
    return str(rec), [r["name"] for r in param_rows(doc) if rec and r["method"] == rec]


def _series_values(doc: FitRecord, cols: dict) -> dict[str, list[np.ndarray]]:
    fits = _fits(doc, cols)
    rec, rls = _trajectory(doc)
    y = np.asarray(cols["y"], dtype=float)
    values = {
        "signals": [cols["u"], cols["y"]]
        + [cols[c] for _, c in extra_input_series(doc, cols)]
        + [cols[k] for _, k in fits]
        + [cols[c] for _, c in contribution_series(doc, cols)],
        "residuals": [y - cols[k] for _, k in fits]
        + ([cols["innovation"]] if "innovation" in cols else []),
        f"params/{rec}": [cols[f"theta_{n}"] for n in rls if f"theta_{n}" in cols],
        "observer/x_hat": [],
    }
    i = 1
    while f"x_hat{i}" in cols:
        values["observer/x_hat"].append(cols[f"x_hat{i}"])
        i += 1
    return values


def blueprint_views(
    doc: FitRecord, cols: dict, *, selected_test: bool, has_alpha: bool, has_delay: bool = False
):
    """(kind, name, origin, contents) of every view; contents None means ``$origin/**``."""
    ents = entities(doc, cols)
    sel = doc.selected
    views = [
        ("TimeSeriesView", "Input and output, with fits", "/", ["signals"]),
        ("TimeSeriesView", "Parameter convergence", "params", None),
        ("TimeSeriesView", "Pseudo-states x̂", "observer/x_hat", None),
        (
            "TimeSeriesView",
            "Residuals and innovation",
            "/",
            [e for e in ("residuals",) if e in ents],
        ),
        ("TextDocumentView", "Summary", "summary", None),
    ]
    # a view only when it has data: the pseudo-states without an observer, the residuals
    # without a simulated fit, the parameters without any estimate select nothing
    if "observer/x_hat" not in ents:
        views = [v for v in views if v[2] != "observer/x_hat"]
    if "residuals" not in ents:
        views = [v for v in views if v[3] != []]
    if not doc.estimates:
        views = [v for v in views if v[2] != "params"]
    if selected_test:
        est = doc.estimate
        passed = est is not None and est.residual_test is not None and est.residual_test.passed
        verdict = "passed" if passed else "FAILED"
        for part, title in (
            ("autocorrelation", "Residual autocorrelation, lags ≥ 1"),
            ("cross_correlation", f"Residual cross-correlation with {tested_input(doc)}"),
        ):
            views.append(
                (
                    "BarChartView",
                    f"{title} ({sel}, test {verdict}; grey: per-lag bound, pale: peak bound)",
                    f"residual_test/{sel}/{part}",
                )
                + (None,)
            )
    for key, shown in (("alpha", has_alpha), ("delay", has_delay)):
        if shown:
            sym = SEARCHES[key][0]
            views.append(
                ("BarChartView", f"{sym} profile: output error above its minimum, %", key, None)
            )
    return views


def write_rrd(
    path: Path, doc: FitRecord, cols: dict, *, force: bool, recording_id: str, progress=None
) -> Path:
    """Write the run as one Rerun recording to ``path`` (atomically).

    ``progress(done, total)``, when given, is called as the series are written.
    """
    import rerun as rr
    import rerun.blueprint as rrb

    t_ns = _time_ns(cols["t"])
    index = [rr.TimeColumn(TIMELINE, duration=t_ns.astype("timedelta64[ns]"))]
    ends = [rr.TimeColumn(TIMELINE, duration=t_ns[[0, -1]].astype("timedelta64[ns]"))]
    ents = entities(doc, cols)
    values = _series_values(doc, cols)
    tick = progress or (lambda done, total: None)

    with atomic_file(Path(path), force=force, kind="report") as tmp:
        rec = rr.RecordingStream("fid", recording_id=recording_id)
        # in memory, written by Python: rerun's file sink hangs or goes on silently on a full disk
        mem = rec.memory_recording()
        for k, (entity, names) in enumerate(ents.items()):
            arrays = [np.asarray(v, dtype=float) for v in values[entity]]
            v = arrays[0] if len(arrays) == 1 else np.column_stack(arrays)
            rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=v))
            rec.log(entity, rr.SeriesLines(names=names), static=True)
            tick(k + 1, len(ents) + 1)
        # batch estimates and truth as horizontal lines beside the RLS trajectory
        first = next(iter(doc.estimates))
        for r in param_rows(doc):
            name, method = r["name"], r["method"]
            traj = method == recursive_method(doc) and f"theta_{name}" in cols
            lines = [] if traj else [(method, r["value"])]
            if r["truth"] is not None and method == first:
                lines.append(("truth", r["truth"]))
            for label, value in lines:
                entity = f"params/{name}/{label}"
                rec.send_columns(
                    entity, indexes=ends, columns=rr.Scalars.columns(scalars=[value] * 2)
                )
                colors = [[160, 160, 160]] if label == "truth" else None
                rec.log(entity, rr.SeriesLines(names=f"{name} {label}", colors=colors), static=True)
        rec.log(
            "summary",
            rr.TextDocument(summary_markdown(doc), media_type=rr.MediaType.MARKDOWN),
            static=True,
        )
        for method, est in doc.estimates.items():
            est_values: dict[str, Any] = {
                f"{p}": v
                for p, v in zip(
                    [r["name"] for r in param_rows(doc) if r["method"] == method],
                    [*est.a, *est.b, *(v for _, v, _ in extra_input_params(est))],
                    strict=True,
                )
            }
            est_values["fit_percent"] = (
                est.fit_percent if est.fit_percent is not None else float("nan")
            )
            vfp = est.validation_fit_percent
            est_values["validation_fit_percent"] = float("nan") if vfp is None else vfp
            for key in ("alpha", "std_alpha", "x0", "std_x0", "delay", "std_delay"):
                v = getattr(est, key)
                if v is not None:
                    est_values[key] = list(v) if isinstance(v, tuple) else v
            rt = est.residual_test
            if rt:
                est_values["residual_test_passed"] = bool(rt.passed)
                est_values["residual_test"] = rt.summary or ""
                _log_residual_test(rec, rr, method, rt)
            rec.log(f"estimates/{method}", rr.AnyValues(**est_values), static=True)
        has_alpha = _log_alpha(rec, rr, doc)
        has_delay = _log_alpha(rec, rr, doc, "delay")
        bode = log_bode_rerun(rec, rr, doc)
        sel_rt = doc.estimate is not None and doc.estimate.residual_test is not None
        made = []
        # every time view framed on the whole record, whatever the time cursor (a view
        # following the cursor showed the last 50 s of a 100 s record as it loaded)
        record = rrb.TimeAxis(
            view_range=rrb.TimeRange(
                start=rrb.TimeRangeBoundary.absolute(nanos=int(t_ns[0])),
                end=rrb.TimeRangeBoundary.absolute(nanos=int(t_ns[-1])),
            )
        )
        for kind, name, origin, contents in blueprint_views(
            doc, cols, selected_test=sel_rt, has_alpha=has_alpha, has_delay=has_delay
        ):
            kw = {"origin": origin} if contents is None else {"contents": contents}
            if kind == "TimeSeriesView":
                kw["axis_x"] = record
            if kind == "BarChartView":  # its legend lists entity paths over the bars
                kw["plot_legend"] = rrb.PlotLegend(visible=False)
            made.append(getattr(rrb, kind)(name=name, **kw))
        left = [v for v in made if isinstance(v, rrb.TimeSeriesView)]
        right = [v for v in made if not isinstance(v, rrb.TimeSeriesView)]
        top = rrb.Horizontal(
            rrb.Vertical(*left),
            rrb.Vertical(*right, row_shares=[3] + [1] * (len(right) - 1))
            if len(right) > 1
            else right[0],
            column_shares=[4, 3],
        )
        # the Bode plots in a row of their own: 2D views keep the aspect of their box, and a
        # row gives each the width of a third of the window
        bottom = rerun_bode_views(rrb, bode)
        blueprint = rrb.Blueprint(
            rrb.Vertical(top, rrb.Horizontal(*bottom), row_shares=[2, 1]) if bottom else top,
            # opens paused on the time timeline: nothing plays or follows as the data loads
            rrb.TimePanel(timeline=TIMELINE, play_state="paused", state="collapsed"),
            collapse_panels=True,
        )
        rec.send_blueprint(blueprint)
        rec.flush()
        data = mem.drain_as_bytes()
        tick(1, 1)
        rec.disconnect()
        del rec, mem
        Path(tmp).write_bytes(data)
    return Path(path)
