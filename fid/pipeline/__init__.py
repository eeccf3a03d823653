"""The only package that knows the order of the stages.

``fit_run`` takes one record through io → prefilter → estimate → observe as a short list of
named steps (:mod:`.fit`); :mod:`fid.methods` is the one table of what each estimator can do;
:mod:`.search` holds the α and order searches; ``simulate_run`` makes ``fid simulate``'s record.
What each ``fid`` command does, files in and out, is :mod:`fid.app` (above this package).

The names below load lazily, so that ``import fid.pipeline`` does not import the numerics
(``fid --help`` and the settings parser read only the method table, :mod:`fid.methods`).
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Progress": "clock",
    "StageClock": "clock",
    "predict_output": "predict",
    "estimate_initial_state": "predict",
    "expected_stages": "fit",
    "fit_run": "fit",
    "prefilter_step": "fit",
    "METHODS": "fid.methods",
    "METHOD_NAMES": "fid.methods",
    "MethodInfo": "fid.methods",
    "method": "fid.methods",
    "MIN_VALIDATION": "plan",
    "RunPlan": "plan",
    "plan_run": "plan",
    "Score": "score",
    "Scorer": "score",
    "fit_percent": "score",
    "ORDER_RULE": "search",
    "AlphaSearch": "search",
    "OrderSearch": "search",
    "search_alpha": "search",
    "search_order": "search",
    "DelaySearch": "delay",
    "search_delay": "delay",
    "search_alpha_delay": "delay",
    "SELECTION_RULE": "selection",
    "Selection": "selection",
    "select": "selection",
    "SimulationRun": "simulate",
    "simulate_run": "simulate",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'fid.pipeline' has no attribute {name!r}")
    value = getattr(importlib.import_module(mod if "." in mod else f"fid.pipeline.{mod}"), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
