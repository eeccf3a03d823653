"""The fleet report of ``fid summary --html/--rrd``: a forest plot of every parameter (95 %
interval per log), fit % and validation fit % per log, the residual-test verdicts, the
parameters over time when the logs have times, and the outlier and drift flags."""

from __future__ import annotations

import html
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from ..record import MetricsRecord
from ._atomic import atomic_file
from ._figures import png

__all__ = ["write_fleet_report"]

_Z95 = 1.959963984540054


def _rows(runs, res, inputs):
    """Per log: name, status, error, parameters with std, fit %, verdict, time, flags."""
    out = []
    family = tuple(inputs.get("family") or ())
    for i, r in enumerate(runs):
        d, fl = r.doc, r.fleet
        pr = inputs["params"][i]
        values = {}
        if pr is not None:
            names, v, c = pr
            values = {n: (v[k], float(np.sqrt(c[k][k]))) for k, n in enumerate(names)}
        mt = (d.metrics if d is not None else None) or MetricsRecord()
        rt = mt.residual_test
        out.append(
            {
                "log": r.log,
                "ok": bool(d),
                "error": r.error or "",
                "values": values,
                "in_family": bool(res is not None and res.tested[i] and tuple(values) == family),
                "fit": mt.fit_percent,
                "vfit": mt.validation_fit_percent,
                "test": "" if not rt else "pass" if rt.passed else "fail",
                "time": inputs["times"][i],
                "unit": (inputs["units"] or [None] * len(runs))[i],
                "outlier": bool(fl.get("outlier")),
                "outlier_p": fl.get("outlier_p"),
                "moved": fl.get("outlier_params") or "",
                "drift": bool(fl.get("drift")),
                "drift_p": fl.get("drift_p"),
                "z": None if res is None or not res.tested[i] else res.z[i],
            }
        )
    return out


def _colour(row, name: str) -> str:
    """Red: an outlier in this parameter; light red: an outlier in another; orange: drifting."""
    if row["outlier"]:
        return "tab:red" if name in row["moved"].split(",") else "lightcoral"
    return "tab:orange" if row["drift"] else "tab:blue"


