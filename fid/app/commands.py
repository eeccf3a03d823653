"""What each ``fid`` command does, as library calls: files in, files out.

The CLI parses its options, calls one of these, and prints what it returns.
"""

from __future__ import annotations

import os
import time
from collections.abc import Collection
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import DataError, NoModelError, SpecError
from ..pipeline.clock import Progress
from ..pipeline.record import RunRecord
from ..pipeline.run import fit_run
from ..pipeline.simulate import SimulationRun, simulate_run
from ..types import Signals

if TYPE_CHECKING:
    from ..pipeline.joint import JointRunRecord
    from ..record import FitRecord, RunEntry
    from ..spec import PipelineSpec

__all__ = [
    "REPORT_KINDS",
    "Prediction",
    "export_model",
    "export_to_file",
    "predict_signals",
    "predict_to_file",
    "fit_to_dir",
    "load_signals",
    "report_dir",
    "simulate_to_file",
    "summarise_dir",
]


def load_signals(
    path, spec: PipelineSpec, *, explicit: Collection[str] = (), reference: bool = True
) -> Signals:
    """Load a log with the selection settings of ``spec``.

    MCAP settings apply to ``.mcap`` logs and column names to tables. A setting of the other
    kind is refused when it was given explicitly (its name in ``explicit``: a command-line
    flag) and ignored when it came from a pipeline file, so that one pipeline file serves
    both kinds of log.

    Parameters
    ----------
    path : str or Path
        The log.
    spec : PipelineSpec
        The run's settings.
    explicit : collection of str
        The spec keys given explicitly (``u``, ``time``, ``t_col`` …).
    reference : bool
        Read the reference ``spec.r`` too (a validation log is read without it).

    Returns
    -------
    Signals

    Raises
    ------
    SpecError, DataError
        As :func:`fid.io.load`.
    """
    from ..io import MCAP_OPTIONS, TABLE_OPTIONS, load

    mcap = Path(path).suffix.lower() == ".mcap"
    kw = {k: getattr(spec, k) for k in MCAP_OPTIONS if mcap or k in explicit}
    kw |= {k: getattr(spec, k) for k in TABLE_OPTIONS if not mcap or k in explicit}
    if kw.get("dt") is None:
        kw.pop("dt", None)
    elif "t_col" not in explicit:  # --dt: no time column is read
        kw.pop("t_col", None)
    if reference and spec.r is not None:
        kw["r"] = spec.r
    return load(path, drop_nonfinite=spec.drop_nonfinite, **kw)


