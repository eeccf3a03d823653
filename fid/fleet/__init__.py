"""Fleet statistics over many runs of one plant: outliers between units and drift in time.

:mod:`._stats` tests each log's parameters against the fleet's (pooled covariances, Holm's
correction, a robust start); :mod:`._table` makes the columns ``fid summary`` and ``fid batch``
write from the runs' fit.json documents. Above the report writers (it names the inputs'
parameters as they do), below the commands.
"""

from ._stats import FleetResult, fleet_statistics
from ._table import FLEET_COLUMNS, fleet_columns, log_parameters, parse_time

__all__ = [
    "FLEET_COLUMNS",
    "FleetResult",
    "fleet_columns",
    "fleet_statistics",
    "log_parameters",
    "parse_time",
]
