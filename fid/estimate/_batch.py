"""Batch estimators: least squares (21) and noise-compensated least squares (22)-(24)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import IdentifiabilityError
from ..types import Estimate, Filtered
from ._common import (
    delta_method,
    level_basis,
    make_estimate,
    map_levels,
    noise_convolver,
    solve_ls,
    to_physical,
)
from ._levels import check_levels, delay_groups, level_inputs, level_names, only_first, solve_levels

__all__ = ["NCLS_PATIENCE", "least_squares", "noise_compensated_ls"]

# nc-ls is a fixed-point iteration: where it contracts, the step of the model part [a; b] of θ
# shrinks every iteration. On noisy data it usually does not: it wanders around a point by a few
# tenths of a percent. When the smallest model step so far has not been beaten for this many
# iterations, it has stalled and stops. (On the sample data, 5 stops at iteration 14 with
# max relative error 4.4 % against 4.8 % after 20; at 1e6 samples it stops at 12.)
NCLS_PATIENCE = 5


def least_squares(
    f: Filtered, *, ic: bool = False, y0: bool = False, u0: bool | tuple[bool, ...] = False
) -> Estimate:
    """Batch least squares (21) on the regression (16) or (19).

    Biased under output noise (φ is correlated with v); see :func:`noise_compensated_ls`.
    With ``ic`` the initial pseudo-state x(0) is estimated too (``f`` from ``prefilter(…,
    ic=True)``).

    Parameters
    ----------
    f : Filtered
        The prefiltered regression (:func:`fid.prefilter.prefilter`): target z and regressors
        Φ of (16) (``svf``) or (19) (``gpmf``).
    ic : bool, optional
        Also estimate x(0) from the free-response columns; ``f`` must have been made with
        ``ic=True``.
    y0 : bool, optional
        Also estimate the rest level of y (``f`` made with ``offsets=True``); see
        :func:`_offsets_ls`.
    u0 : bool or tuple of bool, optional
        Also estimate the first input's rest level (True), or those flagged, one flag per
        input (:func:`_input_levels_ls`).

    Returns
    -------
    Estimate
        ``method="ls"``: θ, its covariance σ̂²(ΦᵀΦ)⁻¹ with σ̂² = ‖r‖²/(N − p), the physical a, b
        by (26)/(27), the condition number of the equilibrated ΦᵀΦ, and x0 with ``ic``.

    Raises
    ------
    IdentifiabilityError
        Fewer samples than parameters, or a rank-deficient regression.
    """
    flags = level_inputs(u0, f.structure.n_inputs)
    if not only_first(flags):  # another input's level: the general reading
        return _input_levels_ls(f, ic=ic, y0=y0, flags=flags)
    u0 = flags[0]
    if y0 or u0:
        return _offsets_ls(f, ic=ic, y0=y0, u0=u0)
    phi, z = f.design(ic)
    theta, resid, sigma2, cov, cond = solve_ls(phi, z, "ls")
    if not ic:
        return make_estimate(f, "ls", theta, resid, sigma2, cov, cond, False)
    k = f.structure.n_params
    e = make_estimate(f, "ls", theta[:k], resid, sigma2, cov[:k, :k], cond, False)
    names = e.theta_names + tuple(f"x0_{i}" for i in range(1, f.structure.n + 1))
    return replace(e, theta=theta, theta_names=names, cov=cov, x0=theta[k:])


def _offsets_ls(f: Filtered, *, ic: bool, y0: bool, u0: bool) -> Estimate:
    """ls with rest levels: y = y0 + N/D (u − u0) (+ the free response of x(0)).

    The level columns s^{kα−1}/F get free coefficients (:func:`level_basis`, exact and linear)
    and the levels, x(0) and (for a step test) b are read off them (:func:`map_levels`); x(0)
    with both levels is refused (only y0·a_n − u0·b_m is determined). Standard errors by the
    delta method.
    """
    if f.ic_cols is None or f.step_col is None:
        raise ValueError("prefilter was run without offsets=True")
    if u0 and f.step_u_cols and f.step_u_cols[0] is not None:
        return _delayed_level_ls(f, ic=ic, y0=y0)
    n, m = f.structure.n, f.structure.m
    k0 = f.structure.n_params  # [a; b; b of the other inputs]; the levels are y0 and u1's u0
    phi, z = f.design(False)
    basis = np.column_stack([f.step_col, f.ic_cols[:, ::-1]])  # s^{kα−1}/F, k = 0 … n
    if f.rows is not None:
        basis = basis[f.rows]
    flags = dict(ic=ic, y0=y0, u0=u0)
    keep, U = level_basis(basis, phi[:, n + m - 1], n, m, **flags)
    theta, resid, sigma2, cov, cond = solve_ls(np.hstack([phi, basis[:, keep]]), z, "ls")

    def levels(th):
        a, b, _ = to_physical(f, th[:k0])
        b, x0, yy, uu = map_levels(a, b, th[k0:], keep, n, m, U=U, **flags)
        out = [th[:n], b, th[n + m : k0], x0, [yy] if y0 else [], [uu] if u0 else []]
        return np.concatenate([np.asarray(v, dtype=float) for v in out])

    g, cov_g = delta_method(levels, theta, cov)
    e = make_estimate(f, "ls", g[:k0], resid, sigma2, cov_g[:k0, :k0], cond, False)
    names = e.theta_names
    if ic:
        names += tuple(f"x0_{i}" for i in range(1, n + 1))
    names += (("y0",) if y0 else ()) + (("u0",) if u0 else ())
    at = k0 + (n if ic else 0)
    return replace(
        e,
        theta=g,
        theta_names=names,
        cov=cov_g,
        x0=g[k0 : k0 + n] if ic else None,
        y0=float(g[at]) if y0 else None,
        u0=float(g[at + (1 if y0 else 0)]) if u0 else None,
    )


def _delayed_level_ls(f: Filtered, *, ic: bool, y0: bool) -> Estimate:
    """ls with u0 estimated and the input delayed by τ > 0: y = y0 + N/D e^{−τp}(u − u0).

    u0's term −u0·N(p)[H(t − τ)]/F is delayed and y0's y0·D(p)[H]/F is not, so each has its
    own columns with free coefficients (exact and linear): d_k = −u0·N_k on the delayed unit
    step's u columns (``Filtered.step_u_cols``), c_k = y0·D_k on s^{kα−1}/F, k = 0 … n. Then
    y0 = c_n (D_n = 1) and u0 = −(N·d)/(N·N). Without x(0) only (x(0) with a level: refused).
    """
    if ic:
        raise IdentifiabilityError(
            "with x(0) estimated, u0 is not estimated with a dead time: give u0 as a value or "
            "first, or --ic off"
        )
    n, m = f.structure.n, f.structure.m
    k0 = f.structure.n_params
    phi, z = f.design(False)
    su, step, ic_cols = f.step_u_cols[0], f.step_col, f.ic_cols
    assert su is not None and step is not None and ic_cols is not None
    cols = [su]
    if y0:
        cols.append(np.column_stack([step, ic_cols[:, ::-1]]))  # s^{kα−1}/F
    lev = np.hstack(cols)
    if f.rows is not None:
        lev = lev[f.rows]
    theta, resid, sigma2, cov, cond = solve_ls(np.hstack([phi, lev]), z, "ls")

    def levels(th):
        a, b, _ = to_physical(f, th[:k0])
        d = th[k0 : k0 + m]
        N = np.asarray(b, dtype=float)
        uu = -float(N @ d) / float(N @ N)
        out = [th[:n], b, th[n + m : k0]]
        if y0:
            out.append([th[k0 + m + n]])  # c_n: y0·D_n, D_n = 1
        out.append([uu])
        return np.concatenate([np.asarray(v, dtype=float) for v in out])

    g, cov_g = delta_method(levels, theta, cov)
    e = make_estimate(f, "ls", g[:k0], resid, sigma2, cov_g[:k0, :k0], cond, False)
    names = e.theta_names + (("y0",) if y0 else ()) + ("u0",)
    return replace(
        e,
        theta=g,
        theta_names=names,
        cov=cov_g,
        y0=float(g[k0]) if y0 else None,
        u0=float(g[-1]),
    )


def _input_levels_ls(f: Filtered, *, ic: bool, y0: bool, flags) -> Estimate:
    """ls with the rest levels of several inputs (or of one other than the first):
    y = y0 + Σ N_i/D e^{−τ_i p}(u_i − u0_i).

    The undelayed levels (and y0) share the columns s^{kα−1}/F, each delayed group of inputs
    has its dead time's step columns (``Filtered.step_u_cols``), every column a free
    coefficient (exact and linear); the levels are then solved from them with the physical
    a, b (:func:`~fid.estimate._levels.solve_levels`), errors by the delta method. Without x(0)
    and with levels the data determine apart only (:func:`~fid.estimate._levels.check_levels`).
    """
    if f.ic_cols is None or f.step_col is None or not f.step_u_cols:
        raise ValueError("prefilter was run without offsets=True")
    st = f.structure
    n, ms, k0 = st.n, st.ms, st.n_params
    delays = f.delays or (0.0,) * st.n_inputs
    check_levels(st, flags, delays, ic=ic, y0=y0)
    groups = delay_groups(flags, delays)
    g0 = groups[0] if groups and delays[groups[0][0]] == 0.0 else []
    delayed = groups[1:] if g0 else groups
    phi, z = f.design(False)
    basis = np.column_stack([f.step_col, f.ic_cols[:, ::-1]])  # s^{kα−1}/F, k = 0 … n
    keep0 = list(range(n + 1)) if y0 else list(range(max((ms[i] for i in g0), default=0)))
    cols = [basis[:, keep0]]
    for g in delayed:  # the widest numerator's columns span the others' (λ^{m−1} … λ^0)
        widest = max(g, key=lambda i: ms[i])
        su = f.step_u_cols[widest]
        assert su is not None
        cols.append(su)
    lev = np.hstack(cols)
    if f.rows is not None:
        lev = lev[f.rows]
    theta, resid, sigma2, cov, cond = solve_ls(np.hstack([phi, lev]), z, "ls")
    widths = [ms[max(g, key=lambda i: ms[i])] for g in delayed]

    def levels(th):
        a, b, _ = to_physical(f, th[:k0])
        b_all = np.concatenate([b, th[n + st.m : k0]])
        bs = np.split(b_all, np.cumsum(ms)[:-1])
        at = k0 + len(keep0)
        ds = []
        for w in widths:
            ds.append(th[at : at + w])
            at += w
        yy, uu = solve_levels(a, bs, flags, delays, th[k0 : k0 + len(keep0)], keep0, ds, y0=y0)
        out = [th[:n], b_all, [yy] if y0 else [], uu]
        return np.concatenate([np.asarray(v, dtype=float) for v in out])

    g, cov_g = delta_method(levels, theta, cov)
    e = make_estimate(f, "ls", g[:k0], resid, sigma2, cov_g[:k0, :k0], cond, False)
    names = e.theta_names + (("y0",) if y0 else ()) + level_names(flags)
    return replace(
        e,
        theta=g,
        theta_names=names,
        cov=cov_g,
        y0=float(g[k0]) if y0 else None,
        u0=float(g[names.index("u0")]) if flags[0] else None,
    )


def noise_compensated_ls(
    f: Filtered, *, tol: float = 1e-8, max_iter: int = 20, start: Estimate | None = None
) -> Estimate:
    """Noise-compensated least squares (22)-(24) in batch form.

    Start from LS; then repeat: v̂ = z - Φ̂θ̂ (the residual of the current model, (23) at the same
    sample), filter v̂ with the exact filter into p^{kα}v̂/F, re-estimate θ = [·; b; c] from
    [Φ, V̂] (24); stop when ‖Δθ‖ ≤ tol·‖θ‖ (``converged``), after ``max_iter`` iterations, or
    when it has stalled: the smallest relative step of the model part of θ (without the noise
    coefficients, which swing by tens of %) not beaten in ``NCLS_PATIENCE`` iterations (a
    contracting iteration beats it every time; the estimate's notes say so, ``n_iter`` counts
    the iterations run). This is the fractional, continuous-time analogue of extended least
    squares.

    Parameters
    ----------
    f : Filtered
        The prefiltered regression, with the exact kernels that filter v̂.
    tol : float, optional
        Relative step ‖Δθ‖/‖θ‖ below which the iteration has converged.
    max_iter : int, optional
        Largest number of re-estimations.
    start : Estimate, optional
        :func:`least_squares` on this very ``f`` (no x(0), no levels): its θ and residuals are
        the iteration's start, bit for bit what it would compute (used when they do not fit
        ``f``'s regressors).

    Returns
    -------
    Estimate
        ``method="nc-ls"``: θ = [·; b; c] with the noise coefficients c (``c``, ``std_c``),
        ``n_iter`` and ``converged``; a note when it did not converge.

    Raises
    ------
    IdentifiabilityError
        Fewer samples than parameters, or a rank-deficient regression.
    """
    phi = f.regressors
    z = np.asarray(f.target)
    fits = (
        start is not None
        and start.method == "ls"
        and start.x0 is None
        and start.theta.shape == (phi.shape[1],)
        and start.residuals is not None
        and start.residuals.shape == z.shape
    )
    if fits:
        theta, resid = np.asarray(start.theta), np.asarray(start.residuals)  # type: ignore[union-attr]
    else:
        theta, resid, *_ = solve_ls(phi, z, "nc-ls")
    n = f.structure.n
    k0 = phi.shape[1]
    conv = noise_convolver(f)
    # The iterations solve equilibrated normal equations (ΦᵀΦ is fixed, only the v̂ blocks
    # change); the final estimate, its residuals and covariance come from an exact lstsq.
    G00 = phi.T @ phi
    b0 = phi.T @ z
    prev = np.concatenate([theta, np.zeros(n)])
    converged, n_iter, step = False, 0, np.inf
    best, best_at, stalled, rel = np.inf, 0, False, np.inf
    prev_model = theta
    for n_iter in range(1, max_iter + 1):  # noqa: B007 (n_iter is reported after the loop)
        vcols = conv(resid)
        G = np.empty((k0 + n, k0 + n))
        G[:k0, :k0] = G00
        G[:k0, k0:] = phi.T @ vcols
        G[k0:, :k0] = G[:k0, k0:].T
        G[k0:, k0:] = vcols.T @ vcols
        rhs = np.concatenate([b0, vcols.T @ z])
        d = 1.0 / np.sqrt(np.diag(G))
        theta = d * np.linalg.solve(G * d[:, None] * d[None, :], rhs * d)
        resid = z - phi @ theta[:k0] - vcols @ theta[k0:]
        step = float(np.linalg.norm(theta - prev))
        prev = theta
        rel = step / float(np.linalg.norm(theta))
        if rel <= tol:
            converged = True
            break
        model = float(np.linalg.norm(theta[:k0] - prev_model) / np.linalg.norm(theta[:k0]))
        prev_model = theta[:k0]
        if model < best:
            best, best_at = model, n_iter
        elif n_iter - best_at >= NCLS_PATIENCE:
            stalled = True
            break
    theta, resid, sigma2, cov, cond = solve_ls([phi, vcols], z, "nc-ls")
    notes: tuple[str, ...]
    if converged:
        notes = ()
    elif stalled:
        notes = (
            f"nc-ls did not converge: stopped after {n_iter} iterations, its step no longer "
            f"shrinking (smallest relative step of a, b {best:.2g} at iteration {best_at}, not "
            f"beaten in {NCLS_PATIENCE}); the estimate is the last iterate",
        )
    else:
        notes = (
            f"nc-ls did not converge in {max_iter} iterations (last relative step "
            f"{rel:.2g}); the estimate is the last iterate",
        )
    return make_estimate(
        f,
        "nc-ls",
        theta,
        resid,
        sigma2,
        cov,
        cond,
        True,
        n_iter=n_iter,
        converged=converged,
        notes=notes,
    )
