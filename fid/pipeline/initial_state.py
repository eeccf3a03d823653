"""How the log starts: x(0) (``--ic auto``) and the open rest levels (``--u0/--y0 auto``).

A log that starts at rest (:mod:`fid.pipeline.rest`) has x(0) = 0: a step response from rest is
the input's, never a free response, so ``--ic auto`` does not estimate x(0) there, whatever its
levels. Otherwise the start is one of these readings, each a candidate:

- ``zero``: the plant rested at (0, 0) before t0 (fid's convention), with or without x(0);
- ``u0, y0 estimated``: it rested at an unknown steady state that the input left at t0
  (no x(0): with both levels it is not determined); with several inputs every open input's
  level, where the chosen structure tells them apart (:func:`fid.estimate.check_levels`);
- ``y0 estimated``: an output offset around the input's mean level (u0 = that mean), with or
  without x(0).

The levels are open only when both were ``auto`` and the log does not decide them; given
levels make the decision x(0) alone. The rule (truth-free, once per run, applied to every
method that can): fit srivc at the run's structure for each candidate (ls when the run refines
nothing: no x(0)-capable method of the run starts from another) and keep the one of lowest
output-error BIC, N·ln σ̂²_oe + p·ln N — σ̂²_oe the mean square of y − ŷ on the estimation part
(ŷ simulated from u with the fit's x(0) and levels), p the parameters fitted (a, b, the
estimated levels, and x(0)'s n). A validated run (``--validate``, ``--validate-data``) keeps
the candidate of highest validation fit instead (ties, within VAL_TIE: the lower BIC), as its
order and α searches choose: a start that explains the estimation record's first seconds with
x(0) can beat rest levels estimated with the model on BIC and still generalise worse (the buck
converter, n = 2: BIC −2348 against −1738, validation 44.6 % against 53.1 %). ``--ic on|off``
restrict the candidates to those with and without x(0).

Cost: the searches run with the reading the data suggest (at zero when y starts near zero,
else the levels estimated) and without x(0); their fit is that candidate's and is handed on to
the srivc row, and the others start from it with the α search's looser stopping rule (finished
to full tolerance when kept). When the kept candidate is another after a search, the α and
delay searches of the chosen structure are redone with it (the order search's choice stands:
the order search is the costly part, and the start's reading seldom moves it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from ..errors import CANDIDATE_ERRORS, failure_reason
from ..methods import method, names_where
from ..prefilter import Prefiltered, prefilter_grid
from ..search.alpha_order import SEARCH_MAX_ITER, SEARCH_TOL, srivc_at
from .clock import StageClock
from .offsets import OperatingPoint
from .plan import RunPlan, with_levels
from .score import Scorer
from .structure import StructureChoice, resolve_structure

if TYPE_CHECKING:
    from ..spec import PipelineSpec
    from ..types import Estimate, ModelStructure

__all__ = ["IC_RULE", "InitialState", "decide_initial_state"]

IC_RULE = (
    "a log that starts at rest has x(0) = 0; otherwise the candidate start (x(0) or not, and, "
    "with --u0/--y0 auto, the rest levels at zero or estimated) of lowest output-error BIC, "
    "N ln(σ̂²_oe) + p ln N (p counts a, b, the estimated rest levels and x(0)), srivc fits (ls "
    "when the run refines nothing); a validated run keeps the one of highest validation fit "
    "(ties: the lower BIC)"
)


@dataclass(frozen=True)
class Candidate:
    """One reading of the log's start: its operating point and whether x(0) is estimated."""

    op: OperatingPoint
    ic: bool

    @property
    def label(self) -> str:
        """``levels …, x(0) …`` for the decision's table."""
        op = self.op
        if op.fit_u0 and op.fit_y0:
            levels = "u0, y0 estimated"
        elif op.fit_y0:
            levels = "y0 estimated"
        elif op.fit_u0:
            levels = "u0 estimated"
        else:
            levels = "levels known" if not (op.u0_open or op.y0_open) else "levels zero"
        return f"{levels}, x(0) {'estimated' if self.ic else 'zero'}"

    def same(self, other: Candidate) -> bool:
        """The same parameters (levels estimated, x(0)) and the same known levels."""
        a, b = self.op, other.op
        return (self.ic, a.fit_u0, a.fit_y0, a.u0, a.y0) == (
            other.ic,
            b.fit_u0,
            b.fit_y0,
            b.u0,
            b.y0,
        )

    def equivalent(self, other: Candidate) -> bool:
        """The same models under another known u0: with x(0) and y0 estimated a known u0 is
        taken up by them exactly (x0 + A⁻¹B·u0, y0 + G(0)·u0), so only one is fitted."""
        a, b = self.op, other.op
        both = self.ic and other.ic and a.fit_y0 and b.fit_y0
        return both and not (a.fit_u0 or b.fit_u0) and a.y0 == b.y0


