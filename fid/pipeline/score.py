"""How well a model reproduces the data: fit %, σ̂² and the simulated outputs."""

from __future__ import annotations

import numpy as np

from ..predict import predict_output
from ..types import Estimate, Score
from ..validation import fit_percent
from .plan import RunPlan

__all__ = ["Score", "Scorer", "fit_percent"]


# The plan's fields a Score reads: a scorer of a plan that shares all of them (``--ic auto``
# only sets ``ic``) gives the same scores, so it may share the memo
_READS = (
    "grid", "signals", "n_estimation", "operating_point", "held_out", "validation_grid",
    "validation_signals",
)  # fmt: skip


def _same(a, b) -> bool:
    """The same object (arrays, signals), or equal numbers."""
    return a is b or (isinstance(a, (bool, int, float)) and a == b)


def _model_key(est: Estimate, levels: tuple[float, float]) -> tuple:
    """What a Score depends on, as bytes: every input's N and D, α, x(0), τ_i and the levels."""
    parts: list = [levels, est.delays, None if est.x0 is None else np.asarray(est.x0).tobytes()]
    for g in est.models:
        parts += [np.asarray(g.num).tobytes(), np.asarray(g.den).tobytes(), float(g.alpha)]
    return tuple(parts)


class Scorer:
    """Scores estimates against a planned run's data (see :class:`Score`).

    The last ``MEMO`` scores are kept by model (N, D, α, x(0), τ and the levels, bit for bit):
    the same model scored twice (the ``--ic auto`` decision's ls fit, then the ls row's) is
    simulated once. Few are kept: each holds ŷ, 8 B per sample.

    Parameters
    ----------
    plan : RunPlan
        The run: its grids, the estimation part and the validation data.
    """

    MEMO = 2

    def __init__(self, plan: RunPlan) -> None:
        self.plan = plan
        self._memo: dict[tuple, Score] = {}

    def rebound(self, plan: RunPlan) -> Scorer:
        """A scorer of ``plan``, sharing this one's memo when ``plan`` holds the same data.

        Parameters
        ----------
        plan : RunPlan
            The run to score against (``--ic auto`` sets only ``ic``: the memo is shared).

        Returns
        -------
        Scorer
        """
        new = Scorer(plan)
        if all(_same(getattr(plan, k), getattr(self.plan, k)) for k in _READS):
            new._memo = self._memo
        return new

    def __call__(self, est: Estimate) -> Score:
        """The :class:`Score` of ``est``, which must be stable."""
        key = _model_key(est, self.plan.operating_point.levels(est))
        hit = self._memo.pop(key, None)
        if hit is None:
            hit = self._score(est)
        self._memo[key] = hit  # most recent last
        while len(self._memo) > self.MEMO:
            del self._memo[next(iter(self._memo))]
        return hit

    def _score(self, est: Estimate) -> Score:
        p = self.plan
        k = p.n_estimation
        # the estimate's own x(0) on its record, from rest on another (fid predict's code);
        # the grids hold u − u0, y − y0 of the known levels, y_hat is the raw log's
        op = p.operating_point
        _, y0 = op.levels(est)
        levels = op.grid_levels(est)
        y_hat = predict_output(est.models, p.grid, x0=est.x0, delay=est.delays, u0=levels, y0=y0)
        y = np.asarray(p.signals.y)
        fp = fit_percent(y[:k], y_hat[:k])
        s2 = float(np.mean((y[:k] - y_hat[:k]) ** 2))
        vfp = yv = None
        if p.held_out:
            vfp = fit_percent(y[k:], y_hat[k:])
        elif p.validation_grid is not None and p.validation_signals is not None:
            # another record: its initial state is unknown, so it is simulated from rest
            yv = predict_output(est.models, p.validation_grid, delay=est.delays, u0=levels, y0=y0)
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
