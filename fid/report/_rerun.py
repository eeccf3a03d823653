"""The Rerun recording (.rrd) of a run: columnar signals, parameters, states, a blueprint.

The only module that imports rerun.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._atomic import atomic_file
from ._bode import log_bode_rerun, rerun_bode_views
from ._doc import alpha_info, param_rows
from ._summary import summary_markdown

__all__ = ["write_rrd"]

TIMELINE = "time"
PASS, FAIL = [40, 160, 60], [210, 50, 50]
BOUND, PEAK = [130, 130, 130, 90], [200, 160, 60, 50]


def _floats(values) -> np.ndarray:
    return np.asarray([np.nan if v is None else v for v in values], dtype=float)


def _log_residual_test(rec, rr, method: str, rt: dict) -> None:
    """residual_test/METHOD/{autocorrelation,cross_correlation}: bar charts over the lag, green
    when the test passed, red when not, over a grey band of ± the per-lag bound and a paler one
    of ± the peak (Bonferroni) bound; the numbers as AnyValues on residual_test/METHOD.

    The autocorrelation chart starts at lag 1: ρ(0) = 1 would set the scale and hide the rest.
    """
    auto, cross = _floats(rt.get("auto") or []), _floats(rt.get("cross") or [])
    parts = (
        ("autocorrelation", np.arange(1, auto.size), auto[1:], "auto", rt.get("white")),
        (
            "cross_correlation",
            np.asarray(rt.get("cross_lags") or np.arange(cross.size) - (cross.size - 1) // 2),
            cross,
            "cross",
            rt.get("independent"),
        ),
    )
    for name, lags, values, key, ok in parts:
        if values.size == 0:
            continue
        lags = lags.astype(float)
        base = f"residual_test/{method}/{name}"
        for band, colour in (("peak_bound", PEAK), ("bound", BOUND)):
            b = rt.get(f"{key}_{band}")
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
        k: rt[k]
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
        if rt.get(k) is not None
    }
    numbers.update(
        {
            "white": bool(rt.get("white")),
            "independent": bool(rt.get("independent")),
            "passed": bool(rt.get("passed")),
            "summary": str(rt.get("summary", "")),
            "auto": auto,
            "cross": cross,
        }
    )
    rec.log(f"residual_test/{method}", rr.AnyValues(**numbers), static=True)


def _log_alpha(rec, rr, doc: dict) -> bool:
    """alpha/profile: the α search's output-error mean square as its increase over the minimum,
    in %, a bar per evaluated α; alpha: α̂, std, interval, corr(α, a1), note, the raw profile."""
    a = alpha_info(doc)
    prof = [p for p in a.get("profile") or [] if p and len(p) == 2]
    if a.get("mode") != "auto" or not prof:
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
        widths = np.clip(0.8 * near, 1e-4, 0.05)
        rel = np.where(finite, 100.0 * (cost / best - 1.0), 0.0)
        rec.log(
            "alpha/profile",
            rr.BarChart(rel, abscissa=al, widths=widths, color=[60, 110, 200]),
            static=True,
        )
    values = {
        "estimate": a.get("estimate"),
        "std": a.get("std"),
        "ci95_low": (a.get("ci95") or [None, None])[0],
        "ci95_high": (a.get("ci95") or [None, None])[1],
        "corr_a1": a.get("corr_a1"),
        "evaluations": a.get("evaluations"),
        "hit_bound": a.get("hit_bound") or "",
        "note": a.get("note") or "",
        "profile_alpha": al,
        "profile_mean_square_error": cost,
    }
    rec.log(
        "alpha", rr.AnyValues(**{k: v for k, v in values.items() if v is not None}), static=True
    )
    return True


def _time_ns(t: np.ndarray) -> np.ndarray:
    # integer nanoseconds: the SDK truncates float seconds
    return np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


def write_rrd(path: Path, doc: dict, cols: dict, *, force: bool, recording_id: str) -> Path:
    """Write the run as one Rerun recording to ``path`` (atomically)."""
    import rerun as rr
    import rerun.blueprint as rrb

    t_ns = _time_ns(cols["t"])
    index = [rr.TimeColumn(TIMELINE, duration=t_ns.astype("timedelta64[ns]"))]
    ends = [rr.TimeColumn(TIMELINE, duration=t_ns[[0, -1]].astype("timedelta64[ns]"))]

    def series(rec, entity, values, name=None, width=None):
        rec.send_columns(
            entity,
            indexes=index,
            columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
        )
        if name is not None:
            rec.log(entity, rr.SeriesLines(names=name, widths=width), static=True)

    with atomic_file(Path(path), force=force, kind="report") as tmp:
        rec = rr.RecordingStream("fid", recording_id=recording_id)
        rec.save(str(tmp))
        series(rec, "signals/u", cols["u"], "u")
        series(rec, "signals/y", cols["y"], "y")
        for method in doc["estimates"]:
            key = f"y_hat_{method.replace('-', '_')}"
            if key in cols:
                series(rec, f"fit/{method}/y_hat", cols[key], f"ŷ {method}")
                series(rec, f"fit/{method}/residual", cols["y"] - cols[key], f"y − ŷ {method}")
        # parameters: the RLS trajectory, batch estimates and truth as horizontal lines
        for r in param_rows(doc):
            name, method = r["name"], r["method"]
            col = f"theta_{name}"
            if method == "rls" and col in cols:
                series(rec, f"params/{name}/rls", cols[col], f"{name} rls")
            else:
                rec.send_columns(
                    f"params/{name}/{method}",
                    indexes=ends,
                    columns=rr.Scalars.columns(scalars=[r["value"]] * 2),
                )
                rec.log(
                    f"params/{name}/{method}", rr.SeriesLines(names=f"{name} {method}"), static=True
                )
            if r["truth"] is not None and method == next(iter(doc["estimates"])):
                rec.send_columns(
                    f"params/{name}/truth",
                    indexes=ends,
                    columns=rr.Scalars.columns(scalars=[r["truth"]] * 2),
                )
                rec.log(
                    f"params/{name}/truth",
                    rr.SeriesLines(names=f"{name} truth", colors=[[160, 160, 160]]),
                    static=True,
                )
        i = 1
        while f"x_hat{i}" in cols:
            series(rec, f"observer/x_hat/{i}", cols[f"x_hat{i}"], f"x̂{i}")
            i += 1
        if "innovation" in cols:
            series(rec, "observer/innovation", cols["innovation"], "innovation y − ŷ")
        rec.log(
            "summary",
            rr.TextDocument(summary_markdown(doc), media_type=rr.MediaType.MARKDOWN),
            static=True,
        )
        for method, est in doc["estimates"].items():
            values = {
                f"{p}": v
                for p, v in zip(
                    [r["name"] for r in param_rows(doc) if r["method"] == method],
                    est["a"] + est["b"],
                    strict=True,
                )
            }
            values["fit_percent"] = (
                est["fit_percent"] if est["fit_percent"] is not None else float("nan")
            )
            vfp = est.get("validation_fit_percent")
            values["validation_fit_percent"] = float("nan") if vfp is None else vfp
            for key in ("alpha", "std_alpha", "x0", "std_x0"):
                if est.get(key) is not None:
                    values[key] = est[key]
            rt = est.get("residual_test")
            if rt:
                values["residual_test_passed"] = bool(rt.get("passed"))
                values["residual_test"] = str(rt.get("summary", ""))
                _log_residual_test(rec, rr, method, rt)
            rec.log(f"estimates/{method}", rr.AnyValues(**values), static=True)
        has_alpha = _log_alpha(rec, rr, doc)
        has_bode = log_bode_rerun(rec, rr, doc)
        sel = doc.get("selected")
        sel_rt = bool(sel and (doc["estimates"].get(sel) or {}).get("residual_test"))
        right = [rrb.TextDocumentView(name="Summary", origin="summary")]
        if sel_rt:
            verdict = "passed" if doc["estimates"][sel]["residual_test"].get("passed") else "FAILED"
            for part, title in (
                ("autocorrelation", "Residual autocorrelation, lags ≥ 1"),
                ("cross_correlation", "Residual cross-correlation with u"),
            ):
                right.append(
                    rrb.BarChartView(
                        name=f"{title} ({sel}, test {verdict})",
                        origin=f"residual_test/{sel}/{part}",
                    )
                )
        if has_alpha:
            right.append(
                rrb.BarChartView(
                    name="α profile: output error above its minimum, %", origin="alpha"
                )
            )
        right += rerun_bode_views(rrb) if has_bode else []
        blueprint = rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.TimeSeriesView(
                        name="Input and output, with fits", contents=["signals/**", "fit/*/y_hat"]
                    ),
                    rrb.TimeSeriesView(name="Parameter convergence", origin="params"),
                    rrb.TimeSeriesView(name="Pseudo-states x̂", origin="observer/x_hat"),
                    rrb.TimeSeriesView(
                        name="Residuals and innovation",
                        contents=["fit/*/residual", "observer/innovation"],
                    ),
                ),
                rrb.Vertical(*right, row_shares=[3] + [1] * (len(right) - 1))
                if len(right) > 1
                else right[0],
                column_shares=[3, 1] if len(right) == 1 else [3, 2],
            ),
            collapse_panels=True,
        )
        rec.send_blueprint(blueprint)
        rec.flush()
        rec.disconnect()
        del rec
    return Path(path)
