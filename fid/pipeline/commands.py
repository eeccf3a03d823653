"""What each ``fid`` command does, as library calls: files in, files out.

The CLI parses its options, calls one of these, and prints what it returns.
"""

from __future__ import annotations

import os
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

    check_writable_target(
        Path(out),
        force=force,
        kind="run directory",
        inputs=[data, spec.validate_data, spec.source],  # -o may not destroy what is read
        run_dir=True,
    )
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

    source = settings.get("input")
    inputs = [source] if isinstance(source, str) and os.path.exists(source) else []
    check_simulation_target(Path(out), encoding=encoding, force=force, inputs=inputs)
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
        ``progress(kind, done, total)`` as each report is written (``kind`` one of
        :data:`REPORT_KINDS`; ``fid.report.report_progress`` draws it).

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
    written = write_reports(Path(run_dir), doc, cols, force=force, progress=progress, **targets)
    return doc, written


def summarise_dir(out_dir, out, *, force: bool = False) -> list[dict]:
    """``fid summary``: tabulate a folder of run directories into ``out`` (.csv or .parquet).

    Parameters
    ----------
    out_dir : str or Path
        The folder (``make batch``'s OUT): one run directory per log.
    out : str or Path
        The summary table to write.
    force : bool
        Replace an existing table.

    Returns
    -------
    list of dict
        One row per log, with ``error`` set for a log that failed.
    """
    from ..io import collect_runs
    from ..report import write_summary

    runs = collect_runs(Path(out_dir))
    write_summary(Path(out), runs, force=force)
    return runs
