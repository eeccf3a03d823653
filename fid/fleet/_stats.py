"""Fleet statistics: which logs' estimates differ from the fleet (outliers), which drift in time.

Pure numerics, no I/O. The model (docs/batch.md, "Statistics"): the estimate of log i is

    θ̂_i = μ + δ_u(i) + ε_i,    δ_u ~ N(0, T),  T = diag(τ²_1 … τ²_p),    ε_i ~ N(0, C_i),

μ the fleet's parameter vector, δ_u the offset of the log's unit (the unit-to-unit spread, a
random effect), C_i the log's own covariance (from its fit). τ²_k is the DerSimonian–Laird
moment estimate per parameter.

Outliers: log i is tested against the pooled estimate of the *other* in-family logs (with
units: of the other units' logs, less those of drifting units, which are tested for drift first
and not tested as outliers),
d_i = θ̂_i − μ̂_(−i), V_i = C_i + T̂_(−i) + Var μ̂_(−i), χ²_i = d_iᵀ V_i⁻¹ d_i on p degrees of
freedom; the p-values are Holm-adjusted over the logs, so the chance of flagging any in-family
log is at most the false-alarm rate. The in-family set starts from a robust guess
(:func:`robust_start`: per parameter the median and the MAD, which a minority of outliers
cannot move; a log more than ``ROBUST_CUT`` robust standard deviations from the median in any
parameter starts outside) and is refined until the flags stop changing — each log tested
against the others of the current set, the flagged ones left out of it — so that a few
outliers cannot mask each other by inflating T̂ (from every log, three units shifted by 9σ in
a fleet of 30 inflated T̂ so much that none was flagged). A flagged log's moved parameters are
those with |z_k| = |d_k|/√V_kk beyond the Bonferroni bound over its p parameters (the largest
one when none is).

Drift: in each series of logs with times (each unit's logs when units are known, else the whole
in-family fleet), each parameter is regressed on time by weighted least squares with weights
1/(C_i,kk [+ τ²_k across units]); the slope's z uses the larger of the stated and the residual
scatter; its p-value is Bonferroni-corrected over the parameters and the series tested.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["FleetResult", "ROBUST_CUT", "fleet_statistics", "holm", "robust_start"]

# robust z beyond which a log starts outside the in-family set (Iglewicz & Hoaglin's 3.5 for the
# median/MAD z): an in-family log exceeds it in one of 4 parameters with probability ~0.2 %
ROBUST_CUT = 3.5


def holm(p) -> np.ndarray:
    """Holm's step-down adjusted p-values (family-wise error control)."""
    p = np.asarray(p, dtype=float)
    m = p.size
    order = np.argsort(p)
    adj = np.empty(m)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        adj[i] = running
    return adj


def _chi2_sf(x, df):
    from scipy.special import gammaincc  # scipy.special, not scipy.stats: 10× faster to import

    return gammaincc(df / 2, np.asarray(x, dtype=float) / 2)


def _norm_sf(x):
    from scipy.special import ndtr

    return ndtr(-np.asarray(x, dtype=float))


def _norm_isf(q):
    from scipy.special import ndtri

    return float(-ndtri(q))


def _pool(theta: np.ndarray, cov: np.ndarray):
    """Random-effects pooled vector: the moment estimate of the between-unit covariance T
    (the sample covariance of the estimates less the mean of their own covariances, projected
    onto the positive semi-definite matrices), then GLS with weights (C_i + T)⁻¹."""
    n, p = theta.shape
    dev = theta - theta.mean(0)
    s = dev.T @ dev / max(n - 1, 1) - cov.mean(0)
    s = (s + s.T) / 2
    w, v = np.linalg.eigh(s)
    t = (v * np.maximum(w, 0.0)) @ v.T
    winv = np.linalg.inv(cov + t[None])
    var_mu = np.linalg.inv(winv.sum(0))
    mu = var_mu @ np.einsum("ijk,ik->j", winv, theta)
    # where T̂ > 0 it is S − C̄: its sampling error is that of the sample covariance S, whose
    # expectation there is T + C̄ (used for the degrees of freedom of the test)
    vp = v[:, w > 0]
    estimated = t + vp @ vp.T @ cov.mean(0) @ vp @ vp.T
    return mu, t, var_mu, estimated