@dataclass(frozen=True)
class InitialState:
    """How x(0) (and the open rest levels) were decided.

    Attributes
    ----------
    mode : str
        ``--ic``: auto, on or off.
    estimate : bool
        x(0) is estimated by the methods that can.
    bic_with, bic_without : float or None
        The best criteria with and without x(0) (None where no such fit was stable).
    note : str
        Why.
    candidates : tuple of (str, float or None)
        Every candidate start compared, with its BIC (None: its fit failed or was unstable).
    validation : tuple of (float or None)
        Each candidate's validation fit % (a validated run: the criterion; else empty).
    prefiltered : Prefiltered or None
        The prefiltering (x(0) columns included) the ls-only decision made, for the run's
        prefilter step to reuse when the structure did not change (not in fit.json).
    made : dict of str to Estimate
        With that prefiltering, the decision's ls fit with the choice made, for the ls row to
        return (not in fit.json; its score is the scorer's memo).
    """

    mode: str
    estimate: bool
    bic_with: float | None = None
    bic_without: float | None = None
    note: str = ""
    candidates: tuple[tuple[str, float | None], ...] = ()
    validation: tuple[float | None, ...] = ()
    prefiltered: Prefiltered | None = field(default=None, repr=False, compare=False)
    made: dict[str, Estimate] = field(default_factory=dict, repr=False, compare=False)

    def to_dict(self) -> dict:
        """fit.json ``initial_state``."""
        out = {
            "mode": self.mode,
            "estimated": self.estimate,
            "rule": IC_RULE if self.mode == "auto" or len(self.candidates) > 1 else None,
            "bic_with_x0": self.bic_with,
            "bic_without_x0": self.bic_without,
            "note": self.note,
        }
        if self.candidates:
            rows: list[dict] = [{"start": k, "bic": b} for k, b in self.candidates]
            for row, v in zip(rows, self.validation, strict=False):
                row["validation_fit_percent"] = v
            out["candidates"] = rows
        return out


#: a residual below this fraction of y's spread is an exact fit (noise-free data): the BICs
#: of two exact fits compare round-off, so it counts as this, and the tie rule decides
EXACT_FIT = 1e-9


def _scores(est: Estimate | None, scorer: Scorer, N: int) -> tuple[float | None, float | None]:
    """(output-error BIC, validation fit %) of a candidate's fit; None where there is none
    (no stable fit, or the run is not validated)."""
    if est is None:
        return None, None
    try:
        if not est.tf().is_stable():
            return None, None
        sc = scorer(est)
    except CANDIDATE_ERRORS:
        return None, None
    s2 = sc.sigma2
    if not (s2 > 0 and math.isfinite(s2)):
        return None, None
    v = sc.validation_fit_percent
    return _bic_of(est, s2, sc.fit_percent, N), (v if v is not None and math.isfinite(v) else None)


def _bic_of(est: Estimate, s2: float, fit_percent: float, N: int) -> float:
    rel = 1.0 - fit_percent / 100.0  # ‖y − ŷ‖/‖y − ȳ‖
    if 0 < rel < EXACT_FIT:  # an exact fit: its σ̂² is round-off, which ranks nothing
        s2 *= (EXACT_FIT / rel) ** 2
    # α and τ are shared by every candidate (a searched prior carries them): not counted
    p = sum(1 for k in est.theta_names if k != "alpha" and not k.startswith("delay"))
    return N * math.log(s2) + p * math.log(N)