def fit_to_dir(
    data,
    out,
    spec: PipelineSpec,
    *,
    force: bool = False,
    explicit: Collection[str] = (),
    progress: Progress | None = None,
) -> tuple[RunRecord | JointRunRecord, FitRecord]:
    """``fid fit``: load the log (and the validation log), fit it, write the run directory.

    Parameters
    ----------
    data : str or Path, or a list of them
        The log, or several: one model fitted to all of them jointly (docs/joint.md); an
        empty list: ``spec.logs``, relative to its pipeline file (``spec.source``).
    out : str or Path
        The run directory to write (fit.json, signals.parquet).
    spec : PipelineSpec
        The settings.
    force : bool
        Replace an existing run directory written by fid.
    explicit : collection of str
        The spec keys given as flags (see :func:`load_signals`).
    progress : callable, optional
        ``progress(stage, done, total)``; the last stage is ``write``.

    Returns
    -------
    RunRecord, dict
        The run and the fit.json document written.

    Raises
    ------
    OutputError
        ``out`` exists (without ``force``) or cannot be written.
    NoModelError
        The run was written but no method gave a stable model (its ``record`` and ``doc``
        attributes hold what was written).
    DataError
        The fit would need more memory than is left (fid.pipeline.memory), said before it
        starts.
    FidError
        Whatever loading and fitting raise.
    """
    from .._version import __version__
    from ..report import check_writable_target, write_run

    paths = list(data) if isinstance(data, list | tuple) else [data]
    if not paths and spec.logs:  # the pipeline file's logs, relative to the file
        base = Path(spec.source).parent if spec.source else Path()
        paths = [base / p for p in spec.logs]
    if not paths:
        raise SpecError(
            "fid fit needs a log: name it (or several) on the command line, or list them as "
            "logs = [...] in the pipeline file"
        )
    check_writable_target(
        Path(out),
        force=force,
        kind="run directory",
        inputs=[*paths, spec.validate_data, spec.source],  # -o may not destroy what is read
        run_dir=True,
    )
    started = time.perf_counter()
    logs = []
    for path in paths:
        logs.append(load_signals(path, spec, explicit=explicit))
        _check_memory(logs[-1], spec)
    signals: Signals | list[Signals] = logs[0] if len(logs) == 1 else logs
    validation = None
    if spec.validate_data is not None:
        validation = load_signals(spec.validate_data, spec, explicit=explicit, reference=False)
    loaded = round(time.perf_counter() - started, 4)
    total = [1]

    def relay(stage: str, done: int, n: int) -> None:
        total[0] = n
        if progress is not None:
            progress(stage, done, n)

    record = fit_run(signals, spec, validation=validation, progress=relay)
    record = replace(record, timings={"load": loaded, **record.timings})
    relay("write", total[0], total[0])
    doc = write_run(Path(out), record, force=force, version=__version__, started=started)
    if isinstance(record, RunRecord) and record.selected is None:  # written, but no model
        err = NoModelError(str(out), no_model_reasons(record))
        err.record, err.doc = record, doc  # the CLI still shows the tables and warnings
        raise err
    return record, doc


def no_model_reasons(record: RunRecord) -> str:
    """Why no method of ``record`` gave a model: each method's instability or failure.

    Parameters
    ----------
    record : RunRecord
        A run whose ``selected`` is None.

    Returns
    -------
    str
        One clause per method, e.g. ``ls unstable (Matignon margin -1.56 rad); srivc failed: …``.
    """
    parts = []
    for name, r in record.results.items():
        if r.fit_percent is None:
            margin = r.stability_margin
            parts.append(
                f"{name} unstable (Matignon margin {margin:.3g} rad)"
                if margin is not None and not margin > 0
                else f"{name} not simulated"
            )
    for name in record.spec.methods:  # those that failed left "name: failed — why"
        parts += [
            f"{name} failed: {w.split(' — ', 1)[1]}"
            for w in record.warnings
            if w.startswith(f"{name}: failed — ")
        ]
    return "; ".join(parts) or "nothing was estimated"


def _check_memory(signals: Signals, spec: PipelineSpec) -> None:
    """Before the fit: refuse a log too large for the memory left, warn when it is tight
    (fid.pipeline.memory)."""
    import warnings

    from ..pipeline.memory import MemoryLimitWarning, check_fit_memory

    text = check_fit_memory(signals.n_samples, spec, signals.n_inputs)
    if text:
        warnings.warn(text, MemoryLimitWarning, stacklevel=3)


