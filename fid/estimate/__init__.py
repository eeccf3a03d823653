"""Estimators: batch least squares (21), noise-compensated LS (22)-(24), RLS (25) -> Estimate."""

from ..spec import METHODS
from ._batch import least_squares, noise_compensated_ls
from ._common import COND_LIMIT, COND_WARN, filter_noise, to_physical
from ._recursive import recursive_ls

__all__ = [
    "COND_LIMIT",
    "COND_WARN",
    "METHODS",
    "filter_noise",
    "least_squares",
    "noise_compensated_ls",
    "recursive_ls",
    "to_physical",
]
