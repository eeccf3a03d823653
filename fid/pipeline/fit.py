"""One log's run: the record through io → prefilter → estimate → observe, as named steps
(``fit_run`` of one log; several: :mod:`.joint`).

Each step is a function of its own module that returns a typed result with its warnings:

1. :func:`~fid.pipeline.plan.plan_run` — which methods may run, the validation split, grids;
2. :func:`~fid.pipeline.structure.resolve_structure` — α, n, m as given or searched;
   :func:`~fid.pipeline.initial_state.decide_initial_state` — x(0) or not (``--ic``);
3. :func:`prefilter_step` — the prefilter of the structure, filtered once;
4. :func:`~fid.pipeline.estimators.fit_methods` — each method estimated, simulated, scored;
5. :func:`~fid.pipeline.selection.select` — the selected model;
6. :func:`~fid.pipeline.frequency.frequency_step` — G(jω) with its band, the data's estimate;
7. :func:`~fid.pipeline.observe.run_observers` — the fixed and adaptive observers.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from ..methods import names_where
from ..prefilter import Prefiltered, prefilter_grid
from ..record import InitialStateRecord, OperatingPointRecord
from ..record._convert import from_json
from ..types import ModelStructure, Signals
from .clock import Progress, StageClock
from .estimators import fit_methods
from .frequency import frequency_step
from .initial_state import decide_initial_state
from .observe import run_observers
from .plan import RunPlan, plan_run
from .record import RunRecord
from .score import Scorer
from .selection import SELECTION_RULE, select
from .structure import resolve_structure

if TYPE_CHECKING:
    from ..spec import PipelineSpec

__all__ = ["Prefiltered", "expected_stages", "fit_with_plan", "prefilter_step"]

# search steps a progress total counts per α search and per order-search structure (an α
# search takes ~20 srivc fits; the exact number is known only at its end)
ALPHA_SEARCH_STEPS = 20


def fit_with_plan(
    signals: Signals,
    spec: PipelineSpec,
    *,
    validation: Signals | None = None,
    progress: Progress | None = None,
) -> tuple[RunRecord, RunPlan]:
    """One log's run (:func:`fid.pipeline.run.fit_run` of one log), and the plan its methods
    ran on (the estimated dead times, the x(0) decision and the rest levels applied): what a
    joint fit of several logs starts from.

    Parameters
    ----------
    signals : Signals
        The log.
    spec : PipelineSpec
        The settings.
    validation : Signals, optional
        A separate record to validate on.
    progress : callable, optional
        ``progress(stage, done, total)``.

    Returns
    -------
    RunRecord, RunPlan
    """
    plan = plan_run(signals, spec, validation)
    clock = StageClock(expected_stages(plan, spec), progress)
    scorer = Scorer(plan)
    plan, choice, start = _structure_and_start(plan, spec, scorer, clock)
    scorer = scorer.rebound(plan)  # the decision's scores stay good when only `ic` changed
    pre, made = start.prefiltered, start.made  # the x(0) decision's prefiltering and ls fit
    start = replace(start, prefiltered=None, made={})
    if pre is None:
        pre = prefilter_step(plan, choice.structure, spec, clock)
    else:
        with clock.stage("prefilter"):  # already done: the stage still counts for progress
            pass
    filter_spec, filter_note, box = pre.spec, pre.note, [pre.filtered]
    del pre  # the filtered columns (~80 B per sample) go once no method left reads them
    fits = fit_methods(plan, box, choice, spec, scorer, clock, made)
    del made
    chosen = select(fits.results, validated=plan.validation is not None)
    freq = frequency_step(plan, fits.results, clock)
    obs = run_observers(plan, fits.results, chosen.selected, choice.structure, spec, clock)
    clock.finish()
    return _record(spec, plan, choice, start, (filter_spec, filter_note), fits, chosen, freq,
                   obs, clock), plan  # fmt: skip


def _structure_and_start(plan: RunPlan, spec: PipelineSpec, scorer: Scorer, clock: StageClock):
    """α, the order and the dead time (searched or given), then how the log starts (x(0) and
    the open rest levels): the plan with the estimated dead times, the structure, the
    decision."""
    choice = resolve_structure(plan, spec, scorer, clock)
    if choice.delay_free:  # every later step fits u delayed by τ̂ (each input by its τ̂_i)
        plan = plan.with_delay(_estimated_delays(choice))
    start, plan, choice = decide_initial_state(plan, choice, spec, scorer, clock)
    if choice.delay_free:  # τ̂ again when x(0) was kept and the searches re-ran with it
        plan = plan.with_delay(_estimated_delays(choice))
    return plan, choice, start


def _record(spec, plan, choice, start, filtered, fits, chosen, freq, obs, clock) -> RunRecord:
    """The run's record from its steps' results (``filtered``: the filter and its note)."""
    return RunRecord(
        spec=spec,
        signals=plan.signals,
        structure=choice.structure,
        filter_spec=filtered[0],
        filter_note=filtered[1],
        results=fits.results,
        selected=chosen.selected,
        selection_rule=SELECTION_RULE,
        observer=obs.adaptive,
        observer_fixed=obs.fixed,
        observer_note=obs.note,
        warnings=plan.warnings + plan.skipped + choice.warnings + fits.warnings + chosen.warnings,
        timings=clock.timings,
        selection_reason=chosen.reason,
        n_estimation=plan.n_estimation,
        validation=plan.validation,
        grid_note=plan.grid_note,
        alpha_search=choice.alpha_search,
        order_search=choice.order_search,
        observer_source=obs.source,
        frequency=freq,
        delay_search=choice.delay_search,
        operating_point=from_json(OperatingPointRecord, plan.operating_point.to_dict()),
        initial_state=from_json(InitialStateRecord, start.to_dict()),
    )


def _estimated_delays(choice):
    """The run's estimated dead time: each input's τ̂_i (several inputs, ``--delay auto``),
    else the first input's τ̂."""
    ds = choice.delay_search
    return ds.delays if ds is not None and ds.delays else choice.delay


