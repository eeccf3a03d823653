"""Tables (CSV and Parquet), written atomically. Deterministic bytes for identical content."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SpecError
from ._atomic import atomic_file

__all__ = ["TABLE_FORMATS", "table_format", "write_table"]

TABLE_FORMATS = {".csv": "csv", ".parquet": "parquet"}


def table_format(path: Path, allowed=TABLE_FORMATS) -> str:
    ext = Path(path).suffix.lower()
    if ext not in allowed:
        raise SpecError(
            f"output {str(path)!r} must end in {' or '.join(allowed)}, "
            f"got {ext or 'no extension'!r}"
        )
    return allowed[ext]


def _arrow_table(columns: dict[str, np.ndarray], metadata: dict[str, str] | None):
    import pyarrow as pa

    table = pa.table({k: np.asarray(v) for k, v in columns.items()})
    if metadata:
        table = table.replace_schema_metadata({k: str(v) for k, v in metadata.items()})
    return table


def write_table(
    path: Path, columns: dict[str, np.ndarray], *, force: bool, metadata: dict | None = None
) -> Path:
    """Write columns to ``path`` (.csv or .parquet), atomically.

    CSV floats are the shortest strings that round-trip to the same float64, so a CSV read back
    gives bit-identical arrays; text is quoted only when some text cell needs it. Parquet keeps
    ``metadata`` in the schema.
    """
    fmt = table_format(path)
    table = _arrow_table(columns, metadata if fmt == "parquet" else None)
    with atomic_file(Path(path), force=force) as tmp:
        if fmt == "csv":
            import pyarrow.csv as pacsv

            # unquoted, unless a text cell holds a comma, quote or line break (a warning, a
            # selection reason): then every text cell is quoted, RFC 4180 style
            quote = any(
                any(ch in str(v) for v in np.asarray(c).ravel() for ch in ',"\r\n')
                for c in columns.values()
                if np.asarray(c).dtype.kind in "OUS"
            )
            opts = pacsv.WriteOptions(
                quoting_style="needed" if quote else "none", quoting_header="none"
            )
            pacsv.write_csv(table, tmp, write_options=opts)
        else:
            import pyarrow.parquet as pq

            pq.write_table(table, tmp, compression="zstd")
    return Path(path)