def simulate_to_file(
    out, *, force: bool = False, encoding: str | None = None, **settings
) -> SimulationRun:
    """``fid simulate``: simulate a record and write it as CSV, Parquet or MCAP (by suffix).

    Parameters
    ----------
    out : str or Path
        ``.csv``, ``.parquet`` or ``.mcap``.
    force : bool
        Replace an existing file.
    encoding : str, optional
        MCAP message encoding, ``json`` or ``ros2`` [default: json]; only for ``.mcap``.
    **settings
        The arguments of :func:`fid.pipeline.simulate_run` (num, den, alpha, x0, input, dt,
        duration, noise_std, seed, intersample, delay).

    Returns
    -------
    SimulationRun

    Raises
    ------
    SpecError
        A bad model or setting, or ``encoding`` for a table.
    OutputError
        ``out`` exists (without ``force``) or cannot be written.
    """
    from ..excitation import KINDS
    from ..io import load_input
    from ..report import check_simulation_target, write_simulation

    source = settings.get("input")
    sources = [source] if isinstance(source, str) else list(source or [])
    inputs = [v for v in sources if isinstance(v, str) and os.path.exists(v)]
    check_simulation_target(Path(out), encoding=encoding, force=force, inputs=inputs)
    if any(isinstance(v, str) and v not in KINDS for v in sources):  # input files: loaded here
        loaded = [load_input(v) if isinstance(v, str) and v not in KINDS else v for v in sources]
        settings = {**settings, "input": loaded}
    run = simulate_run(**settings)
    write_simulation(Path(out), run.columns, run.meta, encoding=encoding, force=force)
    return run


REPORT_KINDS = ("rrd", "mcap", "html")


def report_dir(
    run_dir,
    *,
    only: str | None = None,
    rrd=None,
    mcap=None,
    html=None,
    force: bool = False,
    progress: Progress | None = None,
    zoom: str | tuple[float, float] | None = None,
) -> tuple[FitRecord, dict[str, Path]]:
    """``fid report``: read a run directory and write its reports.

    Parameters
    ----------
    run_dir : str or Path
        A run directory written by ``fid fit``.
    only : str, optional
        Comma-separated kinds to write, among ``rrd``, ``mcap``, ``html`` [default: all].
    rrd, mcap, html : str or Path, optional
        Where to write each report [default: RUN_DIR/report.{rrd,mcap,html}].
    force : bool
        Replace existing reports written outside RUN_DIR (those inside are regenerated).
    progress : callable, optional
        ``progress(kind, done, total)`` as each report is written (``kind`` one of
        :data:`REPORT_KINDS`; ``fid.report.report_progress`` draws it).
    zoom : str or (float, float), optional
        report.html's zoomed window, ``"START:END"`` or (START, END) in seconds from the
        log's start [default: the last few time constants of the selected model].

    Returns
    -------
    dict, dict of str to Path
        The run's fit.json document and the reports written, by kind.

    Raises
    ------
    SpecError
        ``only`` names no known kind, or ``zoom`` is not START < END or holds fewer than 2
        samples.
    DataError
        The run directory is missing or unreadable.
    OutputError
        A report cannot be written.
    """
    from ..errors import SpecError
    from ..io import read_run
    from ..io._fit_json import run_logs
    from ..report import default_report_paths, write_reports
    from ..report._figures import parse_zoom

    wanted = (
        REPORT_KINDS if only is None else tuple(k.strip() for k in only.split(",") if k.strip())
    )
    bad = [k for k in wanted if k not in REPORT_KINDS]
    if bad or not wanted:
        raise SpecError(f"--only takes {', '.join(REPORT_KINDS)}, got {only!r}")
    span = parse_zoom(zoom) if isinstance(zoom, str) else zoom
    if span is not None:
        span = parse_zoom(f"{float(span[0])!r}:{float(span[1])!r}")  # the checks of a string
    doc, cols = read_run(Path(run_dir))
    paths = default_report_paths(Path(run_dir))
    given = {"rrd": rrd, "mcap": mcap, "html": html}
    targets = {k: (given[k] or paths[k]) if k in wanted else None for k in REPORT_KINDS}
    logs, digests = run_logs(doc)
    written = write_reports(
        Path(run_dir),
        doc,
        cols,
        force=force,
        progress=progress,
        zoom=span,
        inputs=logs,
        digests=digests,
        **targets,
    )
    return doc, written


