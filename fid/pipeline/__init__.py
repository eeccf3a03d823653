"""The only package that knows the order of the stages.

``fit_run`` takes one record through io → prefilter → estimate → observe as a short list of
named steps (:mod:`.fit`), or several as one model (:mod:`.joint`); :mod:`fid.methods` is the
one table of what each estimator can do;
the searches (α, order, dead time) are :mod:`fid.search`'s; ``simulate_run`` makes ``fid
simulate``'s record.
What each ``fid`` command does, files in and out, is :mod:`fid.app` (above this package).

The names below load lazily, so that ``import fid.pipeline`` does not import the numerics
(``fid --help`` and the settings parser read only the method table, :mod:`fid.methods`).
"""

from __future__ import annotations

from .._lazy import lazy_exports

_EXPORTS = {
    "Progress": "clock",
    "StageClock": "clock",
    "predict_output": "fid.predict",
    "estimate_initial_state": "fid.predict",
    "expected_stages": "fit",
    "fit_run": "run",
    "fit_with_plan": "fit",
    "fit_joint": "joint",
    "JointRunRecord": "joint",
    "prefilter_step": "fit",
    "METHODS": "fid.methods",
    "METHOD_NAMES": "fid.methods",
    "MethodInfo": "fid.methods",
    "method": "fid.methods",
    "MIN_VALIDATION": "plan",
    "RunPlan": "plan",
    "plan_run": "plan",
    "Score": "fid.types",
    "Scorer": "score",
    "fit_percent": "fid.validation",
    "ORDER_RULE": "fid.search.alpha_order",
    "AlphaSearch": "fid.search.alpha_order",
    "OrderSearch": "fid.search.alpha_order",
    "search_alpha": "fid.search.alpha_order",
    "search_order": "fid.search.alpha_order",
    "DelaySearch": "fid.search.delay",
    "search_delay": "fid.search.delay",
    "search_alpha_delay": "fid.search.delay",
    "SELECTION_RULE": "selection",
    "Selection": "selection",
    "select": "selection",
    "SimulationRun": "simulate",
    "simulate_run": "simulate",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