def _forest(rows, res) -> list[tuple[str, tuple[str, int]]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs: list[tuple[str, tuple[str, int]]] = []
    fam = [r for r in rows if r["in_family"]]
    if res is None or not fam:
        return figs
    for k, name in enumerate(res.names):
        fig, ax = plt.subplots(figsize=(6.4, 0.22 * len(fam) + 1.2))
        for j, r in enumerate(fam):
            v, s = r["values"][name]
            ax.errorbar(v, j, xerr=_Z95 * s, fmt="o", ms=3, color=_colour(r, name), capsize=2)
        mu, tau = res.pooled[k], np.sqrt(res.tau2[k])
        ax.axvline(mu, color="k", lw=0.8)
        ax.axvspan(mu - _Z95 * tau, mu + _Z95 * tau, color="0.85", zorder=0)
        ax.set_yticks(range(len(fam)), [r["log"] for r in fam], fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel(f"{name}: estimate ± 1.96 std (pooled line, ±1.96 τ band)")
        figs.append((f"Forest plot of {name}", png(fig)))
        plt.close(fig)
    return figs


def _over_time(rows, res) -> list[tuple[str, tuple[str, int]]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fam = [r for r in rows if r["in_family"] and r["time"] is not None]
    if res is None or len(fam) < 2:
        return []
    figs: list[tuple[str, tuple[str, int]]] = []
    for name in res.names:
        fig, ax = plt.subplots(figsize=(6.4, 2.6))
        t = np.array([datetime.fromtimestamp(r["time"], UTC) for r in fam])
        for r, tt in zip(fam, t, strict=True):
            v, s = r["values"][name]
            ax.errorbar(tt, v, yerr=_Z95 * s, fmt="o", ms=3, color=_colour(r, name), capsize=2)
        for g, ser in res.series.items():
            if name in ser["params"]:  # the drifting series' trend (weighted straight line)
                ts = np.array([rows[i]["time"] for i in ser["logs"]])
                vs = np.array([rows[i]["values"][name] for i in ser["logs"]])
                c = np.polyfit(ts - ts.min(), vs[:, 0], 1, w=1 / vs[:, 1])
                ends = np.array([0.0, np.ptp(ts)])
                ax.plot(
                    np.array([datetime.fromtimestamp(ts.min() + x, UTC) for x in ends]),
                    np.polyval(c, ends),
                    color="tab:orange",
                    label=f"drift {g} (p={ser['p']:.2g})",
                )
                ax.legend(fontsize=7)
        ax.set_ylabel(name)
        fig.autofmt_xdate()
        figs.append((f"{name} over time", png(fig)))
        plt.close(fig)
    return figs


def _fmt(x, digits=4) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return ""
    return f"{x:.{digits}g}" if isinstance(x, float | int) else html.escape(str(x))


def _html(rows, res, figs, alpha_fa) -> str:
    e = html.escape
    names = list(res.names) if res is not None else []
    head = "".join(f"<th>{e(n)}</th>" for n in names)
    body = []
    for r in rows:
        cls = " class='out'" if r["outlier"] else " class='drift'" if r["drift"] else ""
        cells = "".join(
            f"<td>{_fmt(r['values'][n][0])} ± {_fmt(r['values'][n][1], 2)}</td>"
            if n in r["values"]
            else "<td></td>"
            for n in names
        )
        when = (
            datetime.fromtimestamp(r["time"], UTC).strftime("%Y-%m-%d %H:%M:%S")
            if r["time"] is not None
            else ""
        )
        body.append(
            f"<tr{cls}><td>{e(r['log'])}</td><td>{e(r['unit'] or '')}</td><td>{when}</td>"
            f"{cells}<td>{_fmt(r['fit'])}</td><td>{_fmt(r['vfit'])}</td><td>{e(r['test'])}</td>"
            f"<td>{'yes' if r['outlier'] else ''}</td><td>{_fmt(r['outlier_p'], 3)}</td>"
            f"<td>{e(r['moved'])}</td><td>{'yes' if r['drift'] else ''}</td>"
            f"<td>{_fmt(r['drift_p'], 3)}</td><td>{e(r['error'])}</td></tr>"
        )
    n_ok = sum(r["ok"] for r in rows)
    flags = [r for r in rows if r["outlier"]]
    drifting = [] if res is None else [g for g, s in res.series.items() if s["drift"]]
    model = (
        "<p>Outliers: χ² test of each log's parameter vector against the pooled estimate of "
        "the other logs, with covariance = the log's own + the fleet's between-unit spread "
        "(DerSimonian–Laird) + the pooled estimate's; Holm-corrected over the logs. Drift: "
        "weighted regression of each parameter on time in each series, Bonferroni-corrected "
        f"over parameters and series. Family-wise false-alarm rate of each test: {alpha_fa:g}."
        "</p>"
    )
    flagged = ", ".join(f"{r['log']} ({r['moved']})" for r in flags)
    summary = (
        f"<p>{len(rows)} logs, {n_ok} fitted, {len(rows) - n_ok} failed; "
        f"outliers: {e(flagged) or 'none'}; "
        f"drifting series: {e(', '.join(drifting)) or 'none'}.</p>"
    )
    imgs = "".join(
        f"<figure><img alt='{e(t)}' width='{w}' src='data:image/png;base64,{p}'>"
        f"<figcaption>{e(t)}</figcaption></figure>"
        for t, (p, w) in figs
    )
    return (
        "<!doctype html><html><head><meta charset='utf-8'><title>fid fleet report</title>"
        "<style>body{font-family:sans-serif;margin:1em}table{border-collapse:collapse;"
        "font-size:12px}td,th{border:1px solid #ccc;padding:2px 5px}tr.out{background:#fdd}"
        "tr.drift{background:#fed}figure{display:inline-block}</style></head><body>"
        f"<h1>Fleet report</h1>{summary}{model}"
        "<table><tr><th>log</th><th>unit</th><th>time (UTC)</th>"
        f"{head}<th>fit %</th><th>validation fit %</th><th>residual test</th><th>outlier</th>"
        "<th>outlier p</th><th>moved</th><th>drift</th><th>drift p</th><th>error</th></tr>"
        + "".join(body)
        + f"</table>{imgs}</body></html>\n"
    )


def _rrd(path: Path, rows, res, *, force: bool) -> None:
    import rerun as rr

    with atomic_file(path, force=force, kind="fleet report") as tmp:
        rec = rr.RecordingStream("fid-fleet")
        rec.save(str(tmp))
        timed = all(r["time"] is not None for r in rows if r["in_family"])
        for j, r in enumerate(rows):
            if timed and r["time"] is not None:
                rec.set_time("log_time", timestamp=float(r["time"]))
            rec.set_time("log_index", sequence=j)
            for name, (v, s) in r["values"].items():
                rec.log(f"params/{name}/estimate", rr.Scalars(v))
                rec.log(f"params/{name}/lo95", rr.Scalars(v - _Z95 * s))
                rec.log(f"params/{name}/hi95", rr.Scalars(v + _Z95 * s))
            if r["fit"] is not None:
                rec.log("fit_percent/estimation", rr.Scalars(r["fit"]))
            if r["vfit"] is not None:
                rec.log("fit_percent/validation", rr.Scalars(r["vfit"]))
            rec.log(
                "flags",
                rr.TextLog(
                    f"{r['log']}: "
                    + ("failed: " + r["error"] if not r["ok"] else "ok")
                    + (f"; outlier ({r['moved']}, p={r['outlier_p']:.3g})" if r["outlier"] else "")
                    + (f"; drift (p={r['drift_p']:.3g})" if r["drift"] else "")
                    + (f"; residual test {r['test']}" if r["test"] else ""),
                    level="WARN" if r["outlier"] or r["drift"] or not r["ok"] else "INFO",
                ),
            )
        rec.flush()
        rec.disconnect()
        del rec


def write_fleet_report(runs, res, inputs, *, html=None, rrd=None, force: bool = False) -> dict:
    """Write the fleet report of a summary (HTML and/or Rerun), atomically.

    Parameters
    ----------
    runs : list of dict
        The summary's rows (:func:`fid.app.commands.summarise_dir`, with the flags).
    res : FleetResult or None
        The statistics (None when no log could be tested).
    inputs : dict
        What went into them: ``params``, ``times``, ``units``, ``family``.
    html, rrd : str or Path, optional
        The files to write.
    force : bool
        Replace existing files.

    Returns
    -------
    dict of str to Path
        The files written, by kind.
    """
    rows = _rows(runs, res, inputs)
    alpha_fa = res.false_alarm if res is not None else 0.01
    written = {}
    if html is not None:
        figs = _forest(rows, res) + _over_time(rows, res)
        with atomic_file(Path(html), force=force, kind="fleet report") as tmp:
            tmp.write_text(_html(rows, res, figs, alpha_fa))
        written["html"] = Path(html)
    if rrd is not None:
        _rrd(Path(rrd), rows, res, force=force)
        written["rrd"] = Path(rrd)
    return written
