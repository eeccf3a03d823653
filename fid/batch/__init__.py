"""``fid batch``: Dask tasks over logs (the fleet statistics they feed: :mod:`fid.fleet`)."""

from ..fleet import FleetResult, fleet_statistics
from ._discover import LOG_SUFFIXES, Log, discover_logs
from ._run import BatchProgress, resolve_scheduler, run_batch
from ._tasks import pipeline_hash, run_log

__all__ = [
    "LOG_SUFFIXES",
    "BatchProgress",
    "FleetResult",
    "Log",
    "discover_logs",
    "fleet_statistics",
    "pipeline_hash",
    "resolve_scheduler",
    "run_batch",
    "run_log",
]
