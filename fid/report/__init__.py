"""The only writers: tables, run directories and reports. Every output is written atomically."""

from ._atomic import atomic_dir, atomic_file, check_writable_target
from ._batch import write_summary
from ._batch_run import commit_batch_run, write_failed_batch_run
from ._fleet import write_fleet_report
from ._mcap_signals import write_signals_mcap as write_signals_mcap
from ._progress import report_progress, stage_progress
from ._reports import default_report_paths, write_reports
from ._run import SCHEMA, fit_json, fit_summary_line, signals_columns
from ._simulation import SIMULATION_FORMATS, check_simulation_target, write_simulation
from ._summary import print_logs_table, print_summary, summary_markdown
from ._tables import TABLE_FORMATS, table_format, write_table
from ._write import write_run

__all__ = [
    "write_fleet_report",
    "commit_batch_run",
    "write_failed_batch_run",
    "SCHEMA",
    "SIMULATION_FORMATS",
    "check_simulation_target",
    "fit_summary_line",
    "write_simulation",
    "default_report_paths",
    "print_logs_table",
    "print_summary",
    "report_progress",
    "stage_progress",
    "summary_markdown",
    "write_reports",
    "write_summary",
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