def summarise_dir(
    out_dir,
    out,
    *,
    force: bool = False,
    time_pattern: str | None = None,
    unit_pattern: str | None = None,
    false_alarm: float = 0.01,
    html=None,
    rrd=None,
    logs: dict[str, str | None] | None = None,
) -> list[RunEntry]:
    """``fid summary``: tabulate a folder of run directories into ``out`` (.csv or .parquet),
    with the fleet's outlier and drift flags, and optionally the fleet report.

    Parameters
    ----------
    out_dir : str or Path
        The folder (``fid batch``'s or ``make batch``'s OUT): one run directory per log.
    out : str or Path
        The summary table to write.
    force : bool
        Replace an existing table (and fleet reports).
    time_pattern : str, optional
        A regular expression finding each log's time in its file name (group ``t``); without
        it, fit.json's ``input.t0`` when every log has one.
    unit_pattern : str, optional
        A regular expression finding each log's unit in its file name (group ``unit``):
        drift is tested per unit.
    false_alarm : float
        Family-wise false-alarm rate of the outlier test and of the drift test.
    html, rrd : str or Path, optional
        Write the fleet report as HTML and as a Rerun recording.
    logs : dict of str to (str or None), optional
        ``fid batch``'s outcome per run name: None for a log that succeeded, else its error.
        Every one of them is a row, whatever its folder holds (a foreign folder, one that
        could not be written), with that error.

    Returns
    -------
    list of RunEntry
        One per log: ``log``, ``doc``, ``error`` (set for a log that failed), ``batch`` (its
        fid batch record or None) and ``fleet``, the fleet columns (``outlier``,
        ``outlier_p``, ``outlier_params``, ``drift``, ``drift_p``, ``time``, ``unit``).
    """
    from ..fleet import fleet_columns
    from ..io import collect_runs, read_batch_record
    from ..report import TABLE_FORMATS, table_format, write_summary

    table_format(Path(out), TABLE_FORMATS)  # the settings first, before any run is read
    fleet_columns([], time_pattern=time_pattern, unit_pattern=unit_pattern, false_alarm=false_alarm)
    runs = [
        replace(r, batch=read_batch_record(Path(out_dir) / r.log))
        for r in _batch_rows(collect_runs(Path(out_dir)), logs)
    ]
    cols, res, inputs = fleet_columns(
        runs, time_pattern=time_pattern, unit_pattern=unit_pattern, false_alarm=false_alarm
    )
    if html is not None or rrd is not None:  # checked before anything is written
        from ..report import check_writable_target

        for p in (html, rrd):
            if p is not None:
                check_writable_target(Path(p), force=force, kind="fleet report")
    write_summary(Path(out), runs, force=force, extra=cols)
    runs = [replace(r, fleet={k: _item(v[i]) for k, v in cols.items()}) for i, r in enumerate(runs)]
    if html is not None or rrd is not None:
        from ..report import write_fleet_report

        write_fleet_report(runs, res, inputs, html=html, rrd=rrd, force=force)
    return runs


def _item(v):
    """A numpy scalar as the Python number it holds (a fleet column of one log)."""
    return v.item() if hasattr(v, "item") else v


def _batch_rows(runs: list[RunEntry], logs: dict[str, str | None] | None) -> list[RunEntry]:
    """The rows of a folder, with each of a batch's logs as the batch saw it: its own error
    when it failed (its folder may hold nothing of it, or an earlier attempt), a row for a
    log whose folder holds no run."""
    from ..record import RunEntry

    if logs is None:
        return runs
    by_name = {r.log: r for r in runs}
    for name, error in logs.items():
        row = by_name.get(name)
        if error is None and row is not None and row.doc is not None:
            continue
        if error is None:
            error = "the batch reported it ok, but its run folder holds no readable fit.json"
        error = error if error.startswith("fid: error: ") else f"fid: error: {error}"
        if row is None or row.error != error:  # as a status line says it
            by_name[name] = RunEntry(log=name, doc=None, error=error)
    return [by_name[k] for k in sorted(by_name)]


