"""``fid fit LOG LOG …``: one model from several logs (or windows of one), as named steps.

1. Each log alone: :func:`~fid.pipeline.fit.fit_with_plan` with the run's settings — its own
   searches (α, order, dead time), its x(0) decision, its rest levels and its fits, which the
   record keeps as what that log says by itself;
2. the common structure: given, or (``--n auto``) the order search on the joint cost, each
   structure fitted jointly from the most informative log's fit of it and scored by the
   joint BIC; ``--alpha auto``: α refined with the model on the joint cost;
3. the joint fit (:func:`fid.estimate.joint_output_error`): one G for every log, each log
   with its own grid, rest levels, x(0) or held past input (``--past``), dead times and noise
   level;
4. each log's reading of its start (at rest with its levels estimated, or moving with x(0) or
   a held past) decided again on the joint BIC, θ pinned by every log (:func:`_joint_starts`);
5. each log's view of the common model: simulated on it, scored, its residuals tested — the
   ``joint`` result of that log's record, beside its own fits.

Every log's dead times are those its own run settled, and its levels and start those its run
read unless the joint BIC reads them otherwise; what the joint fit shares is G alone.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import CANDIDATE_ERRORS, FidError, IdentifiabilityError, SpecError, failure_reason
from ..methods import METHOD_NAMES, names_where
from ..record import InitialStateRecord, OperatingPointRecord
from ..record._convert import from_json
from ..search_results import OrderSearch
from ..types import Estimate, MethodResult, ModelStructure, Score, Signals
from .clock import Progress, StageClock
from .estimators import _residual_test
from .fit import fit_with_plan
from .frequency import frequency_step
from .plan import RunPlan
from .record import RunRecord

if TYPE_CHECKING:
    from ..estimate import JointEstimate
    from ..spec import PipelineSpec

__all__ = [
    "JOINT",
    "JOINT_ORDER_RULE",
    "JointRunRecord",
    "experiments",
    "fit_all",
    "fit_joint",
    "is_joint",
    "log_estimate",
    "log_labels",
    "unique_labels",
]

#: the method name of the common model in a joint run's records and columns
JOINT = "joint"
#: what a joint fit of one candidate (a structure, a reading of a log's start) may fail with
_FAILURES: tuple[type[BaseException], ...] = (*CANDIDATE_ERRORS, ValueError)
#: how the joint order search chooses
JOINT_ORDER_RULE = (
    "joint BIC: Σ_k N_k·ln σ̂_k² + p·ln N over every log (p counting each log's own levels, "
    "x(0) and past), each structure fitted jointly from its most informative log's srivc fit"
)


@dataclass(frozen=True)
class JointRunRecord:
    """Everything a joint ``fid fit`` of several logs produced, for the report writers.

    Attributes
    ----------
    spec : PipelineSpec
        The settings (the same for every log).
    logs : tuple of RunRecord
        Each log's record: its own run (its searches and fits, as ``fid fit LOG`` alone gives
        them) with the common model's result on it as ``results["joint"]``, selected.
    labels : tuple of str
        Each log's name in the reports (its file's stem, with its window).
    joint : JointEstimate
        The joint fit: the common θ, each log's own parameters, the stacked covariance.
    structure : ModelStructure
        α, n, m of the common model.
    alpha_mode : str
        ``given`` or ``auto`` (α refined on the joint cost).
    start_log : int
        The log (0-based) whose fit started the joint one.
    order_search : OrderSearch or None
        The order search on the joint cost (``--n auto``).
    warnings : tuple of str
        The joint fit's own warnings (each log's are in its record).
    timings : dict of str to float
        Seconds: each log alone (``log K``) and the joint fit.
    fit_percent : float
        The common model's fit % over every log together (:func:`fit_all`).
    """

    spec: PipelineSpec
    logs: tuple[RunRecord, ...]
    labels: tuple[str, ...]
    joint: JointEstimate
    structure: ModelStructure
    alpha_mode: str
    start_log: int
    order_search: OrderSearch | None
    warnings: tuple[str, ...]
    timings: dict[str, float]
    fit_percent: float = math.nan

    @property
    def selected(self) -> str:
        """The selected method: the common model."""
        return JOINT

    @property
    def n_samples(self) -> int:
        """The samples of every log together."""
        return sum(r.signals.n_samples for r in self.logs)


def log_labels(signals: Sequence[Signals]) -> tuple[str, ...]:
    """Each log's name: its file's stem (with its window, when it is one), made unique by its
    position where two logs share one (:func:`unique_labels`).

    Parameters
    ----------
    signals : sequence of Signals
        The logs.

    Returns
    -------
    tuple of str
    """
    return unique_labels(
        [
            (
                s.source.path if s.source is not None else "",
                s.source.selection.get("window") if s.source is not None else None,
            )
            for s in signals
        ]  # fmt: skip
    )


def unique_labels(logs: Sequence[tuple[str, Sequence[float] | None]]) -> tuple[str, ...]:
    """The names of logs given as (path, window or None): the path's stem, ``[START:END]``
    after it for a window, prefixed ``K:`` (from 1) when two would be the same.

    Parameters
    ----------
    logs : sequence of (str, sequence of float or None)
        Each log's path and window.

    Returns
    -------
    tuple of str
    """
    from pathlib import PurePath

    names = []
    for path, win in logs:
        stem = PurePath(path).stem if path else "log"
        names.append(f"{stem}[{win[0]:g}:{win[1]:g}]" if win else stem)
    if len(set(names)) < len(names):
        names = [f"{k + 1}:{v}" for k, v in enumerate(names)]
    return tuple(names)


def fit_joint(
    signals: Sequence[Signals],
    spec: PipelineSpec,
    *,
    progress: Progress | None = None,
) -> JointRunRecord:
    """One model from several logs (``fid fit LOG LOG …`` without the writing).

    Parameters
    ----------
    signals : sequence of Signals
        The logs (or windows of one), each with the run's inputs and output.
    spec : PipelineSpec
        The settings, the same for every log. ``validate`` and ``validate_data`` are refused
        (``fid predict RUN LOG`` validates the common model on a held-out log).
    progress : callable, optional
        ``progress(stage, done, total)``; each log's stages are prefixed ``log K:``.

    Returns
    -------
    JointRunRecord

    Raises
    ------
    SpecError
        Validation settings, logs with different numbers of inputs, ``past`` with several
        inputs.
    IdentifiabilityError
        A log cannot be fitted at all (its one-line reason, naming the log), no log gives a
        stable start, or the joint fit fails.
    """
    from ..estimate import joint_output_error

    signals = tuple(signals)
    K = len(signals)
    if K == 0:
        raise SpecError("a joint fit needs at least one log")
    labels = log_labels(signals)
    if spec.validate is not None or spec.validate_data is not None:
        raise SpecError(
            "--validate and --validate-data do not apply to a joint fit of several logs: "
            "validate the common model on a held-out log with fid predict RUN LOG"
        )
    _check_logs(signals, labels, spec)
    timings: dict[str, float] = {}
    records, plans = _each_alone(signals, spec, labels, timings, progress)
    t = time.perf_counter()
    if progress is not None:
        progress("joint fit", 0, 1)
    warnings: list[str] = []
    if spec.noise != "white":
        warnings.append(
            f"--noise {spec.noise} applies to each log's own srivc and oe; the joint fit is "
            "output error with each log's noise level its own (its standard errors are the "
            "coloured-noise ones where a log's residuals are not white)"
        )
    kw = _nuisance(plans, spec)  # (re-plans a log given a held past with u0 estimated)
    grids = [p.estimation_grid for p in plans]
    alpha_free = bool(kw["alpha_free"])
    order_search = None
    if spec.n == "auto" or spec.m == "auto":
        order_search, joint, start = _joint_order_search(records, grids, kw, joint_output_error)
    else:
        ms = spec.m_per_input(signals[0].n_inputs)
        starts = _starts(records, int(spec.n), ms)
        if not starts:
            raise IdentifiabilityError(
                f"no log gave a stable model with n = {spec.n}, m = {spec.m} to start the joint "
                "fit from: see each log's fit (fid fit LOG)"
            )
        joint, start = _fit_from(starts, grids, kw, joint_output_error)
    joint, kw, readings = _joint_starts(plans, spec, kw, joint, joint_output_error)
    structure = joint.estimate.structure
    logs = tuple(
        _with_joint(rec, plan, joint, k, structure, K, labels, readings.get(k))
        for k, (rec, plan) in enumerate(zip(records, plans, strict=True))
    )
    warnings.extend(joint.estimate.notes)
    timings["joint"] = round(time.perf_counter() - t, 4)
    if progress is not None:
        progress("joint fit", 1, 1)
    return JointRunRecord(
        spec=spec,
        logs=logs,
        labels=labels,
        joint=joint,
        structure=structure,
        alpha_mode="auto" if alpha_free else "given",
        start_log=start,
        order_search=order_search,
        warnings=tuple(warnings),
        timings=timings,
        fit_percent=fit_all([p.estimation_grid for p in plans], joint),
    )


def _check_logs(signals, labels, spec: PipelineSpec) -> None:
    """SpecError for logs a joint fit cannot take together."""
    if len({s.n_inputs for s in signals}) > 1:
        shown = ", ".join(f"{lab}: {s.n_inputs}" for lab, s in zip(labels, signals, strict=True))
        raise SpecError(
            f"the logs of a joint fit must have the same inputs; inputs per log: {shown}"
        )
    if _past_setting(spec) is not None and signals[0].n_inputs > 1:
        raise SpecError("--past applies to one-input models; these logs have "
                        f"{signals[0].n_inputs} inputs")  # fmt: skip


def _each_alone(signals, spec, labels, timings, progress):
    """Each log's own run and the plan it ran on (its error, naming it, when it cannot)."""
    K = len(signals)
    records, plans = [], []
    for k, s in enumerate(signals):
        t = time.perf_counter()
        relay = None
        if progress is not None:

            def relay(stage, done, total, k=k):
                progress(f"log {k + 1}/{K}: {stage}", done, total)

        try:
            rec, plan = fit_with_plan(s, spec, progress=relay)
        except FidError as exc:
            raise type(exc)(f"log {k + 1} ({labels[k]}): {exc}") from None
        records.append(rec)
        plans.append(plan)
        timings[f"log {k + 1}"] = round(time.perf_counter() - t, 4)
    return records, plans


