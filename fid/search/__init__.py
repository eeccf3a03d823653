"""The searches of a structure: α, the order (n, m), the dead times, and the starts that rescue
a structure srivc could not fit, beside the estimators they run.

:mod:`.alpha_order` holds the α search (a profile of srivc fits over α, scanned then refined)
and the order search; :mod:`.delay` the dead-time search and the joint α–τ search;
:mod:`.input_delays` one dead time per input; :mod:`.rescue` oe from other starts;
:mod:`.parallel` runs a search's independent candidates in forked processes. They take a
:class:`~fid.types.Grid` and a scoring function and return their typed results; the run's
order of steps is :mod:`fid.pipeline`'s. The names below load lazily.
"""

from __future__ import annotations

from .._lazy import lazy_exports

_EXPORTS = {
    "AlphaScan": "alpha_order",
    "AlphaSearch": "alpha_order",
    "ORDER_RULE": "alpha_order",
    "OrderSearch": "alpha_order",
    "finish_alpha": "alpha_order",
    "scan_alpha": "alpha_order",
    "search_alpha": "alpha_order",
    "search_order": "alpha_order",
    "srivc_at": "alpha_order",
    "DelaySearch": "delay",
    "best_lag": "delay",
    "lag_scan": "delay",
    "search_alpha_delay": "delay",
    "search_delay": "delay",
    "search_input_delays": "input_delays",
    "jobs": "parallel",
    "map_candidates": "parallel",
    "rescue_structure": "rescue",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