@dataclass(frozen=True)
class Prediction:
    """What ``fid predict`` computed (and wrote).

    Attributes
    ----------
    method : str
        The run's estimate used.
    columns : dict of str to ndarray
        ``t, u, y_hat`` and, when the log has y, ``y`` and ``residual`` (= y − ŷ).
    fit_percent : float or None
        Against y (None without y).
    x0 : ndarray or None
        The new log's initial pseudo-state (``--ic``), else None (from rest).
    """

    method: str
    columns: dict
    fit_percent: float | None
    x0: Any = None


def predict_signals(run, signals: Signals, *, method: str | None = None, ic: bool = False):
    """Simulate a run's model on another log (``fid predict`` without the writing).

    Parameters
    ----------
    run : FittedRun
        From :func:`fid.load_run`.
    signals : Signals
        The new log (its y is optional).
    method : str, optional
        The estimate to use [default: the selected one].
    ic : bool
        Estimate the new log's x(0) with θ fixed (needs y) instead of starting from rest.

    Returns
    -------
    Prediction

    Raises
    ------
    SpecError
        ``method`` is not in the run, or ``ic`` without y.
    UnstableError
        The model is unstable.
    """
    import numpy as np

    from ..errors import SpecError
    from ..predict import estimate_initial_state, predict_output
    from ..prefilter import make_grid
    from ..validation import fit_percent

    est = run.estimate(method)
    name = method if method is not None else str(run.selected)
    y0 = est.y0 or 0.0
    G = est.model.check_stable(f"the {name} model's denominator")
    models = est.models if len(est.models) > 1 else G  # one model per input
    if len(est.models) != signals.n_inputs:
        raise SpecError(
            f"the {name} model has {len(est.models)} input(s) and the log "
            f"{signals.n_inputs}: name one input per numerator (--u-col a,b or repeated --u)"
        )
    has_y = signals.y is not None
    y = np.asarray(signals.y) if has_y else np.zeros(signals.n_samples)
    grid = make_grid(replace(signals, y=y), run.intersample)
    x0 = None
    if ic and not has_y:
        raise SpecError("--ic needs the log's output y to estimate x(0) from")
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below, in words
        if ic:
            x0, y_hat = estimate_initial_state(models, grid, y, delay=est.delays, u0=est.u0s, y0=y0)
        else:  # every input less its rest level (the run's, given or estimated)
            y_hat = predict_output(models, grid, delay=est.delays, u0=est.u0s, y0=y0)
    _check_finite_prediction(name, np.asarray(signals.t), y_hat)
    cols = {"t": np.asarray(signals.t), "u": np.asarray(signals.u)}
    cols |= {f"u{i}": np.asarray(v) for i, v in enumerate(signals.inputs[1:], start=2)}
    cols["y_hat"] = y_hat
    fp = None
    if has_y:
        cols |= {"y": y, "residual": y - y_hat}
        fp = fit_percent(y, y_hat)
    return Prediction(name, cols, fp, x0)


def _check_finite_prediction(method: str, t, y_hat) -> None:
    """DataError when ŷ is not finite: the model (from a file) or the log's input overflows."""
    import numpy as np

    bad = ~np.isfinite(y_hat)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise DataError(
            f"the {method} model's prediction is not finite from t = {float(t[i]):g} s (sample "
            f"{i + 1} of {y_hat.size}): the model or this log's input overflows a double"
        )


def _load_any(data, options: dict) -> Signals:
    """A log with the given loading options; a table without a y column is read without y
    (a y column holding NaN is refused like any other, not dropped)."""
    from ..io import load, load_table, read_columns

    given = {k: v for k, v in options.items() if v is not None and v is not False}
    try:
        return load(data, **given)
    except DataError:
        if Path(data).suffix.lower() == ".mcap" or "y_col" in given:
            raise
        u_col = given.get("u_col", "u")
        try:
            sig = load_table(
                data,
                t_col=given.get("t_col", "t"),
                u_col=u_col,
                y_col=None,
                drop_nonfinite=bool(given.get("drop_nonfinite", False)),
                dt=given.get("dt"),
            )
            first = u_col.split(",")[0] if isinstance(u_col, str) else u_col[0]
            _, found = read_columns(Path(data), [first])
        except DataError:
            raise
        if "y" in found:  # y is there and was refused for a reason of its own: say it
            raise
        return sig