def _nuisance(plans: list[RunPlan], spec: PipelineSpec) -> dict:
    """What each log fits of its own in the joint fit, as its own run settled it: x(0) (or,
    with ``--past``, a held past input where its run estimated x(0)), its rest levels.

    A log given a held past has the plant at rest at u0 before it: where ``--u0 auto`` found
    no rest at the log's start and read u0 as the input's mean (a centring, not a rest), that
    log is planned again with u0 estimated — the level the plant rested at before the past is
    unknown, and a fractional plant still remembers it at t0 (``plans`` is updated in
    place)."""
    K = len(plans)
    ics = [p.ic and bool(names_where(p.methods, "estimates_x0")) for p in plans]
    pasts: list[float | str | None] = [None] * K
    past = _past_setting(spec)
    if past is not None:  # a held past input instead of x(0) where the log does not start at rest
        pasts = [past if ic else None for ic in ics]
        ics = [False] * K
        for k, p in enumerate(plans):
            op = p.operating_point
            if pasts[k] is not None and dict(op.auto).get("u0") == "mean":
                y0 = "estimate" if op.fit_y0 else spec.y0
                plans[k] = _replan(p, spec, u0="estimate", y0=y0, ic="off")
    return dict(
        ic=ics,
        y0=[p.operating_point.fit_y0 for p in plans],
        u0=[p.operating_point.u0_flags for p in plans],
        past=pasts,
        alpha_free=spec.alpha == "auto",
    )


