"""The only package that knows the order of the stages.

``fit_run`` takes one record through io → prefilter → estimate → observe as a short list of
named steps (:mod:`.fit`); :mod:`.methods` is the one table of what each estimator can do;
:mod:`.search` holds the α and order searches; ``simulate_run`` makes ``fid simulate``'s record.
"""

from .clock import Progress, StageClock
from .fit import expected_stages, fit_run, prefilter_step
from .methods import METHOD_NAMES, METHODS, MethodInfo, method
from .plan import MIN_VALIDATION, RunPlan, plan_run
from .score import Score, Scorer, fit_percent
from .search import ORDER_RULE, AlphaSearch, OrderSearch, search_alpha, search_order
from .select import SELECTION_RULE, Selection, select
from .simulate import SimulationRun, simulate_run

__all__ = [
    "METHODS",
    "METHOD_NAMES",
    "MIN_VALIDATION",
    "ORDER_RULE",
    "SELECTION_RULE",
    "AlphaSearch",
    "MethodInfo",
    "OrderSearch",
    "Progress",
    "RunPlan",
    "Score",
    "Scorer",
    "Selection",
    "SimulationRun",
    "StageClock",
    "expected_stages",
    "fit_percent",
    "fit_run",
    "method",
    "plan_run",
    "prefilter_step",
    "search_alpha",
    "search_order",
    "select",
    "simulate_run",
]