def candidates(
    plan: RunPlan, spec: PipelineSpec, structure: ModelStructure | None = None
) -> list[Candidate]:
    """The candidate starts of a run, the plan's own first.

    Parameters
    ----------
    plan : RunPlan
        The run as the searches saw it (x(0) off for auto, the levels' first reading).
    spec : PipelineSpec
        The requested methods (a level is a candidate only where one of them estimates it).

    Returns
    -------
    list of Candidate
    """
    op, mode = plan.operating_point, plan.ic_mode
    capable = names_where(plan.methods, "estimates_x0")
    offsets = bool(names_where(spec.methods, "estimates_offsets"))
    if mode == "on":
        x0s = [True]
    elif mode == "off" or not capable or op.at_rest:
        x0s = [False]
    else:
        x0s = [False, True]
    points = [op]
    if (op.u0_open or op.y0_open) and offsets:
        points = [op.with_levels("zero", "zero")]
        if op.y0_open:  # an output offset; u0 at the input's mean (x(0), when on, the start)
            points.append(op.with_levels("mean" if op.u0_open else "zero", "estimate"))
        if op.u0_open and op.u0_estimable:  # a steady state before t0, left at t0
            points.append(op.with_levels("estimate", "estimate" if op.y0_open else "zero"))
        elif op.u0_open and structure is not None and spec.ic != "on":
            # several inputs: their levels estimated too where this structure tells them
            # apart (without x(0): with it only one level term is determined)
            p = op.with_levels("estimate", "estimate" if op.y0_open else "zero")
            if _levels_determined(plan, p, structure):
                points.append(p)
    out = [Candidate(plan.operating_point, plan.ic)]
    for p in points:
        for ic in x0s:
            if ic and p.fit_u0 and p.fit_y0:
                continue  # x(0) with both levels: only y0·a_n − u0·b_m is determined
            c = Candidate(p, ic)
            if not any(c.same(o) or c.equivalent(o) for o in out):
                out.append(c)
    if not any(c.ic in x0s for c in out[:1]):  # --ic on/off: the plan's own may not apply
        out = out[1:]
    return out


def _levels_determined(plan: RunPlan, op: OperatingPoint, structure: ModelStructure) -> bool:
    """Whether the inputs' levels ``op`` estimates are told apart by ``structure`` at the
    plan's dead times (:func:`fid.estimate.check_levels`)."""
    from ..errors import IdentifiabilityError
    from ..estimate import check_levels

    flags = op.u0_flags
    if not isinstance(flags, tuple):
        return True
    try:
        check_levels(structure, flags, plan.grid.delays, ic=False, y0=op.fit_y0)
    except IdentifiabilityError:
        return False
    return True


def decide_initial_state(
    plan: RunPlan,
    choice: StructureChoice,
    spec: PipelineSpec,
    scorer: Scorer,
    clock: StageClock,
) -> tuple[InitialState, RunPlan, StructureChoice]:
    """Decide x(0) (``--ic``) and the open rest levels; return the plan and structure to fit.

    Parameters
    ----------
    plan : RunPlan
        The run (``ic`` False for auto until decided; open levels at their first reading).
    choice : StructureChoice
        The structure, searched with that plan.
    spec : PipelineSpec
        ``ic``, the methods, the prefilter and srivc settings.
    scorer : Scorer
        Scores the candidates' fits.
    clock : StageClock
        Progress and timings (stage ``initial state``).

    Returns
    -------
    InitialState, RunPlan, StructureChoice
        The decision, the plan with ``ic`` and the levels set to it (its methods replanned
        when the levels changed), and the structure (searched again when it was searched and
        the kept candidate is not the searched one).
    """
    mode, op = plan.ic_mode, plan.operating_point
    if mode == "auto" and op.at_rest:  # the input's response from rest: x(0) = 0
        assert op.start is not None
        note = f"x(0) not estimated: the log starts at rest ({op.rest_note()})"
        return InitialState(mode, False, note=note), plan, choice
    cands = candidates(plan, spec, choice.structure)
    if len(cands) <= 1:
        if mode != "auto":
            return InitialState(mode, plan.ic, note=f"--ic {mode}"), plan, choice
        why = (
            "with both rest levels estimated it is not determined"
            if op.fit_u0 and op.fit_y0
            else "no method run estimates x(0)"
        )
        return InitialState(mode, False, note=f"x(0) not estimated: {why}"), plan, choice
    N = plan.n_estimation
    capable = names_where(plan.methods, "estimates_x0")
    plans = [_plan_of(plan, spec, c) for c in cands]  # each with its grids (known levels)
    with clock.stage("initial state"):
        if not any(method(m).starts_from for m in capable):  # ls only: decide with ls (cheap)
            fits, pres = _ls_fits(plans, choice.structure, spec, cands)
        else:
            fits, pres = _srivc_fits(plans, choice, spec, cands), [None] * len(cands)
        scores = [_scores(e, scorer.rebound(p), N) for e, p in zip(fits, plans, strict=True)]
    bics = [b for b, _ in scores]
    vals = [v if b is not None else None for b, v in scores]
    best = _best(bics, fits, vals)
    decision = _decision(mode, cands, bics, best, vals=vals)
    new_plan, kept, pre = plans[best], fits[best], pres[best]
    searched = choice.alpha_search is not None or choice.order_search is not None
    searched = searched or choice.delay_search is not None
    if best != 0 and searched:  # the searches again, with the kept start
        try:
            # the structure the order search chose stands; its α and τ are searched again
            again = resolve_structure(
                new_plan, spec, scorer.rebound(new_plan), clock, orders=choice.order_search
            )
        except CANDIDATE_ERRORS as exc:  # the searched start stands: the searches held there
            note = f"{decision.note}; but the searches with it failed ({failure_reason(exc)})"
            decision = _decision(mode, cands, bics, 0, note=note)
            return decision, plan, _with_prior(choice, fits[0])
        return decision, new_plan, again
    if pre is not None:  # ls only: its prefiltering (every column) serves the run
        made = {"ls": kept} if kept is not None else {}
        return replace(decision, prefiltered=pre, made=made), new_plan, choice
    if kept is not None and best != 0:
        kept = _finish(new_plan, choice, spec, cands[best], kept)
    return decision, new_plan, _with_prior(choice, kept)


