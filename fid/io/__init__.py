"""The only readers: files in, :class:`~fid.types.Signals` out."""

from ._run import collect_runs, read_run
from ._signals import load, load_input
from ._tables import file_sha256, read_columns

__all__ = ["file_sha256", "load", "load_input", "read_columns", "read_run", "collect_runs"]