def experiments(signals: Signals | Sequence[Signals], spec: PipelineSpec) -> tuple[Signals, ...]:
    """The experiments a run fits: each log, or its windows (``--window``), or its pieces
    between gaps (``--split-gaps``), in order.

    Parameters
    ----------
    signals : Signals or sequence of Signals
        The logs.
    spec : PipelineSpec
        ``window`` and ``split_gaps``.

    Returns
    -------
    tuple of Signals

    Raises
    ------
    SpecError
        Both ``window`` and ``split_gaps``.
    DataError
        A window holds fewer than two samples of a log.
    """
    from ..prefilter import gap_windows

    logs = (signals,) if isinstance(signals, Signals) else tuple(signals)
    if spec.window and spec.split_gaps:
        raise SpecError("give --window or --split-gaps, not both")
    out: list[Signals] = []
    for s in logs:
        if spec.window:
            out += [s.window(a, b) for a, b in spec.window]
        elif spec.split_gaps:
            pieces = gap_windows(s)
            out += [s] if len(pieces) == 1 else [s.window(a, b) for a, b in pieces]
        else:
            out.append(s)
    return tuple(out)


def is_joint(parts: Sequence[Signals], spec: PipelineSpec) -> bool:
    """Whether ``parts`` (from :func:`experiments`) are fitted jointly: several of them, or
    one with ``--past`` (a held past input is the joint fit's).

    Parameters
    ----------
    parts : sequence of Signals
        The experiments.
    spec : PipelineSpec
        ``past``.

    Returns
    -------
    bool
    """
    return len(parts) > 1 or _past_setting(spec) is not None


