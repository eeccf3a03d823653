"""The record of one ``fid fit`` run: what the pipeline hands the report writers.

Everything it gathers is a floor type — the stage results (:mod:`fid.types`), the searches'
(:mod:`fid.search_results`), fit.json's sections (:mod:`fid.record`) — but the settings it ran
with (:class:`~fid.spec.PipelineSpec`), which is why it lives with the pipeline. fid.report turns
it into fit.json's :class:`~fid.record.FitRecord`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..frequency import FrequencyResponses
    from ..record import InitialStateRecord, OperatingPointRecord
    from ..search_results import AlphaSearch, DelaySearch, OrderSearch
    from ..spec import PipelineSpec
    from ..types import (
        FilterSpec,
        MethodResult,
        ModelStructure,
        ObserverResult,
        Signals,
        Validation,
    )

__all__ = ["RunRecord"]


@dataclass(frozen=True)
class RunRecord:
    """Everything a ``fid fit`` run produced, for the report writers.

    Attributes
    ----------
    spec : PipelineSpec
        The settings of the run.
    signals : Signals
        The log.
    structure : ModelStructure
        α, n, m fitted (after the searches).
    filter_spec : FilterSpec
        The prefilter used.
    filter_note : str or None
        How the prefilter was chosen.
    results : dict of str to MethodResult
        One per method that gave an estimate, in the order they ran.
    selected : str or None
        The method whose model is selected (None when no model is stable).
    selection_rule, selection_reason : str
        The rule, and why it chose ``selected``.
    observer, observer_fixed : ObserverResult or None
        The adaptive observer (rls trajectory) and the one with a fixed batch estimate.
    observer_source : str or None
        The method whose estimate the fixed observer uses.
    observer_note : str
        How a_o was chosen.
    warnings : tuple of str
        Every warning of the run, in order.
    timings : dict of str to float
        Seconds per stage.
    n_estimation : int
        Samples used for estimation (the rest validate).
    validation : Validation or None
        How the run was validated.
    grid_note : str or None
        What was done for non-uniform sampling.
    alpha_search : AlphaSearch or None
        The α search, when α was estimated.
    order_search : OrderSearch or None
        The order search, when n or m was searched.
    frequency : FrequencyResponses or None
        Each stable estimate's G(jω) with its 95 % band, the data's estimate, the truth.
    delay_search : DelaySearch or None
        The dead-time search, when τ was estimated.
    operating_point : OperatingPointRecord or None
        The rest levels u0, y0 (each mode and value, fid.pipeline.offsets), as fit.json holds
        them.
    initial_state : InitialStateRecord or None
        How x(0) was decided (``--ic``): mode, decision, rule and the criteria.
    """

    spec: PipelineSpec
    signals: Signals
    structure: ModelStructure
    filter_spec: FilterSpec
    filter_note: str | None
    results: dict[str, MethodResult]
    selected: str | None
    selection_rule: str
    observer: ObserverResult | None
    observer_fixed: ObserverResult | None
    observer_note: str
    warnings: tuple[str, ...]
    timings: dict[str, float]
    selection_reason: str = ""
    n_estimation: int = 0
    validation: Validation | None = None
    grid_note: str | None = None
    alpha_search: AlphaSearch | None = None
    order_search: OrderSearch | None = None
    observer_source: str | None = None
    frequency: FrequencyResponses | None = None
    delay_search: DelaySearch | None = None
    operating_point: OperatingPointRecord | None = None
    initial_state: InitialStateRecord | None = None
