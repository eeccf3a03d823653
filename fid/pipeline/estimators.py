"""Run each method of the plan and judge its model: estimate → stability → score → residuals."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, cast

import numpy as np

from ..errors import (
    CANDIDATE_ERRORS,
    FidError,
    IdentifiabilityError,
    SpecError,
    UnstableError,
    failure_reason,
)
from ..estimate import COND_WARN
from ..methods import FitInputs, MethodSettings, method
from ..types import Estimate, Filtered, Grid, MethodResult, RecursiveEstimate, Score
from .clock import StageClock
from .plan import RunPlan
from .score import Scorer
from .structure import StructureChoice

if TYPE_CHECKING:
    from ..spec import PipelineSpec

__all__ = ["MethodFits", "fit_methods", "with_grid_delays"]


@dataclass(frozen=True)
class MethodFits:
    """The outcome of every method of a run.

    Attributes
    ----------
    results : dict of str to MethodResult
        The methods that gave an estimate, in the order they ran.
    failures : dict of str to str
        The methods that failed, with why.
    warnings : tuple of str
        Per method, in order: its failure, its notes, poor excitation, instability, a missing
        residual test.
    """

    results: dict[str, MethodResult]
    failures: dict[str, str]
    warnings: tuple[str, ...]


def fit_methods(
    plan: RunPlan,
    filtered: Filtered | list[Filtered],
    choice: StructureChoice,
    spec: PipelineSpec,
    scorer: Scorer,
    clock: StageClock,
    made: dict[str, Estimate] | None = None,
) -> MethodFits:
    """Fit every planned method on the prefiltered data and score its model.

    Parameters
    ----------
    plan : RunPlan
        The methods, the grids and the validation data.
    filtered : Filtered, or a list holding it
        The prefiltered estimation part. Handed over in a list (the caller keeping no other
        reference), it is taken out and let go as soon as no method left reads it (its
        columns are ~80 B per sample).
    choice : StructureChoice
        The structure and what the searches left (a prior srivc fit, α free or not).
    spec : PipelineSpec
        The run's settings.
    scorer : Scorer
        Simulates and scores each stable model.
    clock : StageClock
        Progress and timings (stages ``<method>`` and ``simulate <method>``).
    made : dict of str to Estimate, optional
        Estimates already made on this prefiltering with the plan's x(0) and levels (see
        :attr:`FitInputs.made`); ``choice.prior`` joins them as srivc's.

    Returns
    -------
    MethodFits

    Raises
    ------
    IdentifiabilityError
        The only method requested fails, or every method fails.
    """
    results: dict[str, MethodResult] = {}
    failures: dict[str, str] = {}
    estimates: dict[str, Estimate] = {}
    warnings: list[str] = []
    op = plan.operating_point
    made = dict(made or {})
    if choice.prior is not None:  # the searches' (or the x(0) decision's) srivc fit
        made.setdefault("srivc", choice.prior)
    if choice.rescued is not None:  # oe's fit where srivc found no stable model
        made.setdefault("oe", choice.rescued)
    box = filtered if isinstance(filtered, list) else [filtered]
    del filtered
    settings = MethodSettings.of(spec)
    for i, name in enumerate(plan.methods):
        row = method(name)
        inputs = FitInputs(
            filtered=box[0] if box else cast(Filtered, None),  # None: no method left reads it
            grid=plan.estimation_grid,
            structure=choice.structure,
            settings=settings,
            ic=plan.ic and row.estimates_x0,
            earlier=dict(estimates),
            alpha_free=choice.alpha_free and row.refines_alpha,
            delay_free=choice.delay_free and row.refines_delay,
            fit_u0=op.u0_flags if row.estimates_offsets else False,
            fit_y0=op.fit_y0 and row.estimates_offsets,
            made=made,
        )
        try:
            with clock.stage(name):
                out = row.fit(inputs)
        except CANDIDATE_ERRORS as exc:  # this method fails; the others still run
            del inputs
            if isinstance(exc, SpecError) and not isinstance(exc, UnstableError):
                raise  # a setting that does not fit this log is the user's to mend
            if len(plan.methods) == 1:
                if isinstance(exc, IdentifiabilityError):
                    raise
                raise IdentifiabilityError(f"{name}: {failure_reason(exc)}") from exc
            failures[name] = failure_reason(exc)
            warnings.append(f"{name}: failed — {failures[name]}")
            continue
        # a trajectory keeps only what the reports read
        recursive = out.for_report() if isinstance(out, RecursiveEstimate) else None
        est = with_grid_delays(
            op.complete(out.final if isinstance(out, RecursiveEstimate) else out), inputs.grid
        )
        del out, inputs
        estimates[name] = est
        if box and not _reads_filtered(plan.methods[i + 1 :], estimates):
            box.clear()  # no method left reads it (a list handed over: its last reference)
        warnings.extend(w if w.startswith(name) else f"{name}: {w}" for w in est.notes)
        if row.regression_cond and est.cond >= COND_WARN:
            warnings.append(
                f"{name}: the input barely excites the model (condition number "
                f"{est.cond:.2g} ≥ {COND_WARN:.0e}); the estimates are poorly determined — "
                "see their standard errors, or use a richer input"
            )
        with clock.stage(f"simulate {name}"):
            result, notes = judge(est, recursive, plan, scorer)
        results[name] = result
        warnings.extend(notes)
    if not results:
        raise IdentifiabilityError(
            "every method failed: " + "; ".join(f"{k}: {v}" for k, v in failures.items())
        )
    return MethodFits(results, failures, tuple(warnings))


def with_grid_delays(est: Estimate, grid: Grid) -> Estimate:
    """``est`` with the dead times it was fitted with, unless it estimated them.

    Parameters
    ----------
    est : Estimate
        A fit on ``grid`` (the regressions fit the grid's τ_i but do not record them).
    grid : Grid
        The grid it was fitted on, with the known dead times.

    Returns
    -------
    Estimate
        ``est`` with every input's dead time the grid's (when they were not estimated).
    """
    if "delay" not in est.theta_names and est.delays != grid.delays:
        est = replace(est, delays=grid.delays)
    return est


def _reads_filtered(rest, done: dict[str, Estimate]) -> bool:
    """Whether any of the methods ``rest`` reads the prefiltered regression, itself or through
    a start not yet in ``done`` (which it would fit first) — anywhere down its chain of starts,
    not only its first: oe, when srivc's start leads nowhere stable, starts again from ls."""
    for name in rest:
        row = method(name)
        while True:
            if row.reads_filtered and row.name not in done:
                return True
            if row.starts_from is None:
                break
            row = method(row.starts_from)
    return False


def judge(
    est: Estimate, recursive: RecursiveEstimate | None, plan: RunPlan, scorer: Scorer
) -> tuple[MethodResult, list[str]]:
    """The :class:`MethodResult` of one estimate: stability, score, residual test.

    Parameters
    ----------
    est : Estimate
        The estimate.
    recursive : RecursiveEstimate or None
        Its trajectory, for a recursive method.
    plan : RunPlan
        The run's data.
    scorer : Scorer
        Simulates the model.

    Returns
    -------
    MethodResult, list of str
        The result and its warnings.
    """
    margin = est.tf().stability_margin()
    if not margin > 0:
        note = (
            f"{est.method}: the estimated model is unstable (Matignon margin {margin:.3g} rad); "
            "it is not simulated"
        )
        return MethodResult(est, None, None, None, float(margin), recursive=recursive), [note]
    try:
        sc = scorer(est)
    except CANDIDATE_ERRORS as exc:  # e.g. a simulation that overflows on a barely stable model
        note = f"{est.method}: the estimated model could not be simulated ({failure_reason(exc)})"
        return MethodResult(est, None, None, None, float(margin), recursive=recursive), [note]
    test, notes = _residual_test(est, sc, plan)
    return (
        MethodResult(
            est,
            sc.y_hat,
            sc.fit_percent,
            float(np.sqrt(sc.sigma2)),
            float(margin),
            sc.validation_fit_percent,
            test,
            recursive,
            sc.contributions,
        ),
        notes,
    )


def _residual_test(est: Estimate, sc: Score, plan: RunPlan):
    """The residual test on the held-out data when there is some, else on the estimation data."""
    from ..validation import residual_test

    y, u, k = np.asarray(plan.signals.y), np.asarray(plan.signals.u), plan.n_estimation
    more = plan.signals.inputs[1:]  # several inputs: the first one is the test's u
    if sc.y_hat_validation is not None and plan.validation_signals is not None:
        v = plan.validation_signals
        e, uu = np.asarray(v.y) - sc.y_hat_validation, np.asarray(v.u)
        more = v.inputs[1:]
    elif plan.held_out:
        e, uu = y[k:] - sc.y_hat[k:], u[k:]
        more = tuple(np.asarray(x)[k:] for x in more)
    else:
        e, uu = y - sc.y_hat, u
    # one input: "u"; several: the first one's name (the test's u is the first input)
    name = plan.signals.input_names[0] if plan.signals.n_inputs > 1 else "u"
    label = None
    if est.noise is not None and est.covariance.startswith("noise model"):
        from ..estimate import whiten  # a noise model's innovations are what must be white

        e, label = whiten(est.noise, np.asarray(e, dtype=float)), est.noise.label
    ref = plan.signals.reference is not None
    try:
        test = residual_test(e, uu, input_name=name, noise=label, reference=ref)
    except FidError as exc:
        return None, [f"{est.method}: no residual test — {exc}"]
    notes = []
    for name, ui in zip(plan.signals.input_names[1:], more, strict=False):
        try:
            other = residual_test(e, np.asarray(ui))
        except FidError:
            continue
        if not other.independent:  # the model misses what this input drives
            notes.append(
                f"{est.method}: the residuals correlate with input {name!r} "
                f"({other.cross_outside} of {other.cross.size} lags outside the bounds): its "
                "numerator may need another m, or the inputs another n"
            )
    return test, notes
