"""Unknown dead time: G(s)e^{-τs} with τ searched (``--delay auto``), and its checks.

``lag_scan``: the output error of a fixed-pole model B(p^α)/F(p^α) u(t − q·dt), F the run's
prefilter denominator and B free (linear in B), for every whole-sample lag q·dt in
[0, max_delay], all at once. The filters are linear and time-invariant and u is at rest
before t_0, so the filtered u delayed by q samples is the filtered u shifted by q samples;
the normal equations of every lag are then cross-correlations (one FFT each), and each lag's
cost is a small solve. (The equation error of ``ls`` does not rank lags: its target y is
explained by the filtered y columns whatever the lag.)
``search_delay``: srivc's output-error profile over τ around the best lag — the lags on the
grid of dt first, then safeguarded parabolic interpolation in τ continuous (the exact
sub-sample shift of the filters) — with the α search's machinery (``search._Profile``,
``_scan``, ``_refine``, ``_final_estimate``); the uncertainty of τ (jointly with θ, and α
when it is searched too) is the Gauss–Newton covariance at the final estimate, and ``oe``
then refines τ jointly with ∂ŷ/∂τ.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import IdentifiabilityError
from ..search_results import DelaySearch
from ..types import Estimate, Grid, ModelStructure
from .alpha_order import _final_estimate, _Profile, _refine, _scan
from .parallel import in_worker, map_candidates

__all__ = [
    "DELAY_RULE",
    "DelaySearch",
    "MAX_DELAY_FRACTION",
    "default_max_delay",
    "lag_scan",
    "search_delay",
]

#: the default ``--max-delay``: this fraction of the estimation record's duration
MAX_DELAY_FRACTION = 0.25
#: the lags either side of the best whole-sample lag that the srivc profile scans first; it
#: extends the scan a lag at a time (at most EXTEND_MAX) while its best is at an end
SCAN_LAGS = (-1, 0, 1)
EXTEND_MAX = 8
#: τ tolerance of the refinement, in samples (oe refines τ to its noise level afterwards)
XATOL_SAMPLES = 1e-3
#: srivc's iterations at a τ profile point: warm-started from its neighbours' fits, a few
#: steps leave an output-error cost whose error is second order in θ's (the α search's 12
#: are needed where α's neighbours are far apart)
PROFILE_MAX_ITER = 5
#: the τ tolerance (samples) of the profiles at the coarse α when α is searched too
COARSE_XATOL = 0.05
#: oe refines (θ, α, τ) jointly from this many of the best coarse starts
JOINT_STARTS = 2
#: oe's model evaluations from each joint start: it only has to find the valley (α*, τ*)
#: that the profiles of step 3 then refine (the final oe converges there to its own rule)
JOINT_MAX_NFEV = 30
#: the parabola starts from converged points this far (in samples) either side of the best
#: lag; None: from the scan's neighbours (a few iterations each)
NEAR = 0.5

DELAY_RULE = (
    "τ from the equation-error (ls) cost of every whole-sample lag in [0, max delay], then "
    "srivc's output-error profile at the lags around the best and safeguarded parabolic "
    "interpolation in τ continuous (exact sub-sample shift); std from the Gauss–Newton "
    "covariance of (θ, τ)"
)


def default_max_delay(grid: Grid) -> float:
    """``--max-delay`` when it is not given: MAX_DELAY_FRACTION of the record's duration.

    Parameters
    ----------
    grid : Grid
        The estimation data.

    Returns
    -------
    float
        Seconds.
    """
    return MAX_DELAY_FRACTION * (grid.n_grid - 1) * grid.dt


def _xcorr(x: np.ndarray, v: np.ndarray, lags: int, nfft: int) -> np.ndarray:
    """Σ_i x[i] v[i − q] for q = 0 … lags (v zero before its start), by FFT."""
    from scipy import fft

    c = fft.irfft(fft.rfft(x, nfft) * np.conj(fft.rfft(v, nfft)), nfft)
    return c[: lags + 1]


def lag_scan(
    grid: Grid,
    structure: ModelStructure,
    *,
    prefilter: str,
    ic: bool,
    max_lag: int,
    const: bool = False,
    others: tuple = (),
) -> np.ndarray:
    """The output error of B(p^α)/F(p^α) u delayed by q samples (F the prefilter's
    denominator, B of degree deg F − 1, deg F with a direct term, fitted at each lag),
    q = 0 … max_lag, relative to ‖y‖².

    Parameters
    ----------
    grid : Grid
        The estimation data (its own delay is ignored: lags are counted from zero).
    structure : ModelStructure
        α, n, m of the regression.
    prefilter : str
        The run's prefilter (the data's default when it is not stable at this α).
    ic : bool
        Include the x(0) regressors (they are not delayed).
    max_lag : int
        The largest lag in samples.
    const : bool, optional
        Include a constant regressor (not delayed): a rest level estimated by the run, whose
        offset would otherwise bias the scan.
    others : tuple of (u, intersample, delay)
        Other inputs at fixed dead times (several inputs, coordinate-wise): their B/F
        columns are regressors that are not shifted, like x(0)'s.

    Returns
    -------
    numpy.ndarray
        Shape (max_lag + 1,); inf where the regression is singular.
    """
    from scipy import fft

    from ..errors import FidError
    from ..fractional import FilterBank, free_response_columns, powers
    from ..prefilter import parse_filter, resolve_filter

    g0 = grid.with_delay(0.0)
    try:
        fspec, _ = resolve_filter(parse_filter(prefilter), g0, structure)
    except FidError:
        fspec, _ = resolve_filter("auto", g0, structure)
    den = fspec.denominator(structure.n)
    k = den.size - 1
    top = k if structure.biproper else k - 1  # a direct term: B of degree deg F
    bank = FilterBank(powers(top, k + 1), den, structure.alpha, grid.dt, grid.n_grid)
    U = bank.apply(np.asarray(grid.u), grid.intersample)
    z = np.asarray(grid.y, dtype=float)
    F = (
        free_response_columns(bank.poles, structure.alpha, grid.dt, grid.n_grid, k)
        if ic
        else np.zeros((z.size, 0))
    )
    if const:
        F = np.hstack([F, np.ones((z.size, 1))])
    if others:
        F = np.hstack([F, *(bank.apply(np.asarray(u), how, delay=d) for u, how, d in others)])
    w = np.zeros(z.size)
    w[grid.rows if grid.rows is not None else slice(None)] = 1.0
    # equilibrated columns: the solves below are well scaled whatever the units
    fs = np.linalg.norm(F * w[:, None], axis=0)
    us = np.linalg.norm(U, axis=0)
    fs[fs == 0], us[us == 0] = 1.0, 1.0
    F, U = F / fs, U / us
    Fw, zw = F * w[:, None], z * w
    nfft = fft.next_fast_len(2 * z.size, real=True)
    nf, m, L = F.shape[1], U.shape[1], max_lag
    A = Fw.T @ F
    bF = Fw.T @ z
    zz = float(zw @ z)
    C = np.empty((L + 1, nf, m))
    d = np.empty((L + 1, m))
    E = np.empty((L + 1, m, m))
    for b in range(m):
        d[:, b] = _xcorr(zw, U[:, b], L, nfft)
        for a in range(nf):
            C[:, a, b] = _xcorr(Fw[:, a], U[:, b], L, nfft)
        for c in range(b, m):
            E[:, b, c] = E[:, c, b] = _xcorr(w, U[:, b] * U[:, c], L, nfft)
    p = nf + m
    M = np.empty((L + 1, p, p))
    M[:, :nf, :nf] = A
    M[:, :nf, nf:] = C
    M[:, nf:, :nf] = np.transpose(C, (0, 2, 1))
    M[:, nf:, nf:] = E
    rhs = np.concatenate([np.broadcast_to(bF, (L + 1, nf)), d], axis=1)
    cost = np.full(L + 1, np.inf)
    ok = np.linalg.cond(M) < 1e12
    if np.any(ok):
        theta = np.linalg.solve(M[ok], rhs[ok][..., None])[..., 0]
        cost[ok] = (zz - np.einsum("ij,ij->i", rhs[ok], theta)) / max(zz, 1e-300)
    return cost


def best_lag(
    grid: Grid,
    structures: list[ModelStructure],
    *,
    prefilter: str,
    ic: bool,
    max_delay: float,
    const: bool = False,
    others: tuple = (),
) -> int:
    """The whole-sample lag of the lowest relative ls cost over ``structures`` (e.g. the
    coarse α values when α is searched too).

    Raises
    ------
    IdentifiabilityError
        The regression is singular at every lag.
    """
    max_lag = int(math.floor(max_delay / grid.dt + 1e-9))
    best, lag = math.inf, None
    for st in structures:
        cost = lag_scan(
            grid, st, prefilter=prefilter, ic=ic, max_lag=max_lag, const=const, others=others
        )
        q = int(np.argmin(cost))
        if cost[q] < best:
            best, lag = float(cost[q]), q
    if lag is None:
        raise IdentifiabilityError(
            "delay search: the regression is singular at every lag; the input does not "
            "excite the model, or n/m are too high"
        )
    return lag


def _delay_profile(
    grid: Grid,
    n: int,
    m: int,
    alpha: float,
    *,
    lag: int,
    max_delay: float,
    ic: bool,
    prefilter: str,
    progress,
    xatol: float,
    levels=(False, False),
) -> tuple[_Profile, list[float], float, float]:
    """srivc's output-error profile over τ at α: the lags around ``lag`` (extended while the
    best is at an end), then safeguarded parabolic interpolation to ``xatol`` s. Returns the
    profile, the scanned points and the refinement's bracket."""
    from .alpha_order import COARSE_MAX_ITER

    dt = grid.dt
    prof = _Profile(
        grid, n, m, ic=ic, prefilter=prefilter, progress=progress, alpha=alpha,
        max_iter=PROFILE_MAX_ITER, levels=levels,
    )  # fmt: skip
    top = int(math.floor(max_delay / dt + 1e-9))
    lags = sorted({min(max(lag + k, 0), top) for k in SCAN_LAGS})
    for _ in range(EXTEND_MAX):  # the lag scan's best may be a lag or two off srivc's
        costs = {q: prof.cost(q * dt, COARSE_MAX_ITER) for q in lags}
        best = min(lags, key=lambda q: costs[q])
        if best == lags[0] and lags[0] > 0:
            lags.insert(0, lags[0] - 1)
        elif best == lags[-1] and lags[-1] < top:
            lags.append(lags[-1] + 1)
        else:
            break
    grid_pts, j = _scan(prof, tuple(q * dt for q in lags), below=None)
    if m == n + 1 and grid.intersample == "zoh":
        # a direct term passes u(t − τ) itself, held: ŷ jumps as τ crosses a multiple of dt,
        # so the profile is continuous only on each ((q−1)·dt, q·dt]: refined on the two
        # around the best lag separately (each from just inside its left end)
        q = int(round(grid_pts[j] / dt))
        lo = hi = grid_pts[j]
        for a, b in (((q - 1) * dt, q * dt), (q * dt, (q + 1) * dt)):
            if a < 0 or b > max_delay + 1e-9 * dt:
                continue
            pts = [a + xatol, 0.5 * (a + b), b]
            k = min(range(3), key=lambda i: prof.cost(pts[i]))
            lo_i, hi_i = _refine(prof, pts, k, bounds=(pts[0], b), xatol=xatol, near=None)
            lo, hi = min(lo, lo_i), max(hi, hi_i)
        return prof, grid_pts, lo, hi
    near = None if NEAR is None else NEAR * dt
    lo, hi = _refine(prof, grid_pts, j, bounds=(0.0, max_delay), xatol=xatol, near=near)
    return prof, grid_pts, lo, hi