#: validation fits closer than this (points) are a tie, decided by BIC: far below what tells
#: two starts apart on real logs (the buck converter: 53.1 against 44.6), above the round-off
#: of two exact fits
VAL_TIE = 0.01
#: BICs closer than this are one fit reached two ways (for n = 1, the levels estimated and
#: y0 with x(0) span the same responses): far below any evidence (Kass & Raftery's scale
#: starts at 2), above the stopping rules' round-off (N·1e-9)
BIC_TIE = 0.01


def _best(bics: list[float | None], fits, vals: list[float | None] | None = None) -> int:
    """The candidate of lowest BIC — of highest validation fit when the run is validated
    (``vals``; within VAL_TIE points, of lowest BIC) —; among ties (``BIC_TIE``) the one of
    fewest parameters, then without x(0), then the first (the searched start)."""
    ok = [i for i, b in enumerate(bics) if b is not None]
    if not ok:
        return 0
    scored = [i for i in ok if vals is not None and vals[i] is not None]
    if scored:  # validated: the start that generalises, as the order and α searches choose
        top = max(vals[i] for i in scored)  # type: ignore[index, type-var]
        ok = [i for i in scored if vals[i] >= top - VAL_TIE]  # type: ignore[index, operator]
    low = min(bics[i] for i in ok)  # type: ignore[type-var]
    tied = [i for i in ok if bics[i] <= low + BIC_TIE]  # type: ignore[operator]

    def rank(i):
        e = fits[i]
        p = sum(1 for k in e.theta_names if k != "alpha" and not k.startswith("delay"))
        return (p, e.x0 is not None, i)

    return min(tied, key=rank)


def _with_prior(choice: StructureChoice, est: Estimate | None) -> StructureChoice:
    """``choice`` with ``est`` as the srivc row's fit when it is one of its structure."""
    if est is None or not est.converged or est.structure != choice.structure:
        return choice
    return replace(choice, prior=est)


def _plan_of(plan: RunPlan, spec: PipelineSpec, cand: Candidate) -> RunPlan:
    """The plan with a candidate's x(0) choice and levels (grids and methods for them)."""
    if cand.op is plan.operating_point:
        return replace(plan, ic=cand.ic)
    return replace(with_levels(plan, spec, cand.op), ic=cand.ic)