def _past_setting(spec: PipelineSpec) -> float | str | None:
    """``--past``: None (none), "auto" or the length in seconds (fid.settings converted it)."""
    return None if spec.past == "none" else spec.past


def _replan(plan: RunPlan, spec: PipelineSpec, **settings) -> RunPlan:
    """``plan``'s log planned again with other level and x(0) settings, its dead times kept
    (estimated by its own run)."""
    from .plan import plan_run

    return plan_run(plan.signals, replace(spec, **settings)).with_delay(plan.estimation_grid.delays)


def _relative_spread(e: Estimate) -> float:
    """How poorly a start determines its model: the median of std/|value| over a and b."""
    v = np.concatenate([e.a, e.b_all])
    s = np.sqrt(np.maximum(np.diag(e.cov_ab if e.n_inputs == 1 else e.cov)[: v.size], 0.0))
    r = s / np.maximum(np.abs(v), 1e-300)
    return float(np.median(r)) if np.all(np.isfinite(r)) else math.inf


def _starts(records, n: int, ms: tuple[int, ...], key=None) -> list[tuple[float, int, Estimate]]:
    """The stable fits with n and ms among the logs' own (the order search's srivc fit of that
    structure with ``key``), best determined first: (spread, log, estimate)."""
    out = []
    for k, rec in enumerate(records):
        cands = []
        if key is not None and rec.order_search is not None:
            e = rec.order_search.estimates.get(key)
            if e is not None:
                cands.append(e)
        for name in (*reversed(METHOD_NAMES), rec.selected):  # the most refined first
            r = rec.results.get(name) if name else None
            if r is not None and r.fit_percent is not None:
                cands.append(r.estimate)
        for e in cands:
            if e.structure.n == n and tuple(e.structure.ms) == tuple(ms):
                if e.tf().stability_margin() > 0:
                    out.append((_relative_spread(e), k, e))
                    break
    return sorted(out, key=lambda t: (t[0], t[1]))


def _fit_from(starts, grids, kw, joint_output_error):
    """The joint fit from the best start that gives one (the next one when it fails)."""
    errors = []
    for _, k, e in starts:
        st = ModelStructure(e.structure.alpha, e.structure.n, ms=e.structure.ms)
        try:
            return joint_output_error(grids, st, e.a, e.b_all, **kw), k
        except CANDIDATE_ERRORS as exc:
            errors.append(f"from log {k + 1}: {failure_reason(exc)}")
        except ValueError as exc:  # e.g. a held past shorter than a grid step of a log
            errors.append(f"from log {k + 1}: {exc}")
    raise IdentifiabilityError("the joint fit failed " + "; ".join(errors))