def search_delay(
    grid: Grid,
    n: int,
    m: int,
    alpha: float,
    *,
    lag: int,
    max_delay: float,
    alpha_free: bool = False,
    ic: bool = False,
    prefilter: str = "auto",
    tol: float = 1e-9,
    max_iter: int = 30,
    progress: Callable[[str], None] | None = None,
    levels=(False, False),
) -> DelaySearch:
    """Estimate τ in [0, max_delay] with the coefficients at α (see the module docstring).

    Parameters
    ----------
    grid : Grid
        The estimation data (its own delay is replaced by each τ tried).
    n, m : int
        The structure's degrees.
    alpha : float
        The commensurate order (α̂ when it was searched: ``alpha_free`` then puts α in the
        joint covariance).
    lag : int
        The best whole-sample lag (:func:`best_lag`): the profile starts around it.
    max_delay : float
        The largest τ, s.
    alpha_free : bool
        α was searched too.
    ic : bool
        Estimate x(0) in every srivc fit.
    prefilter : str
        ls's prefilter, srivc's start where no warm start exists.
    tol, max_iter : float, int
        The stopping rule of the final srivc fit at τ̂.
    progress : callable, optional
        ``progress(label)`` at every srivc fit.
    levels : (bool, bool)
        Estimate the rest levels (u0, y0) in every srivc fit.

    Returns
    -------
    DelaySearch

    Raises
    ------
    IdentifiabilityError
        srivc fails at every τ tried.
    """
    dt = grid.dt
    prof, grid_pts, lo, hi = _delay_profile(
        grid, n, m, alpha, lag=lag, max_delay=max_delay, ic=ic, prefilter=prefilter,
        progress=progress, xatol=XATOL_SAMPLES * dt, levels=levels,
    )  # fmt: skip
    xatol = XATOL_SAMPLES * dt
    tau = prof.best()
    est, std, corr = _final_estimate(prof, tau, tol=tol, max_iter=max_iter, alpha_free=alpha_free)
    hit = "lower" if tau <= 2 * xatol else ("upper" if tau >= max_delay - 2 * xatol else None)
    profile = tuple(sorted((a, prof.costs[a]) for a in prof.costs))
    done = tuple(bool((f := prof.fits[a]) is not None and f.converged) for a, _ in profile)
    note = (
        f"τ from the ls cost of every lag 0…{max_delay:g} s (best {lag * dt:g} s), srivc's "
        f"output-error profile at {', '.join(f'{a:g}' for a in grid_pts)} s and safeguarded "
        f"parabolic interpolation on [{lo:g}, {hi:g}] s (tolerance {xatol:g} s); std and "
        "correlation with a1 from the Gauss–Newton covariance of (θ, τ"
        + (", α)" if alpha_free else ")")
    )
    if hit == "upper":
        note += f"; the search hit --max-delay {max_delay:g} s: raise it"
    return DelaySearch(
        delay=tau, std=std, corr_a1=corr, profile=profile, hit_bound=hit, estimate=est,
        note=note, max_delay=max_delay, scan_lag=lag * dt, profile_converged=done,
    )  # fmt: skip


