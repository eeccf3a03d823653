"""Prefilters: Signals + FilterSpec -> Filtered (state-variable filter F(p^α); Poisson moments)."""

from ._filters import GAP_FACTOR, describe_grid, gap_windows, make_grid, prefilter, resolve_filter
from ._reference import ReferenceFit, reference_projection
from ._resolved import Prefiltered, prefilter_grid
from ._spec import check_filter, default_omega, parse_filter

__all__ = [
    "Prefiltered",
    "ReferenceFit",
    "check_filter",
    "default_omega",
    "describe_grid",
    "make_grid",
    "gap_windows",
    "GAP_FACTOR",
    "parse_filter",
    "prefilter",
    "prefilter_grid",
    "reference_projection",
    "resolve_filter",
]