def _joint_order_search(records, grids, kw, joint_output_error):
    """Every structure the logs' own order searches tried, fitted jointly; the least joint BIC
    chosen. Returns (OrderSearch, the chosen joint fit, its start log)."""
    keys: list[tuple[int, int]] = []
    for rec in records:
        if rec.order_search is not None:
            keys += [k for k in rec.order_search.estimates if k not in keys]
        elif rec.selected is not None:  # a log whose own search failed: its fit's structure
            st = rec.results[rec.selected].estimate.structure
            if (st.n, st.m) not in keys:
                keys.append((st.n, st.m))
    N = sum(g.n_samples for g in grids)
    rows: list[dict[str, Any]] = []
    fits: dict[tuple[int, int], tuple[JointEstimate, int]] = {}
    bics: dict[tuple[int, int], float] = {}
    for n, m in sorted(keys):
        starts = _starts(records, n, (m,) * grids[0].n_inputs, key=(n, m))
        row: dict[str, Any] = {"n": n, "m": m, "alpha": None, "p": None, "fit_percent": None,
               "validation_fit_percent": None, "aic": None, "bic": None, "note": ""}  # fmt: skip
        if not starts:
            row["note"] = "no log gave a stable start"
            rows.append(row)
            continue
        try:
            joint, k = _fit_from(starts, grids, kw, joint_output_error)
        except IdentifiabilityError as exc:
            row["note"] = failure_reason(exc)
            rows.append(row)
            continue
        p, ll = len(joint.names), _log_likelihood(joint)
        row.update(alpha=joint.estimate.structure.alpha, p=p, fit_percent=fit_all(grids, joint),
                   aic=ll + 2 * p, bic=ll + p * math.log(N))  # fmt: skip
        rows.append(row)
        fits[(n, m)], bics[(n, m)] = (joint, k), row["bic"]
    if not fits:
        raise IdentifiabilityError(
            "the joint order search found no structure: "
            + "; ".join(f"n={r['n']}, m={r['m']}: {r['note']}" for r in rows)
        )
    chosen = min(bics, key=lambda key: bics[key])
    search = OrderSearch(
        rows=tuple(rows),
        chosen=chosen,
        alpha=fits[chosen][0].estimate.structure.alpha,
        alpha_searches={},
        estimates={key: f[0].estimate for key, f in fits.items()},
        rule=JOINT_ORDER_RULE,
    )
    return search, *fits[chosen]


def _log_likelihood(joint: JointEstimate) -> float:
    """Σ_k N_k·ln σ̂_k²: −2 ln L of the joint fit up to a constant, one variance per log."""
    return sum(part.residuals.size * math.log(max(float(np.mean(part.residuals**2)), 1e-300))
               for part in joint.logs)  # fmt: skip


def _joint_bic(joint: JointEstimate) -> float:
    """Σ_k N_k·ln σ̂_k² + p·ln N: the joint fit's BIC, p counting every log's own parameters."""
    N = sum(part.residuals.size for part in joint.logs)
    return _log_likelihood(joint) + len(joint.names) * math.log(N)


