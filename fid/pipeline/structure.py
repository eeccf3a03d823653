"""Resolve the model structure: α, the orders and the dead time as given, or searched."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from ..errors import CANDIDATE_ERRORS, IdentifiabilityError, SpecError, failure_reason
from ..methods import names_where
from ..search.alpha_order import (
    COARSE,
    AlphaSearch,
    OrderSearch,
    finish_alpha,
    search_alpha,
    search_order,
)
from ..types import Estimate, ModelStructure
from .clock import StageClock
from .plan import RunPlan
from .score import Scorer

if TYPE_CHECKING:
    from ..search_results import DelaySearch
    from ..spec import PipelineSpec

__all__ = ["StructureChoice", "resolve_structure"]


@dataclass(frozen=True)
class StructureChoice:
    """The structure a run fits, and how it was found.

    Attributes
    ----------
    structure : ModelStructure
        α, n, m.
    alpha_search : AlphaSearch or None
        When α was searched.
    order_search : OrderSearch or None
        When n or m was searched.
    prior : Estimate or None
        A srivc estimate of the chosen structure that a search already made (srivc reuses it).
    warnings : tuple of str
        What the searches warn about (a bound hit).
    delay : float
        The dead time τ of u, s (given or τ̂).
    delay_search : DelaySearch or None
        When τ was searched.
    rescued : Estimate or None
        oe's fit of the chosen structure where srivc gave no stable model (:mod:`.rescue`);
        the oe row returns it.
    """

    structure: ModelStructure
    alpha_search: AlphaSearch | None
    order_search: OrderSearch | None
    prior: Estimate | None
    warnings: tuple[str, ...]
    delay: float = 0.0
    delay_search: DelaySearch | None = None
    rescued: Estimate | None = None

    @property
    def delay_free(self) -> bool:
        """τ was estimated (so a method that can refines it jointly)."""
        return self.delay_search is not None

    @property
    def alpha_free(self) -> bool:
        """α was estimated (so a method that can refines it jointly)."""
        return self.alpha_search is not None


def resolve_structure(
    plan: RunPlan,
    spec: PipelineSpec,
    scorer: Scorer,
    clock: StageClock,
    *,
    orders: OrderSearch | None = None,
) -> StructureChoice:
    """α, n and m: the spec's, or the searches' (order search, then α search).

    Parameters
    ----------
    plan : RunPlan
        The run (its estimation grid is searched).
    spec : PipelineSpec
        α, n, m (each a value or "auto"), the search settings.
    scorer : Scorer
        Scores the order search's candidates.
    clock : StageClock
        Progress and timings.
    orders : OrderSearch, optional
        An order search already made (with another reading of the log's start): its chosen
        n, m stand and only the α and delay searches of that structure run again.

    Returns
    -------
    StructureChoice

    Raises
    ------
    IdentifiabilityError
        A search finds no stable model, or the estimation part has no more samples than
        parameters.
    SpecError
        ``ao`` does not have n coefficients.
    """
    f = _Found(spec.n, spec.m_first, spec.alpha)
    max_delay = 0.0
    grid = plan.estimation_grid
    ms_of = _ms(plan, spec)
    _check_levels(plan, spec, ms_of)
    lag = 0
    if spec.delay == "auto" and grid.n_inputs > 1:  # one τ per input (α, n, m given)
        return _input_delays(plan, spec, clock, ms_of)
    if spec.delay == "auto":  # the best whole-sample lag first: the searches below run at it
        lag, max_delay = _coarse_lag(plan, spec)
        grid = grid.with_delay(lag * grid.dt)
    common = dict(
        ic=plan.ic,
        prefilter=spec.prefilter,
        tol=spec.srivc_tol,
        max_iter=spec.srivc_max_iter,
        progress=clock.step,
        levels=(plan.operating_point.u0_flags, plan.operating_point.fit_y0),
    )
    _order_step(f, grid, plan, spec, scorer, clock, orders, ms_of, common)
    if spec.delay == "auto" and f.alpha == "auto":  # α and τ together (they trade off)
        from ..search.delay import search_alpha_delay

        with clock.stage("alpha and delay search"):
            try:
                f.a_search, f.d_search = search_alpha_delay(
                    grid, int(f.n), int(f.m), max_delay=max_delay,
                    **common,  # type: ignore[arg-type]
                )  # fmt: skip
            except CANDIDATE_ERRORS as exc:  # the α search alone, at the scan's lag
                f.warnings.append(_search_failed("α and delay", exc, lag * grid.dt))
    _alpha_step(f, grid, plan, spec, scorer, clock, orders, ms_of, common)
    delay = _delay_step(f, grid, spec, lag, max_delay, clock, common)
    structure = ModelStructure(float(f.alpha), int(f.n), ms_of(int(f.m)))
    _check_sizes(plan, spec, structure)
    order = f.order
    if order is not None and order.chosen_scan is not None:  # its fits are let go
        order = replace(order, chosen_scan=None)
    return StructureChoice(
        structure, f.a_search, order, f.prior, tuple(f.warnings), delay, f.d_search, f.rescued
    )


@dataclass
class _Found:
    """What :func:`resolve_structure`'s steps have found so far (each fills in its part):
    n, m and α (a value or ``"auto"`` until searched), the searches, the estimate to start
    from (``prior``), a structure rescued by oe, and the warnings."""

    n: int | str
    m: int | str
    alpha: float | str
    order: OrderSearch | None = None
    a_search: AlphaSearch | None = None
    d_search: DelaySearch | None = None
    prior: Estimate | None = None
    rescued: Estimate | None = None
    warnings: list[str] = field(default_factory=list)


def _order_step(f: _Found, grid, plan, spec, scorer, clock, orders, ms_of, common) -> None:
    """n and m: given, the order search's (``orders``: one already made, its choice stands)."""
    if orders is not None and (f.n == "auto" or f.m == "auto"):
        f.order = orders  # its structure stands: the α and delay searches run again
        f.n, f.m = orders.chosen
        return
    if not (f.n == "auto" or f.m == "auto"):
        return
    with clock.stage("order search"):
        order = search_order(
            grid,
            alpha=f.alpha,
            n_values=range(1, spec.max_order + 1) if f.n == "auto" else [int(f.n)],
            # m up to n + 1: the biproper candidates (a direct term) too
            m_values=range(1, spec.max_order + 2) if f.m == "auto" else [int(f.m)],
            score=scorer,
            ms_of=ms_of,
            validated=plan.validation is not None,
            **common,
        )
    f.order = order
    f.n, f.m = n, m = order.chosen
    f.warnings.extend(order.warnings)
    f.a_search = order.alpha_searches.get((n, m))
    f.prior = order.estimates.get((n, m))
    f.rescued = order.rescued.get((n, m))
    if f.rescued is not None and f.alpha == "auto":  # oe rescued it, refining α jointly:
        f.alpha = f.rescued.structure.alpha  # no α search to redo
        f.warnings.append(_rescued_alpha(f.rescued, order))


def _alpha_step(f: _Found, grid, plan, spec, scorer, clock, orders, ms_of, common) -> None:
    """α when it is ``auto`` and no search has found it: the order search's scan of the
    chosen structure finished, or a search of its own; oe's joint refinement when both fail."""
    # the order search's scan of the chosen structure, on these data (not a search redone
    # with another reading of the start): the α search's first half, already made
    scan = f.order.chosen_scan if f.order is not None and orders is None else None
    n, m = int(f.n), int(f.m)
    if f.alpha == "auto" and f.a_search is None:
        with clock.stage("alpha search"):
            try:
                if scan is not None:
                    f.a_search = finish_alpha(
                        scan, tol=spec.srivc_tol, max_iter=spec.srivc_max_iter
                    )
                else:
                    validate = (
                        (lambda e: scorer(e).validation_fit_percent)
                        if plan.validation is not None
                        else None
                    )
                    f.a_search = search_alpha(grid, n, ms_of(m), validate=validate, **common)
            except CANDIDATE_ERRORS as exc:  # oe from other starts, α refined jointly
                f.rescued = _rescue_alpha(grid, n, ms_of(m), exc, common)
                f.alpha = f.rescued.structure.alpha
                why = failure_reason(exc).split(";")[0]
                f.warnings.append(
                    f"alpha: {why}; α = {f.alpha:.4g} from oe's joint refinement (rescued)"
                )
    if f.a_search is not None:
        f.alpha = f.a_search.alpha
        f.prior = f.a_search.estimate  # with the joint (θ, α) covariance
        if f.a_search.hit_bound:
            f.warnings.append(f"alpha: {f.a_search.note.split('; ')[-1]}")


def _delay_step(f: _Found, grid, spec, lag, max_delay, clock, common) -> float:
    """The dead time: the grid's (given), or searched at the found α (when the α–τ search
    did not find it); the lag scan's whole-sample lag when the search fails."""
    delay = float(grid.delay)
    if spec.delay == "auto" and f.d_search is None:
        from ..search.delay import search_delay

        with clock.stage("delay search"):
            try:
                f.d_search = search_delay(
                    grid, int(f.n), int(f.m), float(f.alpha), lag=lag, max_delay=max_delay,
                    alpha_free=f.a_search is not None, **common,
                )  # fmt: skip
            except CANDIDATE_ERRORS as exc:  # τ stays the lag scan's whole-sample lag
                f.warnings.append(_search_failed("delay", exc, delay))
    if f.d_search is not None:
        delay, f.prior = f.d_search.delay, f.d_search.estimate  # with the joint covariance
        if f.d_search.hit_bound == "upper":
            f.warnings.append(f"delay: {f.d_search.note.split('; ')[-1]}")
    return delay


def _rescued_alpha(est: Estimate, order: OrderSearch) -> str:
    n, m = order.chosen
    return (
        f"alpha: srivc's α search of n={n}, m={m} found no stable model; α = "
        f"{est.structure.alpha:.4g} from oe's joint refinement (rescued)"
    )


def _search_failed(what: str, exc: BaseException, delay: float) -> str:
    return (
        f"delay: the {what} search failed ({failure_reason(exc).split(';')[0]}); τ = {delay:g} s, "
        "the lag scan's whole-sample lag"
    )


def _rescue_alpha(grid, n: int, ms: tuple[int, ...], exc: BaseException, common) -> Estimate:
    """oe with α free from ls at α = 0.5 and 1 (the α search found no stable srivc model),
    or the search's error when oe finds none either."""
    from ..search.alpha_order import _ls_start
    from ..search.rescue import Start, rescue_structure

    starts = []
    for a in (0.5, 1.0):
        st = ModelStructure(a, n, ms)
        try:
            ls = _ls_start(grid, st, common["prefilter"], common["ic"], common["levels"])
        except CANDIDATE_ERRORS:
            continue
        starts.append(Start(f"ls at α={a:g}", a, ls.a, ls.b_all))
    out = rescue_structure(
        grid, ModelStructure(0.5, n, ms), starts, ic=common["ic"],
        levels=common["levels"], alpha_free=True,
    )  # fmt: skip
    if out.estimate is None:
        tried = f"oe from other starts: {out.note}" if starts else "no start for oe either"
        raise IdentifiabilityError(f"{failure_reason(exc)} ({tried})") from exc
    return out.estimate


def _input_delays(plan: RunPlan, spec: PipelineSpec, clock: StageClock, ms_of):
    """The choice of a several-input run with ``--delay auto``: every input's τ_i
    (:func:`.input_delays.search_input_delays`) at the given structure."""
    from ..inputs import check_delay
    from ..search.delay import default_max_delay
    from ..search.input_delays import search_input_delays

    grid = plan.estimation_grid
    max_delay = spec.max_delay if spec.max_delay is not None else default_max_delay(grid)
    check_delay(max_delay, (grid.n_grid - 1) * grid.dt, "max-delay")
    m = int(spec.m_first)
    structure = ModelStructure(float(spec.alpha), int(spec.n), ms_of(m))
    _check_sizes(plan, spec, structure)
    with clock.stage("delay search"):
        d_search, taus = search_input_delays(
            grid, structure, max_delay=max_delay, ic=plan.ic, prefilter=spec.prefilter,
            tol=spec.srivc_tol, max_iter=spec.srivc_max_iter, progress=clock.step,
        )  # fmt: skip
    warnings = (f"delay: {d_search.note.split('; ')[-1]}",) if d_search.hit_bound == "upper" else ()
    return StructureChoice(structure, None, None, d_search.estimate, warnings, taus[0], d_search)


def _coarse_lag(plan: RunPlan, spec: PipelineSpec) -> tuple[int, float]:
    """The best whole-sample lag of ``delay.best_lag`` in [0, max delay] for the structure
    (the largest the order search tries, and each coarse α when α is searched), and the max
    delay."""
    from ..inputs import check_delay
    from ..search.delay import best_lag, default_max_delay

    grid = plan.estimation_grid
    max_delay = spec.max_delay if spec.max_delay is not None else default_max_delay(grid)
    check_delay(max_delay, (grid.n_grid - 1) * grid.dt, "max-delay")
    n = spec.max_order if spec.n == "auto" else int(spec.n)
    m = n if spec.m_first == "auto" else min(int(spec.m_first), n + 1)
    alphas = COARSE if spec.alpha == "auto" else (float(spec.alpha),)
    structures = [ModelStructure(a, n, m) for a in alphas]
    ic = plan.ic
    op = plan.operating_point
    const = op.fit_u0 or op.fit_y0
    if op.step_at_t0 and op.fit_y0 and not (op.fit_u0 or ic):
        # a step at t0 from rest: ŷ is y0 until t0 + τ, so y's first value is y0 within its
        # noise, and the ranking of lags uses it. With a free constant instead, a step
        # input's lagged columns trade against it and ls's best lag drifted to the long ones
        # (the TCLab step test: 46 s, 13 s with y0 at y's first value; the reference's 8 s)
        grid = replace(grid, y=grid.y - grid.y[0])
        const = False
    lag = best_lag(grid, structures, prefilter=spec.prefilter, ic=ic, max_delay=max_delay,
                   const=const)  # fmt: skip
    return lag, float(max_delay)


def _ms(plan: RunPlan, spec: PipelineSpec) -> Callable[[int], tuple[int, ...]]:
    """Every input's m for a first-input m: one m (given, or searched with ``--m auto``)
    applies to every input; a list gives each input its own."""
    k = plan.signals.n_inputs
    listed = spec.m if isinstance(spec.m, tuple) else None
    if k == 1:
        if listed is not None and len(listed) > 1:
            raise SpecError(
                f"m lists {len(listed)} values (one per input) but the log has one "
                "input; give one m, or name every input (--u-col a,b or repeated --u)"
            )
        return lambda m: (m,)
    if spec.m == "auto" or listed is None or len(listed) == 1:
        return lambda m: (m,) * k
    fixed = spec.m_per_input(k)[1:]
    return lambda m: (m, *fixed)


def _check_levels(plan: RunPlan, spec: PipelineSpec, ms_of) -> None:
    """Several inputs' levels estimated with n, m and the dead times given: whether the data
    can tell them apart, said once before anything is fitted (IdentifiabilityError; in a
    search each candidate is checked by its estimators and fails alone)."""
    from ..estimate import check_levels

    op = plan.operating_point
    flags = op.u0_flags
    if not isinstance(flags, tuple) or "auto" in (spec.n, spec.m) or spec.delay == "auto":
        return
    alpha = 1.0 if spec.alpha == "auto" else float(spec.alpha)
    m = int(spec.m_first)
    st = ModelStructure(alpha, int(spec.n), ms_of(m))
    check_levels(st, flags, plan.grid.delays, ic=plan.ic, y0=op.fit_y0,
                 input_names=plan.signals.input_names)  # fmt: skip


def _check_sizes(plan: RunPlan, spec: PipelineSpec, structure: ModelStructure) -> None:
    noise = bool(names_where(plan.methods, "noise_params"))
    n_par = structure.n_params + (structure.n if noise else 0)
    if plan.n_estimation <= n_par:
        raise IdentifiabilityError(
            f"need more samples than parameters: {plan.n_estimation} samples for {n_par} parameters"
        )
    if spec.ao is not None and len(spec.ao) != structure.n:
        raise SpecError(f"ao must have n={structure.n} coefficients, got {len(spec.ao)}")