def _decision(mode, cands, bics, best, note: str | None = None, vals=None) -> InitialState:
    """The :class:`InitialState` of keeping candidate ``best`` (``vals``: the candidates'
    validation fit %, named in the note when the run is validated)."""
    c = cands[best]
    with_x0 = [b for k, b in zip(cands, bics, strict=True) if k.ic and b is not None]
    without = [b for k, b in zip(cands, bics, strict=True) if not k.ic and b is not None]
    if note is None:
        b = bics[best]
        shown = vals if vals is not None and vals[best] is not None else None

        def said(i: int) -> str:
            if bics[i] is None:
                return f"{cands[i].label}: no stable fit"
            v = f", validation fit {shown[i]:.1f} %" if shown and shown[i] is not None else ""
            return f"{cands[i].label} {bics[i]:.1f}{v}"

        if b is None:
            note = "no candidate start gave a stable fit: " + c.label
        else:
            others = "; ".join(said(i) for i in range(len(cands)) if i != best)
            v = f", validation fit {shown[best]:.1f} %" if shown else ""
            note = f"{c.label}: BIC {b:.1f}{v}" + (f" (vs {others})" if others else "")
        note = ("x(0) estimated — " if c.ic else "x(0) not estimated — ") + note
    return InitialState(
        mode,
        c.ic,
        min(with_x0) if with_x0 else None,
        min(without) if without else None,
        note,
        tuple((k.label, v) for k, v in zip(cands, bics, strict=True)),
        tuple(vals) if vals is not None and any(v is not None for v in vals) else (),
    )


def _srivc_fits(plans: list[RunPlan], choice: StructureChoice, spec: PipelineSpec, cands):
    """srivc of every candidate at the structure on its own grid (the searched fit for the
    plan's own), with the α search's looser stopping rule, each started from the searched
    fit."""
    st = choice.structure
    first, prior = cands[0], choice.prior
    base = None
    if prior is not None and prior.structure == st and (prior.x0 is not None) == first.ic:
        base = prior
    else:
        try:
            base = srivc_at(plans[0].estimation_grid, st, ic=first.ic, prefilter=spec.prefilter,
                            tol=spec.srivc_tol, max_iter=spec.srivc_max_iter,
                            levels=(first.op.u0_flags, first.op.fit_y0))  # fmt: skip
        except CANDIDATE_ERRORS:
            base = None
    out: list[Estimate | None] = [base]
    for c, p in zip(cands[1:], plans[1:], strict=True):
        # the output error ranks second-order in θ's error: the looser rule ranks as well
        start = None
        if base is not None and not (c.op.fit_u0 or c.op.fit_y0):
            start = (base.a, base.b_all, None)
        try:
            e = srivc_at(p.estimation_grid, st, ic=c.ic, prefilter=spec.prefilter, start=start,
                         tol=SEARCH_TOL, max_iter=SEARCH_MAX_ITER,
                         levels=(c.op.u0_flags, c.op.fit_y0))  # fmt: skip
        except CANDIDATE_ERRORS:
            e = None
        out.append(e)
    return out


def _finish(plan: RunPlan, choice: StructureChoice, spec: PipelineSpec, cand, est):
    """The kept candidate's loosely converged fit finished to full tolerance (the srivc row
    then reuses it), or None when that fails."""
    try:
        return srivc_at(plan.estimation_grid, choice.structure, ic=cand.ic,
                        prefilter=spec.prefilter,
                        start=(est.a, est.b_all, est.x0, (est.u0s, est.y0)),
                        tol=spec.srivc_tol, max_iter=spec.srivc_max_iter,
                        levels=(cand.op.u0_flags, cand.op.fit_y0))  # fmt: skip
    except CANDIDATE_ERRORS:
        return None


def _ls_fits(plans: list[RunPlan], st, spec: PipelineSpec, cands):
    """ls of every candidate, on one prefiltering with every column per grid (None where it
    fails), and each candidate's prefiltering (the columns it does not use ride along)."""
    from ..estimate import least_squares
    from .estimators import with_grid_delays

    offsets = any(c.op.fit_u0 or c.op.fit_y0 for c in cands)
    done: dict[int, Prefiltered | None] = {}
    fits: list[Estimate | None] = []
    pres = []
    for c, p in zip(cands, plans, strict=True):
        g = p.estimation_grid
        if id(g) not in done:
            try:
                done[id(g)] = prefilter_grid(g, st, spec.prefilter, ic=True, offsets=offsets)
            except CANDIDATE_ERRORS:
                done[id(g)] = None
        pre = done[id(g)]
        pres.append(pre)
        if pre is None:
            fits.append(None)
            continue
        try:  # scored with the known dead times they were fitted with
            e = least_squares(pre.filtered, ic=c.ic, u0=c.op.u0_flags, y0=c.op.fit_y0)
            fits.append(with_grid_delays(e, g))
        except CANDIDATE_ERRORS:
            fits.append(None)
    return fits, pres
