"""The run directory: fit.json (schema in docs/formats.md) and signals.parquet, written
atomically — of one log (:mod:`._run`) or of a joint run of several (:mod:`._joint_run`)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..record import SCHEMA, FitRecord
from ._atomic import atomic_dir
from ._joint_run import joint_fit_json, joint_signals_columns
from ._run import fit_json, signals_columns

if TYPE_CHECKING:
    from ..pipeline.joint import JointRunRecord
    from ..pipeline.record import RunRecord

__all__ = ["write_run"]


def write_run(
    run_dir,
    rec: RunRecord | JointRunRecord,
    *,
    force: bool = False,
    version: str | None = None,
    started: float | None = None,
) -> FitRecord:
    """Write RUN_DIR/fit.json and RUN_DIR/signals.parquet atomically.

    Parameters
    ----------
    run_dir : str or Path
        The run directory (its parent must exist).
    rec : RunRecord or JointRunRecord
        The run, from :func:`fid.fit_run` (a joint run of several logs: fit.json's ``logs``
        holds each log's record, signals.parquet a ``log`` column).
    force : bool
        Replace an existing run directory written by fid.
    version : str, optional
        The fid version recorded in fit.json [default: this fid's].
    started : float, optional
        ``time.perf_counter()`` when the command began: fit.json's ``timings_s`` then has
        ``write`` (signals.parquet) and ``total`` (the whole command) too.

    Returns
    -------
    FitRecord
        The run's record, as fit.json holds it.

    Raises
    ------
    OutputError
        ``run_dir`` exists (without ``force``) or cannot be written.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    if version is None:
        from .._version import __version__

        version = __version__
    from ..pipeline.joint import JointRunRecord

    t_write = time.perf_counter()
    if isinstance(rec, JointRunRecord):  # several logs: each log's record in fit.json's logs
        doc, columns = joint_fit_json(rec, version=version), joint_signals_columns(rec)
    else:
        doc, columns = fit_json(rec, version=version), signals_columns(rec)
    with atomic_dir(Path(run_dir), force=force) as tmp:
        table = pa.table(columns)
        table = table.replace_schema_metadata({"fid": json.dumps({"schema": SCHEMA})})
        # float columns split by byte plane before zstd (Parquet's BYTE_STREAM_SPLIT, read by
        # pyarrow, polars, duckdb, Spark): at 1e6 samples 17 % smaller, 2× faster to write and
        # 4× to read than dictionary-encoded doubles, which noisy signals defeat anyway
        floats = [f.name for f in table.schema if pa.types.is_floating(f.type)]
        pq.write_table(
            table,
            tmp / "signals.parquet",
            compression="zstd",
            use_dictionary=[f.name for f in table.schema if f.name not in floats],
            column_encoding={k: "BYTE_STREAM_SPLIT" for k in floats},
        )
        if started is not None:  # the write and the whole command, fit.json being last
            now = time.perf_counter()
            doc["timings_s"] = {**doc["timings_s"], "write": round(now - t_write, 4),
                                "total": round(now - started, 4)}  # fmt: skip
        record = FitRecord.from_json(doc)
        (tmp / "fit.json").write_text(
            json.dumps(record.to_json(), indent=2, allow_nan=False) + "\n"
        )
    return record
