"""``load``: one entry point for every log format, dispatched on the file's suffix."""

from __future__ import annotations

from pathlib import Path

from ..errors import SpecError
from ..types import Signals
from ._mcap import load_mcap
from ._signals import input_columns, load_table

__all__ = ["MCAP_OPTIONS", "TABLE_OPTIONS", "load", "with_reference"]

#: the selection options of each kind of log, with the flag that sets them in ``fid fit``
MCAP_OPTIONS = {
    "u": "--u",
    "y": "--y",
    "time": "--time",
    "align": "--align",
    "resample": "--resample",
    "recover": "--recover",
}
TABLE_OPTIONS = {"t_col": "--t-col", "u_col": "--u-col", "y_col": "--y-col", "dt": "--dt"}


def load(
    path,
    *,
    t_col: str | None = None,
    u_col: str | list[str] | tuple[str, ...] | None = None,
    y_col: str | None = None,
    dt: float | None = None,
    u: str | list[str] | tuple[str, ...] | None = None,
    y: str | None = None,
    time: str | None = None,
    align: str | None = None,
    resample: float | None = None,
    recover: bool | None = None,
    drop_nonfinite: bool = False,
    r: str | None = None,
) -> Signals:
    """Load a log's input and output, whatever its format (like mcap's ``make_reader``).

    ``.csv``, ``.parquet`` and ``.pq`` files are tables (columns ``t_col``, ``u_col``,
    ``y_col``); ``.mcap`` files are logs whose signals are picked by topic and field. An option
    of the other kind is refused rather than ignored.

    Parameters
    ----------
    path : str or Path
        The log.
    t_col, u_col, y_col : str, optional
        Table columns of time (s), input and output [default: t, u, y]; ``u_col`` may name
        several inputs (``"a,b"`` or a list; docs/several-inputs.md).
    dt : float, optional
        A table without a time column: its samples are ``dt`` seconds apart (``t_col`` is
        then refused).
    u, y : str
        MCAP signals as ``TOPIC[:FIELD]`` (required for an MCAP log); ``u`` may be a list of
        several inputs.
    time : str, optional
        MCAP time stamps: ``log``, ``publish`` or ``header`` [default: log].
    align : str, optional
        MCAP: u at y's stamps by ``zoh`` (the last u) or ``linear`` [default: zoh].
    resample : float, optional
        MCAP: interpolate u and y linearly onto a uniform grid of this step (s).
    recover : bool, optional
        MCAP: use what can be read of a truncated or corrupt file.
    drop_nonfinite : bool
        Skip samples holding NaN/inf instead of refusing them.
    r : str, optional
        A closed-loop log's reference (set-point): a table column, or an MCAP signal
        ``TOPIC[:FIELD]`` (aligned to y's stamps as an input is). It is read as one more
        input and returned as ``Signals.reference`` (its name ``names["r"]``).

    Returns
    -------
    Signals

    Raises
    ------
    SpecError
        An option that does not apply to this kind of log, or an MCAP log without u and y.
    DataError
        The file is missing, unreadable or unusable (see :func:`fid.io.load_table` and
        :func:`fid.io.load_mcap`).

    Examples
    --------
    >>> import fid
    >>> s = fid.load("sample_data/paper_example.parquet")
    >>> s.n_samples, s.dt
    (10001, 0.01)
    """
    path = Path(path)
    if recover is False:  # the default, whatever the kind of log
        recover = None
    given = {k: v for k, v in locals().items() if v is not None}
    if r is not None:  # the reference: read as a last input, then set apart
        given = {k: v for k, v in given.items() if k not in ("path", "r")}
        if path.suffix.lower() != ".mcap":
            given["u_col"] = [*input_columns(u_col or "u", "--u-col"), r]
        elif u is not None:  # (without u the check below says what is missing)
            given["u"] = [*([u] if isinstance(u, str) else u), r]
        return with_reference(load(path, **given))
    if path.suffix.lower() == ".mcap":
        missing = [MCAP_OPTIONS[k] for k in ("u", "y") if k not in given]
        if missing:
            raise SpecError(
                f"{' and '.join(missing)} TOPIC[:FIELD] must be given for an MCAP log "
                "(as flags or u/y in the pipeline file)"
            )
        cols = [flag for k, flag in TABLE_OPTIONS.items() if k in given]
        if cols:
            raise SpecError(
                f"{', '.join(cols)} apply to tables (CSV, Parquet); for an MCAP log use --u and --y"
            )
        return load_mcap(
            path,
            u=u if isinstance(u, (list, tuple)) else str(u),
            y=str(y),
            time=time or "log",
            align=align or "zoh",
            resample=resample,
            recover=bool(recover),
            drop_nonfinite=drop_nonfinite,
        )
    flags = [flag for k, flag in MCAP_OPTIONS.items() if k in given]
    if flags:
        raise SpecError(f"{', '.join(flags)} apply to .mcap logs, got {str(path)!r}")
    if dt is not None and t_col is not None:
        raise SpecError("give --t-col (a time column) or --dt (none, uniform samples), not both")
    return load_table(
        path,
        t_col=t_col or "t",
        u_col=u_col or "u",
        y_col=y_col or "y",
        drop_nonfinite=drop_nonfinite,
        dt=dt,
    )


def with_reference(s: Signals) -> Signals:
    """A log read with its reference as a last input, that input set apart (``load(…, r=…)``).

    Parameters
    ----------
    s : Signals
        The log, its last input the reference.

    Returns
    -------
    Signals
        The inputs before it, ``reference`` the last one and ``names["r"]`` its name (for an
        MCAP log its topic and field under ``selection["r"]``).
    """
    from dataclasses import replace

    *ins, ref = s.inputs
    *names, r_name = s.input_names
    selection = dict(s.source.selection)
    if "inputs" in selection:  # MCAP: the reference's topic and field under "r"
        *sel, selection["r"] = selection["inputs"]
        if len(sel) > 1:
            selection["inputs"] = sel
        else:
            selection.pop("inputs")
    names_d = dict(s.names) | {"u": names[0], "r": r_name}
    return replace(
        s,
        inputs=tuple(ins),
        input_names=tuple(names),
        names=names_d,
        reference=ref,
        source=replace(s.source, selection=selection),
    )