@dataclass(frozen=True)
class FleetResult:
    """What :func:`fleet_statistics` found.

    Attributes
    ----------
    names : tuple of str
        The parameters tested (a…, b…, and α when estimated).
    tested : ndarray of bool, shape (L,)
        Which logs were in the family (same parameters, finite covariance).
    outlier, outlier_p : ndarray, shape (L,)
        The flag and the Holm-adjusted p-value (NaN when not tested).
    chi2 : ndarray, shape (L,)
        χ²_i on p degrees of freedom.
    z : ndarray, shape (L, p)
        Per-parameter z of each log against the fleet.
    moved : list of tuple of str
        The moved parameters of each flagged log (empty for the others).
    z_bound : float
        The per-parameter bound (Bonferroni over p at the false-alarm rate).
    pooled, tau2 : ndarray, shape (p,)
        The fleet's pooled estimate and between-unit variance (from the in-family logs).
    series : dict
        Per drift series (a unit's name, or ``"fleet"``): ``logs`` (indices), ``slope`` and
        ``slope_std`` per parameter (per second), ``p`` (corrected), ``drift`` (bool),
        ``params`` (the drifting ones).
    drift, drift_p : ndarray, shape (L,)
        Each log's series' flag and corrected p-value (NaN / False when its series was not
        tested).
    false_alarm : float
        The family-wise false-alarm rate of each test.
    """

    names: tuple[str, ...]
    tested: np.ndarray
    outlier: np.ndarray
    outlier_p: np.ndarray
    chi2: np.ndarray
    z: np.ndarray
    moved: list
    z_bound: float
    pooled: np.ndarray
    tau2: np.ndarray
    series: dict = field(default_factory=dict)
    drift: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    drift_p: np.ndarray = field(default_factory=lambda: np.zeros(0))
    false_alarm: float = 0.01