def _joint_starts(plans: list[RunPlan], spec: PipelineSpec, kw: dict, joint, joint_output_error):
    """Each log's reading of its start, decided again on the joint cost.

    A log's own run chose how it starts — at rest (its levels read off a steady window, or
    estimated), or moving (x(0), with u0 read as the input's mean) — by its own BIC, with its
    own θ̂. The readings are often within a few units of each other (a multisine from rest at
    0 starts away from 0, so no rest window is seen; a slow fractional tail looks steady over a
    short window), and the wrong one biases the common model: a fractional plant's memory of a
    wrong level is not an x(0). With θ pinned by every log the joint BIC tells them apart. For
    each log in turn (the others as they are, a searched past at the length found) the other
    readings are fitted jointly — at rest with u0 and y0 estimated; moving, with x(0) and y0
    estimated, or with ``--past`` a held past input with u0 and y0 estimated — and the one with
    the lowest joint BIC is kept. Only where ``--u0``, ``--y0`` and ``--ic`` are ``auto`` (a
    given reading is the user's), for one-input logs. ``plans`` is updated in place.

    Returns
    -------
    JointEstimate, dict, dict of int to str
        The joint fit, its settings, and per log whose reading changed what was decided.
    """
    if not (spec.u0 == "auto" and spec.y0 in ("auto", "estimate") and spec.ic == "auto"):
        return joint, kw, {}
    if plans[0].signals.n_inputs > 1:  # one input's level: the general reading is its run's
        return joint, kw, {}
    grids = [p.estimation_grid for p in plans]
    best = _joint_bic(joint)
    readings: dict[int, str] = {}
    for k in range(len(plans)):
        fixed = [part.past for part in joint.logs]  # a searched past at the length found
        now = (kw["ic"][k], kw["past"][k] is not None, kw["u0"][k], kw["y0"][k])
        for label, plan, ic, past in _readings(plans[k], spec):
            op = plan.operating_point
            if (ic, past is not None, op.u0_flags, op.fit_y0) == now:
                continue
            trial_kw = dict(kw)
            for key, v in (("ic", ic), ("past", past), ("y0", op.fit_y0), ("u0", op.u0_flags)):
                base = fixed if key == "past" else kw[key]
                trial_kw[key] = [*base[:k], v, *base[k + 1 :]]
            trial_grids = [*grids[:k], plan.estimation_grid, *grids[k + 1 :]]
            e = joint.estimate
            try:
                trial = joint_output_error(trial_grids, e.structure, e.a, e.b_all, **trial_kw)
            except _FAILURES:
                continue
            bic = _joint_bic(trial)
            if bic < best:
                readings[k] = f"{label}: the joint BIC {bic:.1f} against {best:.1f}"
                best, joint, kw, grids, plans[k] = bic, trial, trial_kw, trial_grids, plan
                now = (ic, past is not None, op.u0_flags, op.fit_y0)
    return joint, kw, readings


def _readings(plan: RunPlan, spec: PipelineSpec):
    """The readings of a log's start a joint fit may try: (label, plan, ic, past)."""
    past = _past_setting(spec)
    out: list[tuple[str, RunPlan, bool, float | str | None]] = []
    try:
        rest: RunPlan | None = _replan(plan, spec, u0="estimate", y0="estimate", ic="off")
    except FidError:
        rest = None
    if rest is not None:
        out.append(("at rest, u0 and y0 estimated", rest, False, None))
        if past is not None:
            out.append(("a held past input, u0 and y0 estimated", rest, False, past))
    if past is None:
        try:
            moving: RunPlan | None = _replan(plan, spec, y0="estimate", ic="on")
        except FidError:
            moving = None
        if moving is not None:
            out.append(("moving: x(0) and y0 estimated", moving, True, None))
    return out


def fit_all(grids, joint: JointEstimate) -> float:
    """The fit % of every log together, 100·(1 − ‖r‖/‖y − ȳ_k‖), each log about its own mean
    (fit.json's top ``metrics.fit_percent``).

    Parameters
    ----------
    grids : sequence of Grid
        The logs' estimation grids (their y less the known levels: the same deviations).
    joint : JointEstimate
        The joint fit.

    Returns
    -------
    float
    """
    r2 = sum(float(part.residuals @ part.residuals) for part in joint.logs)
    d2 = sum(float(np.sum((g.y_samples - np.mean(g.y_samples)) ** 2)) for g in grids)
    return 100.0 * (1.0 - math.sqrt(r2 / d2)) if d2 > 0 else math.nan


