"""Reading a run directory back (fit.json + signals.parquet)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import DataError
from ..record import FitRecord, RunEntry
from ._fit_json import read_fit_json

__all__ = ["collect_runs", "read_run"]


def read_run(run_dir) -> tuple[FitRecord, dict[str, np.ndarray]]:
    """fit.json as its record and signals.parquet as {column: array}.

    fit.json must be a valid fid.fit/1 document (``fid/io/fit.schema.json``) and
    signals.parquet must hold the numeric columns t, u, y, … of ``input.n_samples`` rows; else
    :class:`DataError` saying what is wrong, so ``fid report`` exits 4, not with a bug.

    Parameters
    ----------
    run_dir : str or os.PathLike
        A run directory written by ``fid fit``.

    Returns
    -------
    doc : FitRecord
        fit.json (schema ``fid.fit/1``, docs/formats.md).
    columns : dict of str to numpy.ndarray
        The columns of signals.parquet.

    Raises
    ------
    DataError
        fit.json or signals.parquet is missing, unreadable or not a valid fid document.
    """
    run_dir = Path(run_dir)
    fj, sp = run_dir / "fit.json", run_dir / "signals.parquet"
    for p in (fj, sp):
        if not p.is_file():
            raise DataError(f"{str(run_dir)!r} is not a fid run directory: {p.name} is missing")
    doc = read_fit_json(fj)
    return doc, _read_signals(sp, doc.input.n_samples)


def _read_signals(path: Path, n_samples: int) -> dict[str, np.ndarray]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, …: all mean unreadable
        first = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise DataError(f"{path.name} is not a readable Parquet file: {first}") from None
    names = table.column_names
    missing = [c for c in ("t", "u", "y") if c not in names]
    if missing:
        raise DataError(f"{path.name} lacks the column(s) {', '.join(missing)}")
    if len(set(names)) != len(names):
        raise DataError(f"{path.name} repeats a column name")
    if table.num_rows != n_samples:
        raise DataError(
            f"{path.name} holds {table.num_rows} rows; fit.json says input.n_samples = {n_samples}"
        )
    cols = {}
    for name in names:
        col = table.column(name)
        if not (pa.types.is_floating(col.type) or pa.types.is_integer(col.type)):
            raise DataError(f"column {name!r} of {path.name} is {col.type}, not numeric")
        cols[name] = np.asarray(col.to_numpy(), dtype=float)
    return cols


def collect_runs(out_dir) -> list[RunEntry]:
    """One record per sub-folder of a batch output: its fit.json, or the error it recorded.

    A folder counts when it holds fit.json or a ``status`` file (written by ``make batch``).

    Parameters
    ----------
    out_dir : str or os.PathLike
        The batch output folder (``make batch``'s OUT).

    Returns
    -------
    list of RunEntry
        Per run folder, in name order: ``log`` (the folder name), ``doc`` (fit.json's
        :class:`~fid.record.FitRecord`, or None) and ``error`` (the status line of a failed
        log, or None).

    Raises
    ------
    DataError
        ``out_dir`` is not a folder.
    """
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise DataError(f"batch output {str(out_dir)!r} is not a folder")
    rows = []
    for sub in sorted(p for p in out_dir.iterdir() if p.is_dir() and not p.name.startswith(".")):
        text = _status_line(sub / "status")
        doc = None
        if (sub / "fit.json").is_file() and (not text or text == "ok"):
            try:
                doc = read_fit_json(sub / "fit.json")
            except DataError as exc:
                text = str(exc)
        if doc is None and not text:
            continue
        rows.append(RunEntry(log=sub.name, doc=doc, error=None if doc else text))
    return rows


def _status_line(path: Path) -> str:
    """The first line of a run folder's ``status`` (at most 4 kB read; "" when there is none)."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return ""
    lines = head.decode("utf-8", errors="replace").strip().splitlines()
    return lines[0].strip() if lines else ""
