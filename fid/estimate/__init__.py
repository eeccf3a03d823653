"""Estimators: batch least squares (21), noise-compensated LS (22)-(24), RLS (25), and beyond the
paper: refined instrumental variables (srivc) and output-error refinement (oe) -> Estimate."""

from ._batch import least_squares, noise_compensated_ls
from ._common import COND_LIMIT, COND_WARN, filter_noise, implied_model, predict, to_physical
from ._joint import JointEstimate, LogPart, joint_output_error
from ._levels import check_levels
from ._noise import noise_orders, noise_text, whiten
from ._output_error import ALPHA_MIN, OE_MAX_NFEV, gauss_newton_covariance, output_error
from ._recursive import recursive_ls
from ._refined import srivc, stabilise

__all__ = [
    "ALPHA_MIN",
    "COND_LIMIT",
    "COND_WARN",
    "OE_MAX_NFEV",
    "JointEstimate",
    "LogPart",
    "check_levels",
    "filter_noise",
    "gauss_newton_covariance",
    "implied_model",
    "joint_output_error",
    "least_squares",
    "noise_compensated_ls",
    "noise_orders",
    "noise_text",
    "output_error",
    "predict",
    "recursive_ls",
    "srivc",
    "stabilise",
    "to_physical",
    "whiten",
]