def _output_error(est: Estimate, grid: Grid) -> float:
    """The simulated output-error mean square of ``est`` on ``grid`` (inf when unstable):
    srivc's residuals are its equation error, the output error only at convergence (a
    diverging iterate can look better than the noise)."""
    from ..predict import predict_output

    if not est.tf().is_stable():
        return math.inf
    # with the estimated rest levels (u0's delayed with u) and x(0)
    y_hat = predict_output(est.models, grid, x0=est.x0, delay=est.delays, u0=est.u0s,
                           y0=est.y0 or 0.0)  # fmt: skip
    return float(np.mean((grid.y_samples - y_hat) ** 2))


def search_alpha_delay(
    grid: Grid,
    n: int,
    m: int,
    *,
    max_delay: float,
    ic: bool = False,
    prefilter: str = "auto",
    tol: float = 1e-9,
    max_iter: int = 30,
    progress: Callable[[str], None] | None = None,
    levels=(False, False),
):
    """α and τ both unknown: they trade off (both add phase lag), so a profile of one at a
    wrong value of the other is biased. The search (documented in docs/delay.md):

    1. at every coarse α (``search.COARSE``): its best whole-sample lag (:func:`best_lag`),
       then srivc's τ profile there to COARSE_XATOL samples; the lowest simulated output
       error at the profile minima gives the start (α_c, τ_c) (a lag alone does not rank the
       α: a lag above the true τ costs far more than one below, whatever α);
    2. oe with θ, α and τ free from the JOINT_STARTS best starts (the joint cost has more
       than one valley): the lowest minimum (α*, τ*);
    3. the α profile at τ* around α* (``search.search_alpha(near=α*)``: its minimum is α*,
       the slice through the joint minimum) and the τ profile at that α̂ (reported, with the
       joint covariance of (θ, α, τ) at the final estimate).

    Returns
    -------
    AlphaSearch, DelaySearch

    Raises
    ------
    IdentifiabilityError
        srivc finds no stable model at any coarse α, or a profile fails everywhere.
    """
    from .alpha_order import COARSE, search_alpha

    dt = grid.dt
    kw = dict(ic=ic, prefilter=prefilter, max_delay=max_delay, levels=levels)

    # the coarse α are independent: side by side (parallel.py)
    starts = [
        s
        for s in map_candidates(
            lambda a: _coarse_start(grid, n, m, a, progress=progress, **kw), COARSE
        )  # fmt: skip
        if s is not None
    ]
    if not starts:
        raise IdentifiabilityError(
            f"α and delay search: srivc found no stable model at any α in {COARSE[0]}…1 near "
            "its best lag; check n/m and the input"
        )
    # oe with θ, α, τ free from the JOINT_STARTS best starts: the joint cost has more than one
    # valley (α and τ trade off), so the lowest of these minima is taken
    best: tuple[float, float, float, Estimate | None] | None = None
    chosen = sorted(starts, key=lambda s: s[0])[:JOINT_STARTS]
    if progress:
        for _, alpha_c, tau_c, _e in chosen:
            progress(f"oe from α = {alpha_c:g}, τ = {tau_c:.4g}")

    for found in map_candidates(lambda c: _joint_fit(grid, n, m, c, **kw), chosen):
        if best is None or found[0] < best[0]:
            best = found
    assert best is not None  # starts is not empty
    _, alpha_star, tau_star, seed = best
    common: dict[str, Any] = dict(ic=ic, prefilter=prefilter, progress=progress, levels=levels)
    # the α profile at τ*, local to α* (its minimum is α*: the slice through the minimum)
    # warm-started from oe's fit there (srivc from ls can be singular at a scan point)
    a_search = search_alpha(
        grid.with_delay(tau_star), n, m, tol=tol, max_iter=max_iter, near=alpha_star, seed=seed,
        **common,
    )  # fmt: skip
    lag = int(math.floor(tau_star / dt + 1e-9))
    d_search = search_delay(
        grid, n, m, a_search.alpha, lag=lag, max_delay=max_delay, alpha_free=True, tol=tol,
        max_iter=max_iter, **common,
    )  # fmt: skip
    # α's uncertainty includes τ's: the joint (θ, α, τ) covariance of the final estimate
    est = d_search.estimate
    a_search = replace(
        a_search,
        std=est.std_alpha,
        corr_a1=est.correlation("alpha", "a1"),
        estimate=est,
        note=a_search.note + f"; profiled at τ = {tau_star:.6g} s, the joint (α, τ) minimum of oe "
        "from the best coarse (α, lag) pair; std from the joint covariance of (θ, α, τ)",
    )
    return a_search, d_search