def expected_stages(plan: RunPlan, spec: PipelineSpec) -> int:
    """The number of progress steps a run is expected to report.

    Parameters
    ----------
    plan : RunPlan
        The planned run.
    spec : PipelineSpec
        Its settings (the searches).

    Returns
    -------
    int
        Prefilter, estimate and simulate per method, two observers, and the searches' steps.
    """
    total = 1 + 2 * len(plan.methods) + 2 + 1  # … + frequency
    if plan.ic_mode == "auto" and names_where(plan.methods, "estimates_x0"):
        total += 1  # the x(0) decision
    if spec.n == "auto" or spec.m == "auto":  # one step per structure tried (m ≤ n + 1)
        k = spec.max_order
        total += 1 + ((k * (k + 3)) // 2 if spec.n == spec.m_first else k + 1)
    elif spec.alpha == "auto":  # one step per srivc fit of the α search
        total += 1 + ALPHA_SEARCH_STEPS
    if spec.delay == "auto":  # and of the delay search (~15 fits)
        total += 1 + ALPHA_SEARCH_STEPS
    return total


def prefilter_step(
    plan: RunPlan, structure: ModelStructure, spec: PipelineSpec, clock: StageClock
) -> Prefiltered:
    """Prefilter the estimation part once for every method (stage ``prefilter``).

    Parameters
    ----------
    plan : RunPlan
        The estimation grid and the methods (x(0) columns only when one of them uses them).
    structure : ModelStructure
        α, n, m.
    spec : PipelineSpec
        The prefilter setting and the inter-sample assumption.
    clock : StageClock
        Progress and timings.

    Returns
    -------
    Prefiltered
    """
    ic = plan.ic and bool(names_where(plan.methods, "estimates_x0"))
    op = plan.operating_point
    offsets = (op.fit_u0 or op.fit_y0) and bool(names_where(plan.methods, "estimates_offsets"))
    with clock.stage("prefilter"):
        return prefilter_grid(
            plan.estimation_grid, structure, spec.prefilter, ic=ic, offsets=offsets
        )
