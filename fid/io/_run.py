"""Reading a run directory back (fit.json + signals.parquet)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import DataError

__all__ = ["read_run"]


def read_run(run_dir) -> tuple[dict, dict[str, np.ndarray]]:
    """fit.json as a dict and signals.parquet as {column: array}."""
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
