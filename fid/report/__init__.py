"""The only writers: tables, run directories and reports. Every output is written atomically."""

from ._atomic import atomic_dir, atomic_file, check_writable_target
from ._tables import TABLE_FORMATS, table_format, write_table

__all__ = [
    "TABLE_FORMATS",
    "atomic_dir",
    "atomic_file",
    "check_writable_target",
    "table_format",
    "write_table",
]