def predict_to_file(
    run_dir,
    data,
    out,
    *,
    method: str | None = None,
    ic: bool = False,
    force: bool = False,
    encoding: str | None = None,
    **load_options,
) -> Prediction:
    """``fid predict``: the run's model on another log's input, written as CSV/Parquet/MCAP.

    Parameters
    ----------
    run_dir : str or Path
        A run directory written by ``fid fit``.
    data : str or Path
        The new log (``.csv``/``.parquet`` with t, u and optionally y, or ``.mcap``).
    out : str or Path
        ``.csv``, ``.parquet`` or ``.mcap``.
    method : str, optional
        The run's estimate to use [default: the selected one].
    ic : bool
        Estimate the log's x(0) with θ fixed.
    force : bool
        Replace an existing output.
    encoding : str, optional
        MCAP message encoding (``json`` or ``ros2``).
    **load_options
        The loading options of :func:`fid.io.load` (t_col, dt, u_col, y_col, u, y, time,
        align, resample, recover, drop_nonfinite).

    Returns
    -------
    Prediction
    """
    from ..io import load_run
    from ..io._fit_json import run_logs
    from ..report import check_simulation_target, write_simulation

    check_simulation_target(
        Path(out), encoding=encoding, force=force, inputs=[data], inside=[run_dir]
    )
    run = load_run(run_dir)
    paths, digests = run_logs(run.record)
    check_simulation_target(
        Path(out),
        encoding=encoding,
        force=force,
        inputs=[data, *paths],
        inside=[run_dir],
        digests=digests,
    )
    signals = _load_any(data, load_options)
    pred = predict_signals(run, signals, method=method, ic=ic)
    meta = {
        "prediction": {
            "run": str(run_dir),
            "method": pred.method,
            "model": {
                "num": run.estimate(method).model.num.tolist(),
                "den": run.estimate(method).model.den.tolist(),
                "alpha": run.estimate(method).model.alpha,
                **(
                    {"inputs": [{"num": G.num.tolist()} for G in run.estimate(method).models]}
                    if len(run.estimate(method).models) > 1
                    else {}
                ),
            },
            "input": {"path": signals.source.path, "sha256": signals.source.sha256},
            "intersample": run.intersample,
            "x0": None if pred.x0 is None else [float(v) for v in pred.x0],
            "fit_percent": pred.fit_percent,
        }
    }
    write_simulation(Path(out), pred.columns, meta, encoding=encoding, force=force)
    return pred


