"""One model from several logs: the joint output-error fit (issue 23's kernel; no I/O).

K logs of one plant, each on its own grid (its own dt, uniform or not), each with what belongs
to it alone — its rest levels y0_k (and u0_k), its initial pseudo-state x0_k (a log that does
not start at rest), its dead times — share G = N(s^α)/D(s^α):

    min over (a, b, (α), ν_1 … ν_K) of  Σ_k ‖y_k − ŷ_k(a, b, α, ν_k)‖²,

ν_k the k-th log's nuisance parameters. Each log's ŷ_k and ∂ŷ_k/∂θ_k are its own
:class:`~fid.estimate._output_error.OutputErrorModel`'s (exact simulation, exact sensitivities);
the joint Jacobian is block-structured: the shared columns (a, b, α) of every log stacked, each
log's nuisance columns in its own block. Each log's noise level is its own: its residuals are
weighted by 1/σ̂_k (re-estimated until the weights settle, the Gaussian likelihood with one
variance per log). The covariance is the Gauss–Newton one of the weighted problem, or — where a
log's residuals are not white — the sandwich Σ_k J_kᵀ Cov(v_k) J_k over each log's own AR model
(the logs' noises independent).

A log whose record starts while the plant moves carries its past in x0_k only as far as the
commensurate state allows; a fractional system's memory reaches back further (issue 23, item 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import IdentifiabilityError
from ..types import Estimate, Grid, ModelStructure
from ._common import model_estimate
from ._noise import _adjoint, colour_of
from ._output_error import ALPHA_MIN, OE_MAX_NFEV, OutputErrorModel, equilibrated_inverse

__all__ = ["JointEstimate", "LogPart", "joint_output_error"]


@dataclass(frozen=True)
class LogPart:
    """One log's own parameters in a joint fit, with their standard errors (None: not fitted).

    Attributes
    ----------
    x0, std_x0 : ndarray or None
        Its initial pseudo-state (observable canonical form).
    y0, std_y0 : float or None
        Its output rest level.
    u0s, std_u0s : tuple of (float or None)
        Every input's rest level (None where not estimated).
    residuals : ndarray
        y_k − ŷ_k at its samples.
    covariance : str
        ``white`` or ``coloured AR(p)``: what its residuals looked like.
    past, past_level, std_past_level : float or None
        The length T (s) of the held past input before t0, and its estimated level (relative
        to the rest level) with its standard error; None without ``past``.
    """

    x0: np.ndarray | None
    std_x0: np.ndarray | None
    y0: float | None
    std_y0: float | None
    u0s: tuple[float | None, ...]
    std_u0s: tuple[float | None, ...]
    residuals: np.ndarray
    covariance: str
    past: float | None = None
    past_level: float | None = None
    std_past_level: float | None = None


class _PastPulse:
    """The response at a log's samples to a unit input held over [−T, 0) before its t0, the
    plant at rest before: S(t + T) − S(t), S the step response (exact, on the log's grid
    extended back by T), and its sensitivities to a, b (and α)."""

    def __init__(self, grid: Grid, structure: ModelStructure, T: float):
        from ..types import Grid as G

        if grid.n_inputs != 1 and structure.n_inputs != 1:
            raise ValueError("past applies to a one-input model")
        M = int(round(T / grid.dt))
        if M < 1:
            raise ValueError(f"past must be at least one grid step ({grid.dt:g} s), got {T:g}")
        self.M, self.grid, self.structure = M, grid, structure
        pulse = np.concatenate([np.ones(M), np.zeros(grid.n_grid)])
        self._ext = G(grid.dt, (pulse,), np.zeros(pulse.size), grid.intersamples,
                      delays=grid.delays)  # fmt: skip
        self._free = OutputErrorModel(self._ext, structure, ic=False, alpha_free=True)
        self._at: tuple[float, OutputErrorModel] | None = None  # the model at a fixed α

    def _fixed(self, alpha: float) -> OutputErrorModel:
        if self._at is None or self._at[0] != alpha:
            st = self.structure.with_alpha(alpha)
            self._at = (alpha, OutputErrorModel(self._ext, st, ic=False, alpha_free=False))
        return self._at[1]

    def response(self, ab, alpha: float) -> np.ndarray:
        return self.grid.at_samples(self._fixed(alpha).output(np.asarray(ab))[self.M :])

    def jacobian(self, ab, alpha: float, alpha_free: bool):
        if alpha_free:
            y, J = self._free.jacobian(np.concatenate([ab, [alpha]]))
        else:
            y, J = self._fixed(alpha).jacobian(np.asarray(ab))
        return self.grid.at_samples(y[self.M :]), self.grid.at_samples(J[self.M :])


@dataclass(frozen=True)
class JointEstimate:
    """The common model of several logs and what each log has of its own.

    Attributes
    ----------
    estimate : Estimate
        The shared θ = [a; b; (α)] with its covariance (the marginal of the joint one: every
        log's nuisance parameters accounted for), its model and notes.
    logs : tuple of LogPart
        Each log's levels, x(0) and residuals, in the order given.
    cov : ndarray
        The covariance of the whole stacked parameter vector (``names``' order).
    names : tuple of str
        [a…; b…; (alpha); then each log's own, suffixed ``@k`` (k from 1)].
    theta : ndarray
        The whole stacked parameter vector, in ``names``' order.
    """

    estimate: Estimate
    logs: tuple[LogPart, ...]
    cov: np.ndarray
    names: tuple[str, ...]
    theta: np.ndarray


def _per_log(value, k: int, what: str) -> tuple:
    """A setting given once (for every log) or once per log."""
    if isinstance(value, list | tuple) and not (what == "u0" and _flags(value)):
        if len(value) != k:
            raise ValueError(f"{what} must be one value or one per log ({k}), got {len(value)}")
        return tuple(value)
    return (value,) * k


def _flags(v) -> bool:
    """Whether ``v`` is one log's per-input u0 flags (a tuple of bools), not one per log."""
    return isinstance(v, tuple) and all(isinstance(f, bool) for f in v)


def joint_output_error(
    grids,
    structure: ModelStructure,
    a0,
    b0,
    *,
    ic=False,
    y0=False,
    u0=False,
    past=None,
    alpha_free: bool = False,
    max_nfev: int = OE_MAX_NFEV,
) -> JointEstimate:
    """One output-error model fitted to several logs at once (see the module docstring).

    Parameters
    ----------
    grids : sequence of Grid
        The logs, each on its own filter grid (``make_grid``), each with its own dead times.
    structure : ModelStructure
        α (the start when ``alpha_free``), n, m: common to every log.
    a0, b0 : array_like
        The start, stable (e.g. srivc on the longest log).
    ic, y0 : bool or sequence of bool
        Estimate each log's x(0) / output rest level: one flag for all, or one per log.
    u0 : bool, tuple of bool, or a sequence of those
        Estimate the input rest levels, as :func:`~fid.estimate.output_error` takes them, for
        all logs or one per log.
    past : float or None, or a sequence of those
        A log that starts while the plant moves: the unknown input before t0 modelled as held
        at a constant (relative to the rest level u0) for ``past`` seconds before t0, the plant
        at rest before that; the constant is estimated with the model (``past@k``). Its
        response in the log is c·(S(t + T) − S(t)), S the step response: a fractional plant's
        memory of that past, which x(0) alone does not hold. None: no past (one value for
        all logs, or one per log); ``auto``: T chosen by the joint cost (a profile over
        log-spaced lengths, then golden section). One-input models; not with ``ic`` for the
        same log.
    alpha_free : bool, optional
        Refine the common α jointly, within [``ALPHA_MIN``, 1].
    max_nfev : int, optional
        The trust-region solver's most evaluations (each simulates every log).

    Returns
    -------
    JointEstimate

    Raises
    ------
    IdentifiabilityError
        No log, fewer samples than parameters, an unstable start or a singular Jacobian.
    ValueError
        A per-log setting with another number of entries than logs.
    """
    grids = tuple(grids)
    K = len(grids)
    pasts = _per_log(past, K, "past")
    if any(isinstance(T, str) for T in pasts):  # "auto": each such log's T by the joint cost
        return _search_past(grids, structure, a0, b0, pasts, ic=ic, y0=y0, u0=u0,
                            alpha_free=alpha_free, max_nfev=max_nfev)  # fmt: skip
    return _joint(grids, structure, a0, b0, ic=ic, y0=y0, u0=u0, past=pasts,
                  alpha_free=alpha_free, max_nfev=max_nfev)  # fmt: skip


#: the rounds of reweighting each log by its residuals' 1/σ̂_k, and the relative change of the
#: weights at which they have settled
WEIGHT_ROUNDS, WEIGHT_TOL = 4, 0.01
#: a log whose residuals' rms is below this fraction of its output's std is fitted to round-off
NOISE_FREE = 1e-8
#: ``past="auto"``: the held past's length T is profiled over this many log-spaced values from
#: PAST_MIN_STEPS grid steps to PAST_SPAN times the log's duration, then refined by golden
#: section between the best one's neighbours to PAST_RTOL of T
PAST_POINTS, PAST_MIN_STEPS, PAST_SPAN, PAST_RTOL = 12, 5, 2.0, 0.02


def _search_past(grids, structure, a0, b0, pasts, **kw) -> JointEstimate:
    """The joint fit with every ``past="auto"`` log's T chosen by the joint cost, one log after
    another (the others at their current T)."""
    from scipy.optimize import minimize_scalar

    current = [None if isinstance(T, str) else T for T in pasts]
    best: JointEstimate | None = None
    for k, T in enumerate(pasts):
        if not isinstance(T, str):
            continue
        if T != "auto":
            raise ValueError(f"past must be a number of seconds, None or auto, got {T!r}")
        g = grids[k]
        lo, hi = PAST_MIN_STEPS * g.dt, PAST_SPAN * g.dt * (g.n_grid - 1)
        grid_t = np.linspace(np.log(lo), np.log(hi), PAST_POINTS)

        def with_past(T, k=k):
            return tuple(current[:k]) + (T,) + tuple(current[k + 1 :])

        # the profile's points at fixed weights, those of a whole fit at the profile's middle:
        # one solve each and no covariance (the weights barely move with T; the chosen T is
        # fitted whole at the end)
        weights = None
        try:
            mid = _joint(
                grids,
                structure,
                a0,
                b0,
                past=with_past(float(np.exp(grid_t[PAST_POINTS // 2]))),
                **kw,
            )
            floor = [NOISE_FREE * (np.std(gk.y_samples) + 1e-300) for gk in grids]
            sd = np.maximum([np.sqrt(np.mean(p.residuals**2)) for p in mid.logs], floor)
            weights = (1 / sd) / np.exp(np.mean(np.log(1 / sd)))
        except (IdentifiabilityError, ValueError):
            pass
        cache: dict[float, float] = {}

        def cost(logT, cache=cache, weights=weights, with_past=with_past):
            T = float(np.exp(logT))
            if T not in cache:
                try:
                    cache[T] = _joint(grids, structure, a0, b0, past=with_past(T), **kw,
                                      weights=weights, cost_only=True)  # fmt: skip
                except (IdentifiabilityError, ValueError):
                    cache[T] = np.inf
            return cache[T]

        costs = [cost(v) for v in grid_t]
        i = int(np.argmin(costs))
        if not np.isfinite(costs[i]):
            raise IdentifiabilityError(f"log {k + 1}: no held past length gave a joint fit")
        a, b = grid_t[max(i - 1, 0)], grid_t[min(i + 1, PAST_POINTS - 1)]
        if b > a:
            minimize_scalar(cost, bounds=(a, b), method="bounded",
                            options={"xatol": PAST_RTOL})  # fmt: skip
        T_best = min(cache, key=lambda t: cache[t])
        current[k] = T_best
        best = _joint(grids, structure, a0, b0, past=tuple(current), **kw)
    assert best is not None
    return best


def _joint(grids, structure, a0, b0, *, ic, y0, u0, past, alpha_free, max_nfev, weights=None,
           cost_only=False):  # fmt: skip
    """:func:`joint_output_error` with every log's past a number or None; ``weights`` (1/σ_k,
    one per log) fixed instead of re-estimated, one solve; ``cost_only``: Σ_k ‖y_k − ŷ_k‖²
    alone (a profile's point: no covariance, no estimate)."""
    from scipy.optimize import least_squares

    K = len(grids)
    if K == 0:
        raise IdentifiabilityError("a joint fit needs at least one log")
    if any(g.n_inputs != structure.n_inputs for g in grids):
        raise IdentifiabilityError(
            f"every log must have the model's {structure.n_inputs} input(s); got "
            + ", ".join(str(g.n_inputs) for g in grids)
        )
    ics, y0s, u0s = _per_log(ic, K, "ic"), _per_log(y0, K, "y0"), _per_log(u0, K, "u0")
    pasts = _per_log(past, K, "past")
    for k, (i, T) in enumerate(zip(ics, pasts, strict=True)):
        if i and T is not None:  # both explain the start: the solver wanders between them
            raise ValueError(
                f"log {k + 1}: give x(0) (ic) or a held past input (past), not both — "
                "together they are not determined"
            )
    pulses = [None if T is None else _PastPulse(g, structure, float(T)) for g, T in
              zip(grids, pasts, strict=True)]  # fmt: skip
    models = [
        OutputErrorModel(g, structure, ic=bool(i), alpha_free=alpha_free, y0=bool(y), u0=u)
        for g, i, y, u in zip(grids, ics, y0s, u0s, strict=True)
    ]
    n, k_ab = structure.n, structure.n_params
    ka = 1 if alpha_free else 0  # α: shared, after a and b in the joint x, last in each log's
    # each log's nuisance parameters: its model's (x0, levels), then the past's constant
    base = [len(m.names) - k_ab - ka for m in models]
    own = [q + (pl is not None) for q, pl in zip(base, pulses, strict=True)]
    starts = np.cumsum([k_ab + ka, *own])
    p = int(starts[-1])
    N = sum(g.n_samples for g in grids)
    if N <= p:
        raise IdentifiabilityError(f"a joint fit needs more samples than parameters: {N} for {p}")
    x = np.concatenate(
        [np.asarray(a0, float), np.asarray(b0, float)]
        + ([[structure.alpha]] if alpha_free else [])
        + [np.zeros(q) for q in own]
    )  # the levels start at 0: ŷ is linear in them, one Gauss–Newton step reaches them

    def log_x(x, k):
        """Log k's own θ = [a; b; ν_k; (α)] from the joint x = [a; b; (α); ν_1; …; ν_K]."""
        nu = x[starts[k] : starts[k + 1]]
        return np.concatenate([x[:k_ab], nu, x[k_ab : k_ab + ka]])

    ys = [g.y_samples for g in grids]
    penalty = [1e3 * (np.abs(y) + np.std(y) + 1.0) for y in ys]

    def stable(x) -> bool:
        return models[0].stable(log_x(x, 0))

    def model_x(x, k):
        """Log k's θ for its OutputErrorModel (without the past's constant)."""
        xk = log_x(x, k)
        if pulses[k] is None:
            return xk
        return np.delete(xk, k_ab + base[k])

    def output(x, k):
        y = grids[k].at_samples(models[k].output(model_x(x, k)))
        if pulses[k] is not None:
            y = y + x[starts[k + 1] - 1] * pulses[k].response(x[:k_ab], alpha_of(x))
        return y

    def alpha_of(x) -> float:
        return float(x[k_ab]) if alpha_free else structure.alpha

    fixed = weights is not None
    weights = np.ones(K) if weights is None else np.asarray(weights, dtype=float)
    # 1/σ_k: each log's noise its own (weighted least squares)

    def fun(x):
        if not stable(x):
            return np.concatenate(penalty)
        return np.concatenate([weights[k] * (y - output(x, k)) for k, y in enumerate(ys)])

    def jac(x):
        J = np.zeros((N, p))
        row = 0
        for k, (g, m) in enumerate(zip(grids, models, strict=True)):
            _, Jk = m.jacobian(model_x(x, k))
            Jk = g.at_samples(Jk)
            rows = slice(row, row + Jk.shape[0])
            J[rows, :k_ab] = -Jk[:, :k_ab]
            J[rows, starts[k] : starts[k] + base[k]] = -Jk[:, k_ab : k_ab + base[k]]
            if alpha_free:
                J[rows, k_ab] = -Jk[:, k_ab + base[k]]
            pl = pulses[k]
            if pl is not None:  # c·w(a, b, α): ∂/∂c = w, ∂/∂(a, b, α) = c·∂w
                c = x[starts[k + 1] - 1]
                w, dw = pl.jacobian(x[:k_ab], alpha_of(x), alpha_free)
                J[rows, starts[k + 1] - 1] = -w
                J[rows, :k_ab] -= c * dw[:, :k_ab]
                if alpha_free:
                    J[rows, k_ab] -= c * dw[:, k_ab]
            J[rows] *= weights[k]
            row += Jk.shape[0]
        return J

    lo, hi = np.full(p, -np.inf), np.full(p, np.inf)
    if alpha_free:
        lo[k_ab], hi[k_ab] = ALPHA_MIN, 1.0
    if not stable(x):
        raise IdentifiabilityError("the joint fit cannot start: its starting model is unstable")
    # every log's own parameters enter ŷ linearly (levels, x(0), the past's constant): start
    # them at their least-squares values for the starting plant, so that the solver does not
    # bend the plant to absorb a level or a start it has not yet found
    r0, J0 = fun(x), jac(x)
    row = 0
    for k, g in enumerate(grids):
        nk, cols = g.n_samples, slice(starts[k], starts[k + 1])
        if starts[k + 1] > starts[k]:
            x[cols] = np.linalg.lstsq(-J0[row : row + nk, cols], r0[row : row + nk], rcond=None)[0]
        row += nk
    # the logs' noise levels differ (their own sensors, amplitudes, rates): each log's
    # residuals weighted by 1/σ̂_k, σ̂_k from the last fit, until the weights settle — the
    # Gaussian likelihood with one variance per log
    nfev = 0
    sizes = [g.n_samples for g in grids]
    for _ in range(WEIGHT_ROUNDS):
        res = least_squares(fun, x, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac",
                            ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=max_nfev)  # fmt: skip
        x, nfev = res.x, nfev + int(res.nfev)
        if fixed:
            break
        raw = np.split(res.fun, np.cumsum(sizes)[:-1])
        sd = np.array([np.sqrt(np.mean((rk / wk) ** 2)) for rk, wk in
                       zip(raw, weights, strict=True)])  # fmt: skip
        # a log fitted to round-off (noise-free) keeps its weight: 1/σ̂_k would be noise
        sd = np.maximum(sd, [NOISE_FREE * (np.std(y) + 1e-300) for y in ys])
        if K == 1:
            break
        new = (1 / sd) / np.exp(np.mean(np.log(1 / sd)))  # geometric mean 1
        moved = np.max(np.abs(new / weights - 1))
        weights = new
        if moved < WEIGHT_TOL:
            res = least_squares(fun, x, jac=jac, bounds=(lo, hi), method="trf",
                                x_scale="jac", ftol=1e-12, xtol=1e-12, gtol=1e-12,
                                max_nfev=max_nfev)  # fmt: skip
            x, nfev = res.x, nfev + int(res.nfev)
            break
    J = res.jac
    rw = res.fun  # weighted: one variance for all logs
    parts_w = np.split(rw, np.cumsum(sizes)[:-1])
    r = np.concatenate([rk / wk for rk, wk in zip(parts_w, weights, strict=True)])
    if cost_only:
        return float(r @ r)
    cov, sigma2, cond, parts = _joint_covariance(J, rw, grids, N, p)
    sigma2 = float(r @ r / (N - p))
    if not np.isfinite(cond) or cond > 1e14:
        raise IdentifiabilityError(
            f"the joint Jacobian is singular (condition number {cond:.3g}): the logs do not "
            "determine the parameters; use richer inputs or lower n/m"
        )
    notes = []
    if res.status <= 0:
        notes.append(f"joint oe did not converge in {nfev} evaluations")
    coloured = [c for c in parts if c != "white"]
    if coloured:
        notes.append(
            f"joint oe: {len(coloured)} of {K} logs have residuals that are not white; the "
            "standard errors are the coloured-noise (sandwich) ones"
        )
    names = list(models[0].names[:k_ab]) + (["alpha"] if alpha_free else [])
    for k, m in enumerate(models):
        names += [f"{v}@{k + 1}" for v in m.names[k_ab : k_ab + base[k]]]
        names += [f"past@{k + 1}"] if pulses[k] is not None else []
    shared = list(range(k_ab + ka))
    st = structure.with_alpha(float(x[k_ab]) if alpha_free else structure.alpha)
    est = model_estimate(
        "oe", st, x[shared], tuple(names[i] for i in shared), cov[np.ix_(shared, shared)],
        sigma2, r, cond, ic=False, n_iter=nfev, converged=res.status > 0,
        notes=tuple(notes), covariance="white" if not coloured else "coloured",
    )  # fmt: skip
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    logs, row = [], 0
    for k, (g, m) in enumerate(zip(grids, models, strict=True)):
        nu, s_nu = x[starts[k] : starts[k + 1]], std[starts[k] : starts[k + 1]]
        j = 0
        x0 = sx0 = None
        if m.ic:
            x0, sx0, j = nu[:n], s_nu[:n], n
        y0v = sy0 = None
        if m.fit_y0:
            y0v, sy0, j = float(nu[j]), float(s_nu[j]), j + 1
        lv: list[float | None] = [None] * structure.n_inputs
        sv: list[float | None] = [None] * structure.n_inputs
        for i in m.which:
            lv[i], sv[i], j = float(nu[j]), float(s_nu[j]), j + 1
        nk = g.n_samples
        pv = sp = None
        if pulses[k] is not None:
            pv, sp = float(nu[-1]), float(s_nu[-1])
        logs.append(LogPart(x0, sx0, y0v, sy0, tuple(lv), tuple(sv), r[row : row + nk], parts[k],
                            pasts[k], pv, sp))  # fmt: skip
        row += nk
    return JointEstimate(est, tuple(logs), cov, tuple(names), x)


def _joint_covariance(J, r, grids, N, p):
    """(cov, σ̂², cond, each log's covariance kind) of the stacked problem (module docstring)."""
    from ..validation import is_white

    Jn, norms, inv, cond = equilibrated_inverse(J)
    sigma2 = float(r @ r / (N - p))
    parts, meat, row, any_coloured = [], np.zeros((p, p)), 0, False
    for g in grids:
        nk = g.n_samples
        rk, Jk = r[row : row + nk], Jn[row : row + nk]
        row += nk
        noise = colour_of(rk) if g.rows is None and not is_white(rk) else None
        if noise is None or noise.order == (0, 0):
            parts.append("white")
            meat += float(rk @ rk / max(nk - 1, 1)) * (Jk.T @ Jk)
            continue
        any_coloured = True
        parts.append(f"coloured {noise.label}")
        HJ = _adjoint(noise, Jk)
        meat += noise.sigma2 * (HJ.T @ HJ)
    if not any_coloured:  # every log white: one σ̂² for all, Gauss–Newton's
        return sigma2 * inv / np.outer(norms, norms), sigma2, cond, parts
    return (inv @ meat @ inv) / np.outer(norms, norms), sigma2, cond, parts