def _coarse_start(grid, n, m, a, *, ic, prefilter, max_delay, levels, progress):
    """A start of the α–τ search at α = a: the simulated cost at its τ profile's minimum,
    α, τ and the fit (None when srivc finds no stable model there)."""
    from ..errors import FidError

    dt = grid.dt
    try:
        q = best_lag(grid, [ModelStructure(a, n, m)], prefilter=prefilter, ic=ic,
                     max_delay=max_delay, const=any(levels))  # fmt: skip
        prof, *_ = _delay_profile(
            grid, n, m, a, lag=q, max_delay=max_delay, ic=ic, prefilter=prefilter,
            progress=None if in_worker() else progress, xatol=COARSE_XATOL * dt,
            levels=levels,
        )  # fmt: skip
        tau = prof.best()
    except FidError:
        return None
    fit = prof.fits[tau]
    if fit is None:
        return None
    cost = _output_error(fit, grid.with_delay(tau))
    return (cost, a, tau, fit) if math.isfinite(cost) else None


def _joint_fit(grid, n, m, start, *, ic, prefilter, max_delay, levels):
    """oe with θ, α and τ free from one start: (cost, α, τ, fit), or the start's own cost
    (and no fit) when oe fails from it."""
    from ..errors import FidError
    from ..estimate import output_error, stabilise

    _, alpha_c, tau_c, e = start
    try:
        a0, _ = stabilise(e.a, alpha_c)
        fit = output_error(
            grid.with_delay(tau_c), ModelStructure(alpha_c, n, m), a0, e.b, x0_start=e.x0,
            ic=ic, alpha_free=True, delay_free=True, max_delay=max_delay,
            u0=levels[0], y0=levels[1], offsets_start=(e.u0s, e.y0),
            max_nfev=JOINT_MAX_NFEV,
        )  # fmt: skip
        # oe ends at a stable model or raises
        return (float(np.mean(fit.residuals**2)), fit.structure.alpha, fit.delay, fit)
    except FidError:  # the start itself, then
        return (_output_error(e, grid.with_delay(tau_c)), alpha_c, tau_c, None)
