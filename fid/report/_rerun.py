"""The Rerun recording (.rrd) of a run: columnar signals, parameters, states, a blueprint.

The only module that imports rerun.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._atomic import atomic_file
from ._summary import param_rows, summary_markdown

__all__ = ["write_rrd"]

TIMELINE = "time"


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
            rec.log(f"estimates/{method}", rr.AnyValues(**values), static=True)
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
                rrb.TextDocumentView(name="Summary", origin="summary"),
                column_shares=[3, 1],
            ),
            collapse_panels=True,
        )
        rec.send_blueprint(blueprint)
        rec.flush()
        rec.disconnect()
        del rec
    return Path(path)
