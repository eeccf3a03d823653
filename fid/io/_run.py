"""Reading a run directory back (fit.json + signals.parquet)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import DataError

__all__ = ["collect_runs", "read_run"]


def read_run(run_dir) -> tuple[dict, dict[str, np.ndarray]]:
    """fit.json as a dict and signals.parquet as {column: array}.

    Parameters
    ----------
    run_dir : str or os.PathLike
        A run directory written by ``fid fit``.

    Returns
    -------
    doc : dict
        fit.json (schema ``fid.fit/1``, docs/formats.md).
    columns : dict of str to numpy.ndarray
        The columns of signals.parquet.

    Raises
    ------
    DataError
        fit.json or signals.parquet is missing, or fit.json is not valid JSON.
    """
    import pyarrow.parquet as pq

    run_dir = Path(run_dir)
    fj, sp = run_dir / "fit.json", run_dir / "signals.parquet"
    for p in (fj, sp):
        if not p.is_file():
            raise DataError(f"{str(run_dir)!r} is not a fid run directory: {p.name} is missing")
    try:
        doc = json.loads(fj.read_text())
    except json.JSONDecodeError as exc:
        raise DataError(f"{fj} is not valid JSON: {exc}") from None
    table = pq.read_table(sp)
    return doc, {name: table.column(name).to_numpy() for name in table.column_names}


def collect_runs(out_dir) -> list[dict]:
    """One record per sub-folder of a batch output: its fit.json, or the error it recorded.

    A folder counts when it holds fit.json or a ``status`` file (written by ``make batch``).

    Parameters
    ----------
    out_dir : str or os.PathLike
        The batch output folder (``make batch``'s OUT).

    Returns
    -------
    list of dict
        Per run folder, in name order: ``log`` (the folder name), ``doc`` (fit.json, or None)
        and ``error`` (the status line of a failed log, or None).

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
        status = sub / "status"
        text = status.read_text().strip() if status.is_file() else ""
        doc = None
        if (sub / "fit.json").is_file() and (not text or text == "ok"):
            try:
                doc = json.loads((sub / "fit.json").read_text())
            except json.JSONDecodeError as exc:
                text = f"fit.json is not valid JSON: {exc}"
        if doc is None and not text:
            continue
        rows.append({"log": sub.name, "doc": doc, "error": None if doc else text})
    return rows
