"""The only package that knows the order of the stages.

``fit_run`` takes one record through io → prefilter → estimate → observe as a short list of
named steps (:mod:`.fit`); :mod:`.methods` is the one table of what each estimator can do;
:mod:`.search` holds the α and order searches; ``simulate_run`` makes ``fid simulate``'s record;
:mod:`.commands` does what each ``fid`` command does, files in and out.

The names below load lazily, so that the method table (:mod:`fid.pipeline.methods`) can be read
without importing the numerics (``fid --help`` and the settings parser do).
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Progress": "clock",
    "StageClock": "clock",
    "fit_to_dir": "commands",
    "load_signals": "commands",
    "report_dir": "commands",
    "summarise_dir": "commands",
    "predict_to_file": "commands",
    "predict_signals": "commands",
    "export_to_file": "commands",
    "export_model": "commands",
    "predict_output": "predict",
    "estimate_initial_state": "predict",
    "simulate_to_file": "commands",
    "expected_stages": "fit",
    "fit_run": "fit",
    "prefilter_step": "fit",
    "METHODS": "methods",
    "METHOD_NAMES": "methods",
    "MethodInfo": "methods",
    "method": "methods",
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
    value = getattr(importlib.import_module(f"fid.pipeline.{mod}"), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