def log_estimate(joint: JointEstimate, k: int, grid, op) -> Estimate:
    """Log k's view of the common model: the shared θ with its own x(0) and levels, their
    joint covariance, its residuals and dead times (the held past's level is the record's
    ``initial_state``, not a parameter of the estimate).

    Parameters
    ----------
    joint : JointEstimate
        The joint fit.
    k : int
        The log, from 0.
    grid : Grid
        Its estimation grid (its dead times).
    op : OperatingPoint
        Its rest levels (the known ones completed).

    Returns
    -------
    Estimate
    """
    from ..estimate._common import model_estimate

    e, part = joint.estimate, joint.logs[k]
    st = e.structure
    suffix = f"@{k + 1}"
    shared = [i for i, v in enumerate(joint.names) if "@" not in v and v != "alpha"]
    own = [i for i, v in enumerate(joint.names) if v.endswith(suffix) and not v.startswith("past@")]
    alpha = [i for i, v in enumerate(joint.names) if v == "alpha"]
    idx = shared + own + alpha
    names = [joint.names[i].removesuffix(suffix) for i in idx]
    r = part.residuals
    sigma2 = float(r @ r / max(r.size - len(idx), 1))
    notes = tuple(f"joint: {v}" for v in e.notes)
    est = model_estimate(
        JOINT, st, joint.theta[idx], names, joint.cov[np.ix_(idx, idx)], sigma2, r, e.cond,
        ic=part.x0 is not None, n_iter=e.n_iter, converged=e.converged, notes=notes,
        delays=grid.delays, covariance="white" if part.covariance == "white" else "coloured",
    )  # fmt: skip
    return op.complete(est)


def _with_joint(
    rec: RunRecord, plan: RunPlan, joint, k: int, st, K: int, labels, reading: str | None = None
) -> RunRecord:
    """Log k's record with the common model's result on it (``joint``), selected;
    ``reading``: how the joint fit read its start where it differs from its own run's."""
    from ..validation import fit_percent

    part = joint.logs[k]
    est = log_estimate(joint, k, plan.estimation_grid, plan.operating_point)
    y = np.asarray(plan.signals.y, dtype=float)
    y_hat = y - part.residuals  # the joint fit's own output: exact, with the held past in it
    margin = float(est.tf().stability_margin())
    sc = Score(fit_percent(y, y_hat), None, float(np.mean(part.residuals**2)), y_hat, None, ())
    test, notes = _residual_test(est, sc, plan)
    u = np.asarray(plan.signals.u, dtype=float)
    for name, std, x in (("y0", est.std_y0, y), ("u0", est.std_u0, u)):
        span = float(np.ptp(x)) if x.size else 0.0
        if std is not None and span > 0 and std > span:  # a level x(0) trades with
            notes.append(
                f"joint: this log's {name} is not determined (± {std:.3g}; the log's "
                f"{name[0]} spans {span:.3g}): its level and x(0) trade off (a slow, "
                "near-integrating model); predict a new log with fid predict --ic"
            )
    res = MethodResult(est, y_hat, sc.fit_percent, float(np.sqrt(sc.sigma2)), margin, None, test)
    initial = rec.initial_state
    if part.past is not None:  # the held past instead of x(0): the record says which
        doc = {
            "mode": "past",
            "estimated": False,
            "rule": "--past: the input before t0 held at a constant, estimated with the model",
            "note": f"a held past input of {part.past:.4g} s before t0 at level "
            f"{part.past_level:.6g} ± {part.std_past_level:.2g} (relative to the rest level)",
            "past_s": part.past,
            "past_level": part.past_level,
            "std_past_level": part.std_past_level,
        }
        initial = from_json(InitialStateRecord, doc)
    elif reading is not None:
        x0 = part.x0 is not None
        doc = {
            "mode": "auto",
            "estimated": x0,
            "rule": "the joint BIC (each log's reading of its start decided again jointly)",
            "note": f"x(0) {'estimated' if x0 else 'not estimated'} — {reading}",
        }
        initial = from_json(InitialStateRecord, doc)
    results = {JOINT: res, **rec.results}
    freq = rec.frequency
    try:  # the Bode plot's bands: the common model's beside the log's own
        freq = frequency_step(plan, results, StageClock(1))
    except CANDIDATE_ERRORS:
        pass
    reason = (
        f"the common model of {K} logs (joint output error, each log's levels, start and noise "
        f"its own); this log's own fits are listed beside it"
    )
    op = from_json(OperatingPointRecord, plan.operating_point.to_dict())  # what the joint used
    return replace(
        rec,
        structure=st,
        operating_point=op,
        results=results,
        selected=JOINT,
        frequency=freq,
        selection_rule="joint",
        selection_reason=reason,
        warnings=rec.warnings + tuple(notes),
        initial_state=initial,
    )
