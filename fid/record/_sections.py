"""The sections of fit.json around the estimates: the log, the structure and its searches,
validation, the prefilter, the rest levels and x(0), the metrics and the observer.

Each record's fields are the section's keys, in the order fid writes them (docs/formats.md says
what each means); ``Num`` is a number or null (a value fid could not compute).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ._base import Record, empty, record

__all__ = [
    "AlphaRecord",
    "DelayRecord",
    "ICCandidate",
    "InitialStateRecord",
    "InputRecord",
    "IntersampleRecord",
    "LevelRecord",
    "MetricsRecord",
    "MetricsResidualTest",
    "Num",
    "ObserverRecord",
    "OperatingPointRecord",
    "OrderRow",
    "OrderSearchRecord",
    "PrefilterRecord",
    "SamplingRecord",
    "StartRecord",
    "StructureRecord",
    "ValidationRecord",
]

Num = float | None
Nums = tuple[float | None, ...]


@record
class InputRecord(Record):
    """``input``: the log fitted (path, sha256, format, samples, dt, t0, the columns read and the
    MCAP selection, what loading noted)."""

    path: str
    sha256: str
    format: str
    n_samples: int
    dt: Num
    t0: Num = None
    columns: Mapping[str, str | None] = empty()
    selection: Mapping[str, Any] = empty()
    notes: tuple[str, ...] = ()


@record
class StructureRecord(Record):
    """``structure``: α, n, m fitted, and whether some input has a direct term (m = n + 1)."""

    alpha: float
    n: int
    m: int
    direct_term: bool = False


@record
class AlphaRecord(Record):
    """``alpha``: given, or searched (``mode`` auto) with its standard error, interval, profile."""

    mode: str
    estimate: float
    std: Num = None
    ci95: Nums | None = None
    corr_a1: Num = None
    hit_bound: str | float | None = None
    evaluations: int | None = None
    profile: tuple[Nums, ...] | None = None
    profile_converged: tuple[bool | None, ...] | None = None
    note: str | None = None


@record
class DelayRecord(AlphaRecord):
    """``delay``: the dead time τ (s), given or searched; with several inputs ``delays`` (and
    their ``stds`` when searched)."""

    max_delay: Num = None
    scan_lag: Num = None
    delays: tuple[float, ...] | None = None
    stds: Nums | None = None


@record
class OrderRow(Record):
    """One structure of the order search."""

    n: int
    m: int
    alpha: Num = None
    p: int | None = None
    fit_percent: Num = None
    validation_fit_percent: Num = None
    sigma2: Num = None
    aic: Num = None
    bic: Num = None
    stable: bool | None = None
    converged: bool | None = None
    note: str = ""
    rescued: bool = False


@record
class OrderSearchRecord(Record):
    """``structure_search``: the rule, the structure chosen (``{"n", "m"}``) and every row."""

    rule: str = ""
    chosen: Mapping[str, int] = empty()
    table: tuple[OrderRow, ...] = ()


@record
class SamplingRecord(Record):
    """``sampling``: whether the log was uniformly sampled, and what was done if not."""

    uniform: bool = True
    note: str | None = None


@record
class ValidationRecord(Record):
    """``validation``: a held-out ``fraction`` of the log, or a separate log (``data``)."""

    kind: str
    fraction: Num = None
    path: str | None = None
    sha256: str | None = None
    n_estimation: int | None = None
    n_validation: int | None = None
    t_start: Num = None
    note: str | None = None


@record
class PrefilterRecord(Record):
    """``prefilter``: F(p^α) used, and whether it was given or chosen."""

    kind: str = ""
    spec: str
    coefficients: Nums | None = None
    omega: Num = None
    kappa: Num = None
    chosen: str | None = None
    note: str | None = None


@record
class IntersampleRecord(Record):
    """``intersample``: how u (and y) moved between samples."""

    u: str
    y: str = "foh"


@record
class LevelRecord(Record):
    """A rest level (``operating_point.u0``, ``y0``, ``u0_inputs[i]``): mode, value, the ``auto``
    rule that chose it, and (``first``) the samples averaged."""

    mode: str = "value"
    value: Num = None
    n_first: int | None = None
    auto: str | None = None


@record
class StartRecord(Record):
    """``operating_point.start``: how the log starts (at rest? a step at t0?)."""

    at_rest: bool | None = None
    window_samples: int | None = None
    window_s: Num = None
    change: Num = None
    allowed: Num = None
    noise: Num = None
    near_zero: bool | None = None
    note: str | None = None
    step_at_t0: bool | None = None


@record
class OperatingPointRecord(Record):
    """``operating_point``: the rest levels u0 (the first input's), y0, every input's
    (``u0_inputs``, several inputs), and the start they were judged from."""

    u0: LevelRecord | None = None
    y0: LevelRecord | None = None
    u0_inputs: tuple[LevelRecord, ...] = ()
    start: StartRecord | None = None


@record
class ICCandidate(Record):
    """One start the x(0) decision compared."""

    start: str
    bic: Num = None
    validation_fit_percent: Num = None


@record
class InitialStateRecord(Record):
    """``initial_state``: how x(0) was decided (``--ic``), or (mode ``past``) the held past input
    that stands for it in a joint fit (``--past``)."""

    mode: str
    estimated: bool
    rule: str | None = None
    bic_with_x0: Num = None
    bic_without_x0: Num = None
    note: str = ""
    candidates: tuple[ICCandidate, ...] = ()
    past_s: Num = None  # mode "past" (a joint fit's --past): the held past input's length, s
    past_level: Num = None  # its level relative to the rest level, and its standard error
    std_past_level: Num = None


@record
class MetricsResidualTest(Record):
    """``metrics.residual_test``: the selected estimate's residual verdict."""

    passed: bool | None = None
    white: bool | None = None
    independent: bool | None = None
    on: str = "estimation"
    summary: str = ""


@record
class MetricsRecord(Record):
    """``metrics``: the selected estimate's fit %, residual RMS, validation fit % and test."""

    fit_percent: Num = None
    residual_rms: Num = None
    validation_fit_percent: Num = None
    residual_test: MetricsResidualTest | None = None


@record
class ObserverRecord(Record):
    """``observer``: the adaptive observer (8)+(10): its mode, where θ came from, a_o, the
    observer's poles (re, im) and the innovation's RMS."""

    mode: str | None = None
    parameters_from: str | None = None
    ao: Nums | None = None
    roots: tuple[Nums, ...] = ()
    note: str | None = None
    innovation_rms: Num = None
