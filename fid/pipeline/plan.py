"""Plan a run: which methods may run on this log, the validation split, the grids.

The first step of :func:`fid.pipeline.fit_run`. It decides nothing numerical; every ability it
asks about comes from the method table (:mod:`fid.methods`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import IdentifiabilityError, SpecError
from ..methods import names_where
from ..types import Grid, Signals, Validation
from .offsets import OperatingPoint, operating_point

if TYPE_CHECKING:
    from ..spec import PipelineSpec

__all__ = ["MIN_VALIDATION", "RunPlan", "plan_run", "with_levels"]

# the smallest held-out part worth a fit percentage and a residual test
MIN_VALIDATION = 60


@dataclass(frozen=True)
class RunPlan:
    """What a run will do before anything is estimated.

    Attributes
    ----------
    signals : Signals
        The log.
    methods : tuple of str
        The methods that will run, in table order (those this log cannot serve removed).
    grid : Grid
        The whole log on the filters' uniform grid.
    estimation_grid : Grid
        Its estimation part (all of it unless a fraction is held out).
    n_estimation : int
        Samples of the estimation part.
    validation : Validation or None
        How the run is validated.
    validation_signals : Signals or None
        Another record to validate on (``--validate-data``).
    validation_grid : Grid or None
        That record on its grid.
    ic : bool
        x(0) is estimated by the methods that can (with ``--ic auto``: as decided, False
        until then).
    operating_point : OperatingPoint
        The rest levels u0, y0; the grids hold the data minus the known ones.
    ic_mode : str
        ``--ic``: auto, on or off.
    grid_note : str or None
        What was done for a non-uniform log.
    warnings : tuple of str
        What planning could not honour.
    skipped : tuple of str
        The requested methods this log (or its rest levels) cannot serve, a note each.
    """

    signals: Signals
    methods: tuple[str, ...]
    grid: Grid
    estimation_grid: Grid
    n_estimation: int
    validation: Validation | None
    validation_signals: Signals | None
    validation_grid: Grid | None
    ic: bool
    grid_note: str | None
    warnings: tuple[str, ...]
    operating_point: OperatingPoint = OperatingPoint("value", "value", 0.0, 0.0)
    ic_mode: str = "off"
    skipped: tuple[str, ...] = ()

    def with_delay(self, delay) -> RunPlan:
        """The plan with u's dead time on every grid.

        Parameters
        ----------
        delay : float or tuple of float
            τ in s (the first input's), or one per input.

        Returns
        -------
        RunPlan
        """
        from dataclasses import replace

        v = self.validation_grid

        def on(g):
            return g.with_delays(delay) if isinstance(delay, tuple) else g.with_delay(delay)

        return replace(
            self,
            grid=on(self.grid),
            estimation_grid=on(self.estimation_grid),
            validation_grid=None if v is None else on(v),
        )

    @property
    def held_out(self) -> bool:
        """The end of the log is held out for validation."""
        return self.n_estimation < self.signals.n_samples


def _any_delay(delay, k: int) -> bool:
    """A given dead time that is not zero for every input."""
    from ..inputs import per_input_delays

    return bool(delay) and any(per_input_delays(delay, k))


def plan_run(signals: Signals, spec: PipelineSpec, validation: Signals | None = None) -> RunPlan:
    """The :class:`RunPlan` of fitting ``signals`` with ``spec``.

    Parameters
    ----------
    signals : Signals
        The log to fit (with ``y``).
    spec : PipelineSpec
        The run's settings.
    validation : Signals, optional
        A separate record to validate on.

    Returns
    -------
    RunPlan

    Raises
    ------
    IdentifiabilityError
        The input is constant at its rest level (or u0 is estimated on a step test).
    SpecError
        No requested method can fit this log, a validation part is too short, or
        ``FID_JOBS`` is not a whole number ≥ 1.
    """
    from ..prefilter import describe_grid, make_grid
    from ..search.parallel import jobs

    jobs()  # FID_JOBS is checked before anything runs (SpecError)
    n_est, split = _split(signals, spec)
    op = operating_point(signals, spec, n_est)
    if op.fit_y0 and op.fit_u0 and spec.ic == "on":
        raise IdentifiabilityError(
            "with x(0) estimated (--ic on), u0 and y0 are not determined together (only "
            "y0·a_n − u0·b_m is): give one of them as a value or first, or --ic off|auto"
        )
    if op.fit_y0 and spec.ic == "on" and np.ptp(np.asarray(signals.u)) == 0:
        raise IdentifiabilityError(
            "a step test with y0 estimated cannot determine x(0) too (the free response, "
            "y0 and the gain trade off): give --y0 VALUE|first, or --ic off|auto"
        )
    # the first input's excitation is judged against its rest level (a step test is one);
    # the others' must vary
    for name, u in list(zip(signals.input_names, signals.inputs, strict=True))[1:]:
        if np.ptp(np.asarray(u)) == 0:
            raise IdentifiabilityError(f"input {name!r} is constant: it does not excite the model")
    warnings: list[str] = list(op.warnings)
    grid = make_grid(op.deviations(signals), spec.intersample)
    gap = _gap_warning(signals)
    if gap:
        warnings.append(gap)
    if spec.delay == "auto" and signals.n_inputs > 1 and "auto" in (spec.alpha, spec.n, spec.m):
        raise SpecError(
            "--delay auto with several inputs needs α, n and m given (not auto), or give the "
            "inputs their dead times (--delay 0.3,0.5; docs/delay.md)"
        )
    if (
        op.fit_u0
        and spec.ic == "on"
        and (spec.delay == "auto" or _any_delay(spec.delay, signals.n_inputs))
    ):
        raise SpecError(
            "--u0 estimate with --delay and --ic on: u0 and x(0) are not estimated together "
            "with a dead time; give u0 as a value or first, or --ic off|auto (docs/delay.md)"
        )
    if spec.delay != "auto" and spec.delay:
        from ..inputs import check_delay, per_input_delays

        delays = per_input_delays(spec.delay, signals.n_inputs)
        for tau in delays:
            check_delay(tau, float(signals.t[-1] - signals.t[0]))
        grid = grid.with_delays(delays)
    methods, skipped = _plan_methods(spec, op, signals, grid)
    val_grid = None
    if validation is not None:
        split = _validation_record(signals, validation)
        val_grid = make_grid(op.deviations(validation), spec.intersample).with_delays(grid.delays)
    ic = spec.ic == "on"
    if ic:
        no_ic = names_where(methods, "estimates_x0", False)
        if no_ic:
            warnings.append(
                f"{', '.join(no_ic)}: x(0) is not estimated by "
                f"{'these methods' if len(no_ic) > 1 else 'this method'} (--ic applies to "
                f"{_listed('estimates_x0')})"
            )
    return RunPlan(
        signals=signals,
        methods=tuple(methods),
        grid=grid,
        estimation_grid=grid.head(n_est) if n_est < signals.n_samples else grid,
        n_estimation=n_est,
        validation=split,
        validation_signals=validation,
        validation_grid=val_grid,
        ic=ic,
        grid_note=describe_grid(signals, grid),
        warnings=tuple(warnings),
        operating_point=op,
        ic_mode=spec.ic,
        skipped=tuple(skipped),
    )


def _plan_methods(spec: PipelineSpec, op: OperatingPoint, signals: Signals, grid: Grid):
    """The requested methods this log and these levels allow, and a note per one skipped."""
    methods, skipped = list(spec.methods), []
    if op.fit_u0 or op.fit_y0:
        methods, dropped = _offsets_only(methods, op)
        skipped += dropped
    if signals.n_inputs > 1:
        methods, dropped = _multi_input_only(methods, signals.n_inputs)
        skipped += dropped
    if grid.rows is not None:
        methods, dropped = _uniform_only(methods)
        skipped += dropped
    return methods, skipped


def with_levels(plan: RunPlan, spec: PipelineSpec, op: OperatingPoint) -> RunPlan:
    """``plan`` at the operating point ``op`` (the start decision kept other rest levels): its
    grids hold the data minus op's known levels, and its methods (with their skip notes) are
    planned again for the levels it estimates.

    Parameters
    ----------
    plan : RunPlan
        The planned run.
    spec : PipelineSpec
        The requested methods and the inter-sample assumption.
    op : OperatingPoint
        The levels to fit with.

    Returns
    -------
    RunPlan
    """
    from dataclasses import replace

    from ..prefilter import make_grid

    old = plan.operating_point
    if (op.u0, op.y0, op.u0_others) != (old.u0, old.y0, old.u0_others):
        delays = plan.grid.delays
        grid = make_grid(op.deviations(plan.signals), spec.intersample).with_delays(delays)
        n = plan.n_estimation
        val = plan.validation_signals
        plan = replace(
            plan,
            grid=grid,
            estimation_grid=grid.head(n) if n < plan.signals.n_samples else grid,
            validation_grid=None
            if val is None
            else make_grid(op.deviations(val), spec.intersample).with_delays(delays),
        )
    methods, skipped = _plan_methods(spec, op, plan.signals, plan.grid)
    return replace(plan, operating_point=op, methods=tuple(methods), skipped=tuple(skipped))


def _able_only(
    methods: list[str], ability: str, value: bool, refusal: str, why: str
) -> tuple[list[str], list[str]]:
    """Drop the methods whose row does not have ``ability`` == ``value``, with a note each;
    when none is left, raise ``refusal`` (``{skipped}`` and ``{verb_s}`` filled in)."""
    skipped = names_where(methods, ability, not value)
    if skipped and len(skipped) == len(methods):
        raise SpecError(
            refusal.format(skipped=", ".join(skipped), verb_s="s" if len(skipped) == 1 else "")
        )
    notes = [f"{m}: skipped — {why}" for m in skipped]
    return [m for m in methods if m not in skipped], notes


def _offsets_only(methods: list[str], op: OperatingPoint) -> tuple[list[str], list[str]]:
    """Drop the methods that cannot estimate u0/y0 (``--u0/--y0 estimate``)."""
    which = " and ".join(n for n, f in (("u0", op.fit_u0), ("y0", op.fit_y0)) if f)
    return _able_only(
        methods, "estimates_offsets", True,
        f"--{which.split()[0]} estimate: {{skipped}} cannot estimate a rest level; use "
        f"{_listed('estimates_offsets', True, 'or')}, or give the level as a value or first",
        f"it cannot estimate {which} ({_listed('estimates_offsets')} can; give a value or "
        "first to run it)",
    )  # fmt: skip


def _listed(ability: str, value: bool = True, last: str = "and") -> str:
    """The methods of the table with ``ability`` == ``value``, as "a, b and c"."""
    from ..methods import METHOD_NAMES

    names = names_where(METHOD_NAMES, ability, value)
    return f"{', '.join(names[:-1])} {last} {names[-1]}" if len(names) > 1 else names[0]


def _uniform_only(methods: list[str]) -> tuple[list[str], list[str]]:
    """Drop the methods that need uniform sampling (the log is not uniform)."""
    return _able_only(
        methods, "needs_uniform", False,
        "{skipped} need uniform sampling (v̂ is filtered sample by sample); this log is "
        f"non-uniform: use {_listed('needs_uniform', False, 'or')}, or pass --resample DT",
        "it needs uniform sampling and this log is non-uniform "
        f"({_listed('needs_uniform', False)} fit it exactly; --resample DT would allow all "
        "methods)",
    )  # fmt: skip


def _multi_input_only(methods: list[str], k: int) -> tuple[list[str], list[str]]:
    """Drop the methods that fit one input only (the log has ``k``)."""
    return _able_only(
        methods, "multi_input", True,
        f"{{skipped}} fit{{verb_s}} a single input; this log has {k}: use "
        f"{_listed('multi_input', True, 'or')}",
        f"it fits a single input and this log has {k} ({_listed('multi_input', True)} fit "
        "several)",
    )  # fmt: skip


def _gap_warning(signals: Signals) -> str | None:
    """A log with gaps in time, fitted whole: its input is held across them, which is right
    only if the plant ran on with it (else ``--split-gaps``)."""
    from ..prefilter import GAP_FACTOR, gap_windows

    if signals.dt is not None:
        return None
    pieces = gap_windows(signals)
    if len(pieces) < 2:
        return None
    t = np.asarray(signals.t)
    d = np.diff(t)
    k = int(np.argmax(d))
    return (
        f"the log has {len(pieces) - 1} gap(s) in time (over {GAP_FACTOR} median intervals; "
        f"the longest {d[k]:.4g} s after t = {t[k]:.6g} s): u is held across them, right only "
        "if the plant ran on so; --split-gaps fits the pieces as experiments of one model"
    )


def _split(signals: Signals, spec: PipelineSpec) -> tuple[int, Validation | None]:
    """The estimation part's length and, with ``spec.validate``, the held-out fraction."""
    N = signals.n_samples
    if spec.validate is None:
        return N, None
    k = int(round(N * (1 - spec.validate)))
    if N - k < MIN_VALIDATION or k < MIN_VALIDATION:
        raise SpecError(
            f"--validate {spec.validate:g} leaves {k} estimation and {N - k} validation "
            f"samples; each part needs at least {MIN_VALIDATION}"
        )
    return k, Validation(
        kind="fraction",
        n_estimation=k,
        n_validation=N - k,
        fraction=spec.validate,
        t_start=float(signals.t[k]),
    )


def _validation_record(signals: Signals, validation: Signals) -> Validation:
    if validation.n_samples < MIN_VALIDATION:
        raise SpecError(
            f"validation data has {validation.n_samples} samples; it needs at least "
            f"{MIN_VALIDATION}"
        )
    return Validation(
        kind="data",
        n_estimation=signals.n_samples,
        n_validation=validation.n_samples,
        path=validation.source.path,
        sha256=validation.source.sha256,
        note="simulated from rest (x(0) = 0): the file's initial state is unknown",
    )
