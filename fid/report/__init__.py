"""The only writers: tables, run directories and reports. Every output is written atomically."""

from ._atomic import atomic_dir, atomic_file, check_writable_target
from ._run import SCHEMA, fit_json, signals_columns, write_run
from ._tables import TABLE_FORMATS, table_format, write_table

__all__ = [
    "SCHEMA",
    "TABLE_FORMATS",
    "fit_json",
    "signals_columns",
    "write_run",
    "atomic_dir",
    "atomic_file",
    "check_writable_target",
    "table_format",
    "write_table",
]