def export_model(
    run_dir,
    *,
    band: tuple[float, float] | None = None,
    order: int = 6,
    method: str | None = None,
) -> dict:
    """The ``fid.model/1`` document of a run's model (see docs/model.md).

    Parameters
    ----------
    run_dir : str or Path
        A run directory.
    band : tuple of float, optional
        The rational approximation's band, rad/s [default: the run's frequency grid].
    order : int
        Oustaloup's N [default: 6].
    method : str, optional
        [default: the selected one].

    Returns
    -------
    dict
    """
    import numpy as np

    from .._version import __version__
    from ..frequency import response_covariance
    from ..io import load_run
    from ..report._export import MODEL_SCHEMA

    run = load_run(run_dir)
    est = run.estimate(method)
    name = method if method is not None else run.selected
    G = est.model
    G.check_stable(f"the {name} model's denominator")  # as fid predict: no unstable model
    C, extra = response_covariance(est)
    names = [f"a{i}" for i in range(1, G.n + 1)] + [f"b{j}" for j in range(1, G.m + 1)]
    several = len(est.models) > 1
    rat = run.rational(band, order, method=method, input=0 if several else None)
    x0 = est.x0
    doc: dict[str, Any] = {
        "schema": MODEL_SCHEMA,
        "fid_version": __version__,
        "source": {
            "run": str(run_dir),
            "input": run.record.input.path,
            "sha256": run.record.input.sha256,
        },
        "method": name,
        "form": "G(s) = (b1 s^((m-1)a) + ... + bm) / (s^(na) + a1 s^((n-1)a) + ... + an)",
        "model": {
            "alpha": G.alpha,
            "num": G.num.tolist(),
            "den": G.den.tolist(),
            "direct": G.direct,  # b1 when m = n + 1 (biproper), else 0
            "x0_fitted_log": None if x0 is None else list(x0),
            "delay": est.delays[0],
        },
        "uncertainty": None
        if C is None
        else {
            "parameters": names + list(extra),
            "cov": [[float(v) if np.isfinite(v) else None for v in row] for row in C],
        },
        "operating_point": {  # the estimate's levels, given or estimated
            "u0": est.u0s[0],
            "y0": est.y0 or 0.0,
            "note": "the plant at rest at (u0, y0) before t0: y = y0 + G(s)[u - u0]",
        },
        "intersample": run.intersample,
        "metrics": None if run.metrics is None else run.metrics.to_json(),
        "rational": rat.to_dict(),
    }
    if several:  # every input: N_i/D e^{−τ_i s} with its level and its own approximation
        doc["form"] = "y = y0 + sum_i G_i(s) e^(-tau_i s) [u_i - u0_i], G_i = N_i(s^a)/D(s^a)"
        listed = run.record.model.inputs if run.record.model else ()  # names, inter-sample
        doc["model"]["inputs"] = [
            {
                "name": listed[i].name if i < len(listed) else f"u{i + 1}",
                "num": Gi.num.tolist(),
                "direct": Gi.direct,
                "delay": tau,
                "u0": u0,
                "intersample": listed[i].intersample if i < len(listed) else None,
                "rational": (
                    rat if i == 0 else run.rational(band, order, method=method, input=i)
                ).to_dict(),
            }
            for i, (Gi, tau, u0) in enumerate(zip(est.models, est.delays, est.u0s, strict=True))
        ]
        doc["operating_point"]["u0_inputs"] = list(est.u0s)
        doc["operating_point"]["note"] = (
            "the plant at rest at (u0_i, y0) before t0: y = y0 + sum_i G_i(s)[u_i - u0_i]"
        )
    return doc


def export_to_file(
    run_dir,
    out,
    *,
    band: tuple[float, float] | None = None,
    order: int = 6,
    method: str | None = None,
    matlab=None,
    force: bool = False,
) -> dict:
    """``fid export``: write :func:`export_model`'s document (and a MATLAB script).

    Parameters
    ----------
    run_dir : str or Path
        A run directory written by ``fid fit``.
    out : str or Path
        The model document to write (``model.json``, schema fid.model/1).
    band : (float, float), optional
        The band (rad/s) of the rational approximation [default: the run's excited band].
    order : int
        The order of the Oustaloup approximation of s^α.
    method : str, optional
        The estimate to export [default: the selected one].
    matlab : str or Path, optional
        Also write a MATLAB script building the FOMCON ``fotf`` and the rational ``zpk``.
    force : bool
        Replace existing files.

    Returns
    -------
    dict
        The document written.
    """
    from ..io import load_run
    from ..io._fit_json import run_logs
    from ..report._export import check_model_targets, write_model

    targets = [Path(out)] + ([Path(matlab)] if matlab is not None else [])
    paths, digests = run_logs(load_run(run_dir).record)
    check_model_targets(targets, force=force, inside=[run_dir], inputs=paths, digests=digests)
    doc = export_model(run_dir, band=band, order=order, method=method)
    write_model(Path(out), doc, matlab=None if matlab is None else Path(matlab), force=force)
    return doc
