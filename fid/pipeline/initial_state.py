"""``--ic auto``: estimate the initial pseudo-state x(0) when the data support it.

The rule (truth-free, decided once per run, applied to every method whose row has
``estimates_x0``): fit srivc at the run's structure with and without x(0) (ls when the run
refines nothing: no x(0)-capable method of the run starts from another) and keep x(0) when
the output-error BIC, N·ln σ̂²_oe + p·ln N, is lower with it — σ̂²_oe the mean square of
y − ŷ on the estimation part (ŷ simulated from u, with the fit's x(0) and rest levels), p the
parameters fitted (a, b, the estimated levels, and x(0)'s n). A log that starts at rest gains
nothing from x(0) but pays n·ln N; a log that starts away from rest has a decaying transient
only x(0) explains. ``--ic on|off`` force the choice.

Cost: the fit without x(0) is usually already made (the searches run without it) and is handed
on to the srivc row; the one with x(0) starts from it (x(0) = 0; from ls with x(0) when a rest
level is estimated) with the α search's looser stopping rule (finished to full tolerance and
handed on when x(0) is kept): 2 srivc iterations on the paper's plant at rest, where starting
from ls took 4 and a prefiltering. When x(0) is kept after a
search, the search is redone with x(0) (only then: an at-rest log pays one short srivc fit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from ..errors import FidError
from .clock import StageClock
from .methods import method, names_where
from .plan import RunPlan
from .score import Scorer
from .search import SEARCH_MAX_ITER, SEARCH_TOL, srivc_at
from .structure import StructureChoice, resolve_structure

if TYPE_CHECKING:
    from ..spec import PipelineSpec
    from ..types import Estimate
    from .fit import Prefiltered

__all__ = ["IC_RULE", "InitialState", "decide_initial_state"]

IC_RULE = (
    "x(0) is estimated when srivc (ls when the run refines nothing) with x(0) has the lower "
    "output-error BIC, N ln(σ̂²_oe) + p ln N (p counts a, b, the estimated rest levels and x(0))"
)


@dataclass(frozen=True)
class InitialState:
    """How x(0) was decided.

    Attributes
    ----------
    mode : str
        ``--ic``: auto, on or off.
    estimate : bool
        x(0) is estimated by the methods that can.
    bic_with, bic_without : float or None
        The two criteria (``auto`` only; None where that fit failed or was unstable).
    note : str
        Why.
    prefiltered : Prefiltered or None
        The prefiltering (x(0) columns included) the ls-only decision made, for the run's
        prefilter step to reuse when the structure did not change (not in fit.json).
    made : dict of str to Estimate
        With that prefiltering, the decision's ls fit with the x(0) choice made, for the ls
        row to return (not in fit.json; its score is the scorer's memo).
    """

    mode: str
    estimate: bool
    bic_with: float | None = None
    bic_without: float | None = None
    note: str = ""
    prefiltered: Prefiltered | None = field(default=None, repr=False, compare=False)
    made: dict[str, Estimate] = field(default_factory=dict, repr=False, compare=False)

    def to_dict(self) -> dict:
        """fit.json ``initial_state``."""
        return {
            "mode": self.mode,
            "estimated": self.estimate,
            "rule": IC_RULE if self.mode == "auto" else None,
            "bic_with_x0": self.bic_with,
            "bic_without_x0": self.bic_without,
            "note": self.note,
        }


def _bic(est: Estimate | None, scorer: Scorer, N: int) -> float | None:
    if est is None or not est.tf().is_stable():
        return None
    s2 = scorer(est).sigma2
    if not s2 > 0:
        return None
    # α and τ are shared by both fits (a searched prior carries them): not counted
    p = sum(1 for k in est.theta_names if k != "alpha" and not k.startswith("delay"))
    return N * math.log(s2) + p * math.log(N)


def decide_initial_state(
    plan: RunPlan,
    choice: StructureChoice,
    spec: PipelineSpec,
    scorer: Scorer,
    clock: StageClock,
) -> tuple[InitialState, RunPlan, StructureChoice]:
    """Decide x(0) (``--ic``) and return the plan and structure to fit with.

    Parameters
    ----------
    plan : RunPlan
        The run (``ic`` False for auto until decided).
    choice : StructureChoice
        The structure, searched without x(0) for auto.
    spec : PipelineSpec
        ``ic``, the prefilter and srivc settings.
    scorer : Scorer
        Scores the two srivc fits.
    clock : StageClock
        Progress and timings (stage ``initial state``).

    Returns
    -------
    InitialState, RunPlan, StructureChoice
        The decision, the plan with ``ic`` set to it, and the structure (searched again with
        x(0) when it was searched and x(0) is kept).
    """
    mode = plan.ic_mode
    if mode != "auto":
        return InitialState(mode, plan.ic, note=f"--ic {mode}"), plan, choice
    if not names_where(plan.methods, "estimates_x0"):
        return (
            InitialState(mode, False, note="no method run estimates x(0)"),
            plan,
            choice,
        )
    op = plan.operating_point
    if op.fit_u0 and op.fit_y0:
        note = "x(0) not estimated: with both rest levels estimated it is not determined"
        return InitialState(mode, False, note=note), plan, choice
    st, grid = choice.structure, plan.estimation_grid
    common = dict(
        prefilter=spec.prefilter,
        tol=spec.srivc_tol,
        max_iter=spec.srivc_max_iter,
        levels=(op.fit_u0, op.fit_y0),
    )
    N = plan.n_estimation
    capable = names_where(plan.methods, "estimates_x0")
    if not any(method(m).starts_from for m in capable):  # ls only: decide with ls (cheap)
        with clock.stage("initial state"):
            with_x0, without, pre = _ls_pair(plan, st, spec)
            b_with, b_without = _bic(with_x0, scorer, N), _bic(without, scorer, N)
        # (ls fits are no srivc prior: nothing to hand on)
        decision, plan, choice = _decided(
            plan, choice, spec, scorer, clock, b_with, b_without, None, None
        )
        if pre is not None and choice.structure == st:  # its columns serve either decision
            kept = with_x0 if decision.estimate else without
            made = {"ls": kept} if kept is not None else {}
            decision = replace(decision, prefiltered=pre, made=made)
        return decision, plan, choice
    with clock.stage("initial state"):
        prior = choice.prior
        without = None
        if prior is not None and prior.x0 is None and prior.structure == st:
            without = prior
        else:
            try:
                without = srivc_at(grid, st, ic=False, **common)  # type: ignore[arg-type]
            except FidError:
                without = None
        # the fit without x(0) is the start (x(0) = 0): a log at rest is already there, and one
        # far from rest gains so much from x(0) that a loosely converged fit shows it. With a
        # rest level estimated the level needs ls's start (srivc_at takes no level start)
        start = None
        if without is not None and not (op.fit_u0 or op.fit_y0):
            start = (without.a, without.b_all, None)
        # the criterion is an output error, second order in θ's error: the α search's looser
        # stopping rule ranks as well (the srivc row refits to full tolerance if x(0) is kept)
        loose = {**common, "tol": SEARCH_TOL, "max_iter": SEARCH_MAX_ITER}
        try:
            with_x0 = srivc_at(grid, st, ic=True, start=start, **loose)  # type: ignore[arg-type]
        except FidError:  # e.g. a step test with y0 estimated: x(0) is not determined
            with_x0 = None
        b_with, b_without = _bic(with_x0, scorer, N), _bic(without, scorer, N)
        searched = choice.alpha_search is not None or choice.order_search is not None
        searched = searched or choice.delay_search is not None
        if with_x0 is not None and _keep(b_with, b_without) and not searched:
            # kept: finish that fit to full tolerance (a step or two) for the srivc row
            try:
                with_x0 = srivc_at(grid, st, ic=True, start=(with_x0.a, with_x0.b_all, with_x0.x0),
                                   **common)  # type: ignore[arg-type]  # fmt: skip
            except FidError:
                with_x0 = None
    return _decided(plan, choice, spec, scorer, clock, b_with, b_without, with_x0, without)


def _keep(b_with: float | None, b_without: float | None) -> bool:
    """The rule: x(0) is kept when its BIC is lower (or the fit without it failed)."""
    return b_with is not None and (b_without is None or b_with < b_without)


def _ls_pair(plan: RunPlan, st, spec: PipelineSpec):
    """ls with and without x(0) on one prefiltering (None where it fails), and that
    prefiltering (the x(0) columns ride along unused when x(0) is not kept)."""
    from ..estimate import least_squares
    from .estimators import with_grid_delays
    from .fit import prefilter_grid

    op = plan.operating_point
    levels = dict(u0=op.fit_u0, y0=op.fit_y0)
    try:
        pre = prefilter_grid(
            plan.estimation_grid, st, spec.prefilter, ic=True, offsets=op.fit_u0 or op.fit_y0
        )
    except FidError:
        return None, None, None
    f = pre.filtered
    out: list[Estimate | None] = []
    for ic in (True, False):
        try:  # scored with the known dead times they were fitted with
            out.append(with_grid_delays(least_squares(f, ic=ic, **levels), plan.estimation_grid))
        except FidError:
            out.append(None)
    return out[0], out[1], pre


def _decided(plan, choice, spec, scorer, clock, b_with, b_without, with_x0, without):
    """The decision from the two criteria, and the plan and structure that follow from it."""
    mode = plan.ic_mode
    keep = _keep(b_with, b_without)
    note = (
        f"x(0) estimated: BIC {b_with:.1f} with it, "
        + (f"{b_without:.1f} without" if b_without is not None else "no stable fit without")
        if keep
        else (
            "x(0) not estimated: "
            + (
                f"BIC {b_without:.1f} without it, {b_with:.1f} with"
                if b_with is not None and b_without is not None
                else "with it the fit fails or is unstable (x(0) not determined)"
            )
        )
    )
    decision = InitialState(mode, keep, b_with, b_without, note)
    if not keep:
        if choice.prior is None and without is not None and without.converged:
            choice = replace(choice, prior=without)  # the srivc row reuses it
        return decision, plan, choice
    plan = replace(plan, ic=True)
    searched = choice.alpha_search is not None or choice.order_search is not None
    if searched or choice.delay_search is not None:  # the searches again, with x(0)
        choice = resolve_structure(plan, spec, scorer, clock)
    elif with_x0 is not None and with_x0.converged:
        choice = replace(choice, prior=with_x0)  # the srivc row reuses it
    return decision, plan, choice
