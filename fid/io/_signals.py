"""From a table file to validated :class:`~fid.types.Signals`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import DataError, SpecError, describe_value
from ..types import Signals, SimulatedTruth, Source, uniform_dt
from ._tables import TABLE_READERS, check_input_file, file_sha256, read_columns, read_metadata

__all__ = ["load_input", "load_table", "uniform_dt"]


def _check_time(t: np.ndarray, name: str, path: Path) -> None:
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        i = int(bad[0])
        what = "repeated" if d[i] == 0 else "decreasing"
        raise DataError(
            f"time column {name!r} in {path.name} must be strictly increasing; "
            f"{what} at row {i + 2} ({describe_value(t[i])} then {describe_value(t[i + 1])})"
        )


def _finite(cols: dict[str, np.ndarray], path: Path, drop: bool) -> tuple[dict, int]:
    ok = np.ones(next(iter(cols.values())).size, dtype=bool)
    for v in cols.values():
        ok &= np.isfinite(v)
    n_bad = int(ok.size - ok.sum())
    if n_bad and not drop:
        i = int(np.flatnonzero(~ok)[0])
        name = next(k for k, v in cols.items() if not np.isfinite(v[i]))
        raise DataError(
            f"column {name!r} in {path.name} holds {describe_value(cols[name][i])} at row {i + 1} "
            f"({n_bad} non-finite rows in all); pass --drop-nonfinite to skip them"
        )
    if n_bad:
        cols = {k: v[ok] for k, v in cols.items()}
    return cols, n_bad


def load_table(
    path,
    *,
    t_col: str = "t",
    u_col: str | list[str] | tuple[str, ...] = "u",
    y_col: str | None = "y",
    drop_nonfinite: bool = False,
    min_samples: int = 2,
    dt: float | None = None,
) -> Signals:
    """Load t, u (and y) from a CSV or Parquet file.

    Parameters
    ----------
    path : str or Path
        A ``.csv``, ``.parquet`` or ``.pq`` file.
    t_col, u_col, y_col : str
        The columns of time (s), input and output; ``y_col`` None for an input-only file.
        ``u_col`` may name several inputs, ``"a,b"`` or a list (``Signals.inputs``, in order;
        ``Signals.u`` is the first).
    dt : float, optional
        The sampling interval in s of a file without a time column: t_k = k·dt (``t_col``
        is then not read).
    drop_nonfinite : bool
        Skip rows holding NaN/inf instead of refusing them.
    min_samples : int
        The fewest usable rows accepted.

    Returns
    -------
    Signals
        t relative to the first sample (``t0`` keeps it), the file's SHA-256, and the simulated
        truth when ``fid simulate`` wrote the file.

    Raises
    ------
    DataError
        A missing or unreadable file, a missing or non-numeric column, time not strictly
        increasing, non-finite rows (without ``drop_nonfinite``), too few rows.
    """
    path = Path(path)
    if path.suffix.lower() == ".mcap":
        raise DataError(
            f"{path.name} is an MCAP log, not a table: read it with fid.load(path, u=…, y=…) "
            "(fid fit LOG.mcap --u TOPIC[:FIELD] --y TOPIC[:FIELD])"
        )
    fmt = check_input_file(path, TABLE_READERS)
    u_cols = input_columns(u_col, "--u-col")
    if dt is not None and not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise SpecError(f"dt must be a positive number of seconds, got {describe_value(dt)}")
    names = ([] if dt is not None else [t_col]) + [*u_cols] + ([y_col] if y_col else [])
    if len(set(names)) != len(names):
        raise DataError(f"t, u and y must be different columns, got {', '.join(names)}")
    try:
        cols, _ = read_columns(path, names)
    except DataError as exc:
        if dt is None and str(exc).startswith(f"column {t_col!r} not in "):
            raise DataError(f"{exc}; a log without a time column needs --dt SECONDS") from None
        raise
    if dt is not None:  # no time column: the samples are dt apart
        t_col = "t"
        cols = {t_col: float(dt) * np.arange(next(iter(cols.values())).size), **cols}
    cols, n_bad = _finite(cols, path, drop_nonfinite)
    t = cols[t_col]
    if t.size < min_samples:
        raise DataError(f"{path.name} has {t.size} usable samples; need at least {min_samples}")
    _check_time(t, t_col, path)
    notes: tuple[str, ...] = (f"dropped {n_bad} non-finite rows",) if n_bad else ()
    if dt is not None:
        notes += (f"no time column: t = k·{dt:g} s (--dt)",)
    t0 = float(t[0])
    rel = t - t0
    return Signals(
        t=rel,
        u=tuple(cols[c] for c in u_cols),
        y=cols[y_col] if y_col else None,
        names={"t": t_col, "u": u_cols[0], "y": y_col},
        source=Source(str(path), file_sha256(path), fmt),
        dt=uniform_dt(rel),
        t0=t0,
        notes=notes,
        truth=SimulatedTruth.from_meta(read_metadata(path)),
        input_names=tuple(u_cols),
    )


def input_columns(value, flag: str) -> tuple[str, ...]:
    """The input columns (or signals) of ``--u-col a,b`` / repeated ``--u``: one or more,
    none named twice.

    Parameters
    ----------
    value : str or sequence of str
        ``"u"``, ``"a,b"`` or a list.
    flag : str
        How the message names the option.

    Returns
    -------
    tuple of str

    Raises
    ------
    SpecError
        No name, or a name given twice.
    """
    from ..errors import SpecError
    from ..inputs import split_list

    names = split_list(value)
    if not names:
        raise SpecError(f"{flag} must name at least one input, got {value!r}")
    twice = next((c for i, c in enumerate(names) if c in names[:i]), None)
    if twice is not None:
        raise SpecError(
            f"input {twice!r} is named twice in {flag} {','.join(names)}: each input once"
        )
    return names


def load_input(path) -> Signals:
    """An input signal t, u from a CSV/Parquet file (for ``fid simulate --input FILE``).

    Parameters
    ----------
    path : str or os.PathLike
        A ``.csv`` or ``.parquet`` file with columns ``t`` and ``u``.

    Returns
    -------
    Signals
        t and u (``y`` is None).

    Raises
    ------
    DataError
        As :func:`load_table`.
    """
    return load_table(path, t_col="t", u_col="u", y_col=None)
