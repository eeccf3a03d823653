"""What each ``fid`` command does, as library calls: files in, files out.

The CLI parses its options, calls one of these, and prints what it returns.
"""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path
from typing import TYPE_CHECKING

from ..types import RunRecord, Signals
from .clock import Progress
from .fit import fit_run
from .simulate import SimulationRun, simulate_run

if TYPE_CHECKING:
    from ..spec import PipelineSpec

__all__ = [
    "REPORT_KINDS",
    "fit_to_dir",
    "load_signals",
    "report_dir",
    "simulate_to_file",
    "summarise_dir",
]


def load_signals(path, spec: PipelineSpec, *, explicit: Collection[str] = ()) -> Signals:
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
    return load(path, drop_nonfinite=spec.drop_nonfinite, **kw)


def fit_to_dir(
    data,
    out,
    spec: PipelineSpec,
    *,
    force: bool = False,
    explicit: Collection[str] = (),
    progress: Progress | None = None,
) -> tuple[RunRecord, dict]:
    """``fid fit``: load the log (and the validation log), fit it, write the run directory.

    Parameters
    ----------
    data : str or Path
        The log.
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
    FidError
        Whatever loading and fitting raise.
    """
    from .. import __version__
    from ..report import check_writable_target, write_run

    check_writable_target(Path(out), force=force, kind="run directory")
    signals = load_signals(data, spec, explicit=explicit)
    validation = None
    if spec.validate_data is not None:
        validation = load_signals(spec.validate_data, spec, explicit=explicit)
    total = [1]

    def relay(stage: str, done: int, n: int) -> None:
        total[0] = n
        if progress is not None:
            progress(stage, done, n)

    record = fit_run(signals, spec, validation=validation, progress=relay)
    relay("write", total[0], total[0])
    doc = write_run(Path(out), record, force=force, version=__version__)
    return record, doc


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
        duration, noise_std, seed, intersample).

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
    from ..report import check_simulation_target, write_simulation

    check_simulation_target(Path(out), encoding=encoding, force=force)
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
) -> tuple[dict, dict[str, Path]]:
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
        ``progress(stage, done, total)`` as each report starts.

    Returns
    -------
    dict, dict of str to Path
        The run's fit.json document and the reports written, by kind.

    Raises
    ------
    SpecError
        ``only`` names no known kind.
    DataError
        The run directory is missing or unreadable.
    OutputError
        A report cannot be written.
    """
    from ..errors import SpecError
    from ..io import read_run
    from ..report import default_report_paths, write_reports

    wanted = (
        REPORT_KINDS if only is None else tuple(k.strip() for k in only.split(",") if k.strip())
    )
    bad = [k for k in wanted if k not in REPORT_KINDS]
    if bad or not wanted:
        raise SpecError(f"--only takes {', '.join(REPORT_KINDS)}, got {only!r}")
    doc, cols = read_run(Path(run_dir))
    paths = default_report_paths(Path(run_dir))
    given = {"rrd": rrd, "mcap": mcap, "html": html}
    targets = {k: (given[k] or paths[k]) if k in wanted else None for k in REPORT_KINDS}
    count = [0]

    def step(stage: str) -> None:
        if progress is not None:
            progress(stage, count[0], len(wanted))
        count[0] += 1

    written = write_reports(Path(run_dir), doc, cols, force=force, progress=step, **targets)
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
) -> list[dict]:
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

    Returns
    -------
    list of dict
        One row per log: ``log``, ``doc``, ``error`` (set for a log that failed), ``batch``
        (its fid batch record or None) and the fleet columns (``outlier``, ``outlier_p``,
        ``outlier_params``, ``drift``, ``drift_p``, ``time``, ``unit``).
    """
    from ..batch._table import fleet_columns
    from ..io import collect_runs, read_batch_record
    from ..report import write_summary

    runs = collect_runs(Path(out_dir))
    for r in runs:
        r["batch"] = read_batch_record(Path(out_dir) / r["log"])
    cols, res, inputs = fleet_columns(
        runs, time_pattern=time_pattern, unit_pattern=unit_pattern, false_alarm=false_alarm
    )
    if html is not None or rrd is not None:  # checked before anything is written
        from ..report import check_writable_target

        for p in (html, rrd):
            if p is not None:
                check_writable_target(Path(p), force=force, kind="fleet report")
    write_summary(Path(out), runs, force=force, extra=cols)
    for i, r in enumerate(runs):
        r.update({k: (v[i].item() if hasattr(v[i], "item") else v[i]) for k, v in cols.items()})
    if html is not None or rrd is not None:
        from ..report import write_fleet_report

        write_fleet_report(runs, res, inputs, html=html, rrd=rrd, force=force)
    return runs
