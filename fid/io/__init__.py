"""The only readers: files in, :class:`~fid.types.Signals` out."""

from ._batch import BATCH_RECORD, read_batch_record
from ._load import MCAP_OPTIONS, TABLE_OPTIONS, load
from ._mcap import load_mcap
from ._mcap_inspect import format_inspect, inspect_mcap
from ._model import load_run, run_from_doc
from ._run import collect_runs, read_run
from ._signals import load_input, load_table
from ._tables import file_sha256, read_columns

__all__ = [
    "BATCH_RECORD",
    "read_batch_record",
    "MCAP_OPTIONS",
    "TABLE_OPTIONS",
    "collect_runs",
    "file_sha256",
    "format_inspect",
    "inspect_mcap",
    "load",
    "load_input",
    "load_mcap",
    "load_run",
    "load_table",
    "read_columns",
    "read_run",
    "run_from_doc",
]