def robust_start(theta: np.ndarray, cov: np.ndarray, *, cut: float = ROBUST_CUT) -> np.ndarray:
    """Which logs start outside the in-family set: those with |θ_ik − med_k| > cut·s_k in some
    parameter k, med and s from the logs kept, repeated until the kept set stops changing.

    s_k = 1.4826·MAD_k (the standard deviation for normal data), which holds both the unit
    spread and the estimation noise, and at least the median of the logs' own standard errors
    (a fleet of identical estimates has MAD 0). Outliers in fewer than half of the logs cannot
    move the median, but they do widen the MAD (20 % at 10σ: by 1.3 on average, 2.6 in an
    unlucky fleet of 30, where half of them stayed within 3.5 s); recomputing med and s over the
    logs kept removes them step by step, and costs a clean fleet nothing (3.5 s truncates
    0.05 % of a normal sample). At most half of the logs are left out. The guess only seeds the
    iteration of :func:`fleet_statistics`: a log left out is still tested, against the set, and
    rejoins it when it is not flagged.

    Parameters
    ----------
    theta : ndarray, shape (n, p)
        The in-family logs' estimates.
    cov : ndarray, shape (n, p, p)
        Their covariances.
    cut : float
        The robust z beyond which a log starts outside.

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    n = theta.shape[0]
    se = np.median(np.sqrt(np.einsum("ikk->ik", cov)), axis=0)
    out = np.zeros(n, bool)
    for _ in range(20):
        kept = theta[~out]
        med = np.median(kept, axis=0)
        scale = np.maximum(1.4826 * np.median(np.abs(kept - med), axis=0), se)
        z = np.max(np.abs(theta - med) / scale, axis=1)
        new = z > cut
        if new.sum() > n // 2:  # beyond the breakdown point: keep the n − n//2 nearest
            new = z > np.sort(z)[n - n // 2 - 1]
        if np.array_equal(new, out):
            break
        out = new
    return out


def _chi2_against(i, members, theta, cov):
    """χ² of log i against the pooled estimate of ``members``, its z per parameter and its
    p-value. T̂ is estimated from the members, so where it dominates V the statistic is
    Hotelling's T² rather than χ²: the p-value is that of F(p, ν − p + 1) with the
    Satterthwaite-like ν = (n − 1)/w², w the share of V that is estimated from the sample
    covariance of the members (T̂ + C̄ where T̂ > 0; ν → ∞, χ², as w → 0)."""
    from scipy.special import fdtrc

    mu, t, var_mu, estimated = _pool(theta[members], cov[members])
    d = theta[i] - mu
    v = cov[i] + t + var_mu
    p = d.size
    chi2 = float(d @ np.linalg.solve(v, d))
    w = min(1.0, float(np.trace(np.linalg.solve(v, estimated))) / p)
    nu = (len(members) - 1) / max(w, 1e-12) ** 2
    if nu > 1e6:
        pval = float(_chi2_sf(chi2, p))
    else:
        nu = max(nu, p + 0.0)
        pval = float(fdtrc(p, nu - p + 1, chi2 * (nu - p + 1) / (p * nu)))
    return chi2, d / np.sqrt(np.diag(v)), pval


def fleet_statistics(
    values,
    covs,
    *,
    names,
    times=None,
    units=None,
    false_alarm: float = 0.01,
    min_series: int = 4,
) -> FleetResult:
    """Outlier and drift tests over a fleet of estimates (the model is in the module doc).

    Parameters
    ----------
    values : sequence of array-like or None, length L
        Each log's parameter vector (None: not in the family, e.g. a failed log).
    covs : sequence of array-like or None, length L
        Each log's covariance, shape (p, p).
    names : sequence of str
        The p parameter names.
    times : sequence of float or None, optional
        Each log's time in seconds (None/NaN: unknown).
    units : sequence of str or None, optional
        Each log's unit; drift is tested within each unit's series. None: the fleet is one
        series.
    false_alarm : float
        Family-wise false-alarm rate of each test, in (0, 1).
    min_series : int
        The fewest timed logs a series needs to be tested for drift.

    Returns
    -------
    FleetResult

    Raises
    ------
    ValueError
        ``false_alarm`` outside (0, 1) or values of the wrong length.
    """
    if not 0 < false_alarm < 1:
        raise ValueError(f"false-alarm rate must be in (0, 1), got {false_alarm}")
    names = tuple(names)
    p = len(names)
    L = len(values)
    theta = np.full((L, p), np.nan)
    cov = np.full((L, p, p), np.nan)
    for i, (v, c) in enumerate(zip(values, covs, strict=True)):
        if v is None or c is None:
            continue
        v, c = np.asarray(v, float), np.asarray(c, float)
        if v.shape != (p,) or c.shape != (p, p):
            raise ValueError(f"log {i}: expected {p} parameters, got shape {v.shape}")
        if np.all(np.isfinite(v)) and np.all(np.isfinite(c)) and np.all(np.diag(c) > 0):
            theta[i], cov[i] = v, c
    tested = np.all(np.isfinite(theta), axis=1)
    idx = np.flatnonzero(tested)
    outlier = np.zeros(L, bool)
    outlier_p = np.full(L, np.nan)
    chi2 = np.full(L, np.nan)
    z = np.full((L, p), np.nan)
    moved: list = [() for _ in range(L)]
    z_bound = float(_norm_isf(false_alarm / (2 * p))) if p else np.inf
    pooled, tau2 = np.full(p, np.nan), np.full(p, np.nan)
    unit = None  # a log without a unit is a unit of its own
    if units is not None:
        unit = np.array([f"\0{i}" if u is None else str(u) for i, u in enumerate(units)], object)
    ref = np.ones(L, bool)  # may serve in the reference of the other logs
    if units is not None:  # each unit's drift first: a drifting unit must not widen T̂
        series, drift, drift_p = _drift(
            theta, cov, tested, np.zeros(p), times, units, names, false_alarm, min_series
        )
        ref = ~drift
        idx = idx[ref[idx]]  # a drifting unit's logs moved by its drift, reported as such

    def members(i, clean):
        keep = clean[(clean != i) & ref[clean]]
        return keep if unit is None else keep[unit[keep] != unit[i]]

    if idx.size >= 4 and p:
        # start from the robust guess (median/MAD); leaving each log out of its own reference,
        # and refitting without the flagged ones until the flags settle, keeps a few
        # outliers from hiding each other (or themselves) by inflating T
        flagged = robust_start(theta[idx], cov[idx])
        if min(members(i, idx[~flagged]).size for i in idx) < 3:
            flagged = np.zeros(idx.size, bool)  # too few left by the guess: start from all
        res, c2, adj = [], np.zeros(0), np.zeros(0)
        for _ in range(20):
            clean = idx[~flagged]
            if min(members(i, clean).size for i in idx) < 3:
                break
            res = [_chi2_against(i, members(i, clean), theta, cov) for i in idx]
            c2 = np.array([r[0] for r in res])
            adj = holm([r[2] for r in res])
            new = adj < false_alarm
            if np.array_equal(new, flagged):
                break
            flagged = new
        if res:  # else too few logs to compare with: nothing is tested
            chi2[idx] = c2
            z[idx] = np.array([r[1] for r in res])
            outlier_p[idx] = adj
            outlier[idx] = adj < false_alarm
        for i in idx[outlier[idx]]:
            big = [names[k] for k in range(p) if abs(z[i, k]) > z_bound]
            moved[i] = tuple(big) or (names[int(np.argmax(np.abs(z[i])))],)
        fleet = idx[~outlier[idx] & ref[idx]]
        if fleet.size >= 2:
            pooled, t_hat, _, _ = _pool(theta[fleet], cov[fleet])
            tau2 = np.diag(t_hat).copy()
    if units is None:
        series, drift, drift_p = _drift(
            theta, cov, tested & ~outlier, tau2, times, None, names, false_alarm, min_series
        )
    return FleetResult(
        names,
        tested,
        outlier,
        outlier_p,
        chi2,
        z,
        moved,
        z_bound,
        pooled,
        tau2,
        series,
        drift,
        drift_p,
        false_alarm,
    )


def _drift(theta, cov, usable, tau2, times, units, names, false_alarm, min_series):
    L, p = theta.shape
    drift = np.zeros(L, bool)
    drift_p = np.full(L, np.nan)
    if times is None or p == 0:
        return {}, drift, drift_p
    t = np.array([np.nan if v is None else float(v) for v in times])
    ok = usable & np.isfinite(t)
    groups: dict[str, np.ndarray] = {}
    if units is None:
        groups["fleet"] = np.flatnonzero(ok)
    else:
        for u in sorted({u for u, o in zip(units, ok, strict=True) if o and u is not None}):
            groups[u] = np.flatnonzero(ok & (np.asarray(units, dtype=object) == u))
    groups = {g: ix for g, ix in groups.items() if ix.size >= min_series and np.ptp(t[ix]) > 0}
    extra = np.zeros(p) if units is not None else np.nan_to_num(tau2)
    n_series = len(groups)
    series = {}
    for g, ix in groups.items():
        tt = t[ix]
        slopes, ses, pk = np.zeros(p), np.zeros(p), np.zeros(p)
        for k in range(p):
            w = 1.0 / (cov[ix, k, k] + extra[k])
            tb = (w * tt).sum() / w.sum()
            sxx = (w * (tt - tb) ** 2).sum()
            yb = (w * theta[ix, k]).sum() / w.sum()
            b = (w * (tt - tb) * (theta[ix, k] - yb)).sum() / sxx
            rss = (w * (theta[ix, k] - yb - b * (tt - tb)) ** 2).sum()
            phi = max(1.0, rss / (ix.size - 2))
            se = np.sqrt(phi / sxx)
            slopes[k], ses[k], pk[k] = b, se, 2 * _norm_sf(abs(b / se))
        corrected = np.minimum(1.0, pk * p * n_series)
        pc = float(corrected.min())
        series[g] = {
            "logs": ix.tolist(),
            "slope": slopes,
            "slope_std": ses,
            "p": pc,
            "p_params": corrected,
            "drift": pc < false_alarm,
            "params": tuple(names[k] for k in range(p) if corrected[k] < false_alarm),
        }
        drift[ix] = pc < false_alarm
        drift_p[ix] = pc
    return series, drift, drift_p
