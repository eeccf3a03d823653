"""How well a model reproduces the data: fit %, σ̂² and the simulated outputs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..types import Estimate
from .plan import RunPlan
from .predict import predict_output

__all__ = ["Score", "Scorer", "fit_percent"]


def fit_percent(y: np.ndarray, y_hat: np.ndarray) -> float:
    """100·(1 - ‖y - ŷ‖/‖y - ȳ‖), the convention of MATLAB's compare, FOMCON and CONTSID.

    Parameters
    ----------
    y : ndarray, shape (N,)
        The measured output.
    y_hat : ndarray, shape (N,)
        The model's output.

    Returns
    -------
    float
        The fit in percent (NaN when y is constant).
    """
    den = np.linalg.norm(y - np.mean(y))
    if den == 0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / den))


@dataclass(frozen=True)
class Score:
    """A stable model's fit to the run's data, each simulation made once.

    Attributes
    ----------
    fit_percent : float
        On the estimation part.
    validation_fit_percent : float or None
        On the held-out part or the validation record (None when not validated).
    sigma2 : float
        Mean square output error on the estimation part.
    y_hat : ndarray, shape (N,)
        The model's output at the log's samples, the whole record.
    y_hat_validation : ndarray or None
        Its output on the validation record.
    contributions : tuple of ndarray, shape (N,)
        With several inputs, each input's share N_i/D u_i of ŷ at the samples (from rest; ŷ
        is their sum plus the free response); empty for one input.
    """

    fit_percent: float
    validation_fit_percent: float | None
    sigma2: float
    y_hat: np.ndarray
    y_hat_validation: np.ndarray | None
    contributions: tuple[np.ndarray, ...] = ()


class Scorer:
    """Scores estimates against a planned run's data (see :class:`Score`).

    Parameters
    ----------
    plan : RunPlan
        The run: its grids, the estimation part and the validation data.
    """

    def __init__(self, plan: RunPlan) -> None:
        self.plan = plan

    def __call__(self, est: Estimate) -> Score:
        """The :class:`Score` of ``est``, which must be stable."""
        p = self.plan
        k = p.n_estimation
        # the estimate's own x(0) on its record, from rest on another (fid predict's code);
        # the grids hold u − u0, y − y0 of the known levels, y_hat is the raw log's
        op = p.operating_point
        u0, y0 = op.levels(est)
        y_hat = predict_output(
            est.models, p.grid, x0=est.x0, delay=est.delays, u0=u0 - op.u0, y0=y0
        )
        y = np.asarray(p.signals.y)
        fp = fit_percent(y[:k], y_hat[:k])
        s2 = float(np.mean((y[:k] - y_hat[:k]) ** 2))
        vfp = yv = None
        if p.held_out:
            vfp = fit_percent(y[k:], y_hat[k:])
        elif p.validation_grid is not None and p.validation_signals is not None:
            # another record: its initial state is unknown, so it is simulated from rest
            yv = predict_output(
                est.models, p.validation_grid, delay=est.delays, u0=u0 - op.u0, y0=y0
            )
            vfp = fit_percent(np.asarray(p.validation_signals.y), yv)
        parts: tuple[np.ndarray, ...] = ()
        if p.grid.n_inputs > 1:
            from ..inputs import contributions

            g = p.grid
            parts = tuple(
                g.at_samples(c)
                for c in contributions(est.models, g.inputs, g.dt, g.intersamples, est.delays)
            )
        return Score(fp, vfp, s2, y_hat, yv, parts)
