"""Run the observers (8)+(10): fixed with the selected batch estimate, adaptive along rls."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..methods import METHOD_NAMES, method
from ..types import Estimate, MethodResult, ModelStructure, ObserverResult
from .clock import StageClock
from .plan import RunPlan

if TYPE_CHECKING:
    from ..spec import PipelineSpec

__all__ = ["Observers", "run_observers"]


@dataclass(frozen=True)
class Observers:
    """The run's observers, at the log's samples.

    Attributes
    ----------
    adaptive : ObserverResult or None
        Along the rls trajectory (held after the estimation part), when rls ran.
    fixed : ObserverResult or None
        With a fixed batch estimate.
    source : str or None
        The method whose estimate the fixed observer uses.
    note : str
        How a_o was chosen (and what the adaptive one holds).
    """

    adaptive: ObserverResult | None
    fixed: ObserverResult | None
    source: str | None
    note: str


def run_observers(
    plan: RunPlan,
    results: dict[str, MethodResult],
    selected: str | None,
    structure: ModelStructure,
    spec: PipelineSpec,
    clock: StageClock,
) -> Observers:
    """The fixed observer (selected batch estimate) and the adaptive one (rls trajectory).

    Parameters
    ----------
    plan : RunPlan
        The grid they run on.
    results : dict of str to MethodResult
        The methods' results.
    selected : str or None
        The selected method.
    structure : ModelStructure
        α, n, m.
    spec : PipelineSpec
        ``ao`` and the inter-sample assumption.
    clock : StageClock
        Stages ``observer (fixed)`` and ``observer (adaptive)``.

    Returns
    -------
    Observers
    """
    ref = results[selected].estimate if selected else next(iter(results.values())).estimate
    ao, note = _observer_polynomial(ref, spec)
    src = selected if selected and method(selected).fixed_observer else None
    src = src or next((m for m in METHOD_NAMES if m in results and method(m).fixed_observer), None)
    grid = plan.grid
    tg = grid.dt * np.arange(grid.n_grid)
    banks: dict = {}
    op = plan.operating_point

    def run(
        name: str, alpha: float, a_traj, b_traj, adaptive: bool, est: Estimate | None = None
    ) -> ObserverResult:
        from dataclasses import replace

        from ..observe import observer_bank, run_observer

        if alpha not in banks:
            banks[alpha] = observer_bank(ao, alpha, grid.dt, grid.n_grid)
        # the grid holds u − u0, y − y0 of the known levels; an estimate's own levels shift it
        # further, and ŷ goes back to the raw log's level (x̂ stays the deviation's state)
        u0, y0 = op.levels(est) if est is not None else (op.u0, op.y0)
        du, dy = u0 - op.u0, y0 - op.y0
        with clock.stage(name):
            out = run_observer(
                tg,
                grid.u - du if du else grid.u,
                grid.y - dy if dy else grid.y,
                alpha=alpha,
                ao=ao,
                a_traj=a_traj,
                b_traj=b_traj,
                intersample=spec.intersample,
                adaptive=adaptive,
                bank=banks[alpha],
            )
        if y0:
            out = replace(out, y_hat=np.asarray(out.y_hat) + y0)
        return out.at_rows(grid.rows)

    fixed = adaptive = None
    if plan.signals.n_inputs > 1:  # the observer (8)+(10) is single-input
        note += "; no observer: the adaptive observer is single-input and this log has several"
        return Observers(None, None, None, note)
    if grid.delay:  # the observers filter u sample by sample, undelayed
        return Observers(
            None, None, None, note + "; no observer: they do not model a dead time (docs/delay.md)"
        )
    if src is not None:
        e = results[src].estimate
        fixed = run("observer (fixed)", e.structure.alpha, e.a, e.b, False, e)
    rec = next((r.recursive for r in results.values() if r.recursive is not None), None)
    if rec is not None:
        traj = np.asarray(rec.trajectory_ab)
        if traj.shape[0] < grid.n_grid:  # held after the estimation part
            traj = np.vstack([traj, np.repeat(traj[-1:], grid.n_grid - traj.shape[0], axis=0)])
        n = structure.n
        adaptive = run("observer (adaptive)", structure.alpha, traj[:, :n], traj[:, n:], True)
        if plan.held_out:
            note += "; the adaptive observer holds the last rls estimate after the estimation part"
    return Observers(adaptive, fixed, src, note)


def _observer_polynomial(ref: Estimate, spec: PipelineSpec) -> tuple[np.ndarray, str]:
    from ..observe import default_ao

    if spec.ao is not None:
        return np.asarray(spec.ao, dtype=float), "a_o given"
    ao, w = default_ao(ref.a)
    return ao, (
        f"a_o places every observer root at -{w:.4g} (largest |λ| of the "
        f"{ref.method} estimate's denominator)"
    )
