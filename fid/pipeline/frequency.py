"""The frequency-response step of :func:`~fid.pipeline.run.fit_run` (after selection).

Every stable estimate's G(jω) with its delta-method 95 % band, the data's own Welch estimate
with its coherence (on the estimation part, hold-corrected), and the truth when the log records
it, on one grid over the excited band (:mod:`fid.frequency`).
"""

from __future__ import annotations

from ..frequency import (
    FrequencyResponses,
    data_response,
    frequency_grid,
    model_response,
)
from ..types import MethodResult
from .clock import StageClock
from .plan import RunPlan

__all__ = ["frequency_step"]


def frequency_step(
    plan: RunPlan, results: dict[str, MethodResult], clock: StageClock
) -> FrequencyResponses:
    """The run's :class:`~fid.frequency.FrequencyResponses` (stage ``frequency``).

    Parameters
    ----------
    plan : RunPlan
        The estimation grid (uniform: the samples; non-uniform: the filters' fine grid, u held
        or linear and y linear on it).
    results : dict of str to MethodResult
        The estimates; unstable ones (not scored) are left out: their G(jω) is no steady state.
    clock : StageClock
        Timings.

    Returns
    -------
    FrequencyResponses
    """
    import math

    import numpy as np

    from ..fractional import CommensurateTF
    from ..frequency import FrequencyGrid

    g = plan.estimation_grid
    step = float(np.ptp(np.asarray(g.u))) == 0  # a step test: u − u0 is a step at t0
    with clock.stage("frequency"):
        if step:  # a step excites every ω; the record sees 2π/T … π/dt
            lo, hi = 2 * math.pi / (g.dt * g.n_grid), math.pi / g.dt
            k = max(int(math.ceil(40 * math.log10(hi / lo))), 2) + 1
            grid = FrequencyGrid(np.logspace(math.log10(lo), math.log10(hi), k), (lo, hi))
        else:
            grid = frequency_grid(g.u, g.dt)
        methods = {
            name: model_response(r.estimate, grid.omega)
            for name, r in results.items()
            if r.fit_percent is not None
        }
        # Welch's estimate needs a persistently exciting input, not a step
        data = None if step else data_response(g.u, g.y, g.dt, intersample=g.intersample)
        truth = plan.signals.truth
        true = None
        if truth is not None:
            G = CommensurateTF(truth.num, truth.den, truth.alpha)
            true = model_response(G, grid.omega, delay=truth.delay)
    return FrequencyResponses(grid, methods, data, true)
