"""Simplified refined instrumental variables (SRIVC) for commensurate fractional models.

Young & Jakeman's SRIVC, extended to fractional models by Victor, Malti, Garnier & Oustaloup
(Automatica 49(4), 2013): with the current estimate Â, N̂ prefilter u and y by 1/Â(p^α),

    p^{nα}y/Â = -Σ a_i p^{(n-i)α}y/Â + Σ b_j p^{(m-j)α}u/Â (+ Σ x0_i p^{(n-i)α}s^{α-1}/Â) + e,

take as instruments the same columns built from the noise-free model output x̂ = N̂/Â u
(+ its free response) instead of y, solve, repeat. At convergence the equation error is the
output error, so the estimate is consistent under white output noise and needs no noise model.
The filters are the exact Mittag-Leffler ones used everywhere else (u held or linear, y linear).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import IdentifiabilityError, SpecError
from ..fractional import FilterBank, free_response_columns, stability_margin
from ..types import Estimate, Grid, ModelStructure
from ._common import (
    COND_LIMIT,
    column_norms,
    delta_method,
    level_basis,
    map_levels,
    model_estimate,
)
from ._levels import check_levels, level_inputs, level_names, only_first, start_levels
from ._noise import (
    NOISE_SELECT,
    NOISE_STEP,
    coloured_covariance,
    covariance_note,
    fit_arma,
    noise_orders,
    noise_text,
    select_arma,
    whiten,
)

__all__ = ["model_names", "srivc", "stabilise"]


def model_names(
    structure: ModelStructure, ic: bool, *, y0: bool = False, u0: bool | tuple[bool, ...] = False
) -> tuple[str, ...]:
    """The names of θ = [a; b; (x0); (y0); (u0, u0_u2 …)] (``u0``: True for the first
    input's level, or one flag per input)."""
    names = structure.param_names()
    if ic:
        names += [f"x0_{i}" for i in range(1, structure.n + 1)]
    levels = level_names(level_inputs(u0, structure.n_inputs))
    return tuple(names) + (("y0",) if y0 else ()) + levels


def stabilise(a: np.ndarray, alpha: float) -> tuple[np.ndarray, bool]:
    """Mirror unstable roots λ of 1 + a1 λ^{n-1} + … across the imaginary axis (λ → -λ̄).

    A root with |arg λ| ≤ απ/2 lands at |arg| ≥ π/2 > απ/2 (Matignon-stable); returns the new
    coefficients and whether anything moved.

    Parameters
    ----------
    a : array_like
        Denominator coefficients a1…an of 1 + a1 λ^{n-1} + … + an … in λ = s^α (monic, the
        leading 1 left out).
    alpha : float
        The commensurate order α.

    Returns
    -------
    a : numpy.ndarray
        The coefficients with every unstable root mirrored (unchanged when all are stable).
    moved : bool
        Whether any root was mirrored.
    """
    den = np.concatenate([[1.0], np.asarray(a, dtype=float)])
    margin, _ = stability_margin(den, alpha)
    if margin > 0:
        return np.asarray(a, dtype=float), False
    r = np.roots(den)
    bad = np.abs(np.angle(r)) <= alpha * np.pi / 2 + 1e-9
    r = np.where(bad, -np.conj(r), r)
    r = np.where(np.abs(r) == 0, -1e-6, r)  # a root at 0 has no mirror image
    return np.real(np.poly(r))[1:], True


def _bank_rows(n: int, *bs: np.ndarray) -> np.ndarray:
    """Numerators λ^n … λ^0 and N̂_i(λ) of every input over Â, degree n."""
    rows = np.zeros((n + 1 + len(bs), n + 1))
    for i, k in enumerate(range(n, -1, -1)):
        rows[i, n - k] = 1.0
    for i, b in enumerate(bs):
        rows[n + 1 + i, n + 1 - b.size :] = b
    return rows


def _split_b(b: np.ndarray, ms) -> list[np.ndarray]:
    """[b_1; b_2; …] (concatenated in input order) → one numerator per input."""
    out, k = [], 0
    for m in ms:
        out.append(b[k : k + m])
        k += m
    return out


def _iv_solve(Phi, Z, z, what):
    """θ with Zᵀ(z - Φθ) = 0, columns equilibrated; cond of the equilibrated ZᵀΦ."""
    norms = column_norms(Phi)
    znorm = column_norms(Z)
    norms[norms == 0] = 1.0
    znorm[znorm == 0] = 1.0
    # equilibrated ZᵀΦ scaled after the product: no (N, p) copies of Z and Φ
    M = (Z.T @ Phi) / np.outer(znorm, norms)
    s = np.linalg.svd(M, compute_uv=False)
    cond = float(np.inf if s[-1] == 0 else s[0] / s[-1])
    if not cond**2 < COND_LIMIT:
        raise IdentifiabilityError(
            f"the {what} instrument matrix is singular (condition number {cond:.3g}): the input "
            "does not excite the model, or n/m are too high; use a richer input or lower n/m"
        )
    theta = np.linalg.solve(M, (Z.T @ z) / znorm) / norms
    return theta, cond**2


def _iv_cov(Z: np.ndarray, sigma2: float) -> np.ndarray:
    """σ̂²(ZᵀZ)⁻¹, columns equilibrated."""
    norms = column_norms(Z)
    norms[norms == 0] = 1.0
    scale = np.outer(norms, norms)
    return sigma2 * np.linalg.inv((Z.T @ Z) / scale) / scale


# converged when every parameter moves by less than this fraction of its standard error
STD_TOL = 1e-3


def srivc(
    grid: Grid,
    structure: ModelStructure,
    a0,
    b0,
    *,
    x0_start=None,
    ic: bool = False,
    y0: bool = False,
    u0: bool | tuple[bool, ...] = False,
    offsets_start=(None, None),
    tol: float = 1e-9,
    max_iter: int = 30,
    method: str = "srivc",
    noise="white",
) -> Estimate:
    """SRIVC from the start (a0, b0[, x0_start]), typically the ``ls`` estimate.

    Iterates until the relative change of θ is below ``tol``, or every parameter moves by less
    than ``STD_TOL`` of its standard error, or ``max_iter`` iterations (``converged`` says
    which). An unstable start or iterate has its unstable roots mirrored
    (noted). The covariance is the asymptotic IV one, σ̂²(ZᵀZ)⁻¹ with Z the instruments and σ̂²
    the variance of the output error.

    Parameters
    ----------
    grid : Grid
        u and y on the filters' uniform grid.
    structure : ModelStructure
        α, n, m.
    a0, b0 : array_like
        The starting denominator (n,) and numerator (m,) coefficients, e.g. the ls estimate's;
        an unstable start is mirrored stable. With several inputs ``b0`` holds every input's
        numerator in order (``Estimate.b_all``), Σ m_i entries.
    x0_start : array_like, optional
        The starting x(0), shape (n,), used with ``ic`` (zeros when None).
    ic : bool, optional
        Estimate the initial pseudo-state x(0) too.
    y0, u0 : bool, optional
        Estimate the rest level of y / u too (y = y0 + N/D (u − u0)): u and y less the current
        levels are filtered, and the columns s^{kα−1}/Â (k = 0 … n, each its own instrument)
        carry the levels' correction with free coefficients, read off by
        :func:`~fid.estimate._common.map_levels` (exact and linear; delta-method errors). y0
        alone (no u0, no x(0)) has one column, the unit step: its correction Δy0·D(p)H/Â is
        Δy0·H at the fixed point D = Â (exact there; free coefficients would also span a
        delayed step input's columns). ``u0`` may flag each input's level (a tuple): the
        levels of other inputs than the first (and of several) are the one-column kind too,
        Δu0_i times the current model's response N̂_i/Â to a unit step at t0 + τ_i, without
        x(0) (:func:`~fid.estimate._levels.check_levels`).
    offsets_start : (float or None or tuple, float or None)
        The starting (u0, y0) (0 when None); u0 the first input's, or one per input.
    tol : float, optional
        Relative change of θ below which the iteration has converged.
    max_iter : int, optional
        Largest number of iterations.
    method : str, optional
        The name the estimate carries (and its messages use).
    noise : str or (int, int), optional
        ``white`` (SRIVC), or a discrete ARMA noise model at the samples, refined with the
        plant (RIVC: every iteration fits it to the output error and whitens the prefiltered
        equation by D̂/Ĉ): ``auto`` (p ≤ 4, q ≤ 2 by BIC) or the orders (p, q). Needs uniform
        sampling. With ``grid.instruments`` (a closed-loop log's reference shares, see
        :class:`~fid.types.Grid`) the instruments are built from them instead of u: the
        closed-loop SRIVC/RIVC.

    Returns
    -------
    Estimate
        θ = [a; b; (x0); (y0); (u0)] with the IV covariance, ``n_iter``, ``converged`` and
        notes.

    Raises
    ------
    IdentifiabilityError
        Fewer samples than parameters, or a singular instrument matrix.
    """
    n, alpha = structure.n, structure.alpha
    N = grid.n_samples
    names = model_names(structure, ic, y0=y0, u0=u0)
    p = len(names)
    if N <= p:
        raise IdentifiabilityError(
            f"{method} needs more samples than parameters: {N} samples for {p} parameters"
        )
    y = np.asarray(grid.y)
    ms = structure.ms
    orders = noise_orders(noise)
    if orders != "white" and grid.rows is not None:
        raise SpecError(
            f"{method}: a noise model (--noise {noise_text(noise)}) needs uniform sampling; "
            "this log is not (resample it: --resample DT for an MCAP log)"
        )
    noise = None  # the fitted noise model (RIVC), None while white
    settled = False  # --noise auto: the orders chosen for good
    # closed loop with a reference: the regressors from u and y as always, the instruments
    # from r's share of each input û_i and the model's response x̂ to it — the closed-loop
    # SRIVC/RIVC (Gilson & Van den Hof 2005): uncorrelated with the noise u carries back
    shares = grid.instruments
    if grid.n_inputs != len(ms):
        raise IdentifiabilityError(
            f"{method}: the model has {len(ms)} inputs and the data {grid.n_inputs}"
        )
    a = np.asarray(a0, dtype=float)
    b = np.asarray(b0, dtype=float)
    nb = sum(ms)
    x0 = np.zeros(n) if x0_start is None or not ic else np.asarray(x0_start, dtype=float)
    flags_in = level_inputs(u0, len(ms))
    general = not only_first(flags_in)  # another input's level: one column per level
    if general:
        check_levels(structure, flags_in, grid.delays, ic=ic, y0=y0)
    u0 = flags_in[0]
    which = [i for i, f in enumerate(flags_in) if f]
    u0_hats = list(start_levels(offsets_start[0], len(ms)))
    y0_hat = 0.0 if offsets_start[1] is None else float(offsets_start[1])
    offsets = ([y0_hat] if y0 else []) + [u0_hats[i] for i in which]
    levels = y0 or bool(which)
    flags = dict(ic=ic, y0=y0, u0=u0)
    notes: list[str] = []
    a, moved = stabilise(a, alpha)
    if moved:
        notes.append(
            f"{method}: the starting estimate was unstable; its unstable roots were mirrored"
        )
    theta_prev = np.concatenate([a, b, x0 if ic else [], offsets])
    converged, step = False, np.inf
    fy = fu = fx = Phi = Z = z = x_hat = None
    for it in range(1, max_iter + 1):
        # the last iteration's columns (and z, x̂: views of them) freed first
        fy = fu = fx = Phi = Z = z = x_hat = None  # noqa: F841
        den = np.concatenate([[1.0], a])
        bank = FilterBank(
            _bank_rows(n, *_split_b(b, ms)), den, alpha, grid.dt, grid.n_grid, keep_kernels=False
        )
        # only the columns used: y through λ^n … λ^1 (the target and Φ's y part), each u_i
        # through λ^{m_i-1} … λ^0 and N̂_i (its share of the simulated output), x̂ through
        # λ^{n-1} … λ^0. With rest levels, the data less the current levels: the level
        # columns then carry only the correction (exact either way)
        fus: list[np.ndarray] = []
        zus: list[np.ndarray] = []  # the instruments' input columns: from û_i with a reference
        x_u = np.zeros(grid.n_grid)  # the model's output from u (the output error's)
        x_hat = np.zeros(grid.n_grid)  # from û with a reference (the instruments'), else x_u
        u_first = None
        for i, (ui, how, mi) in enumerate(zip(grid.inputs, grid.intersamples, ms, strict=True)):
            cols = list(range(n + 1 - mi, n + 1)) + [n + 1 + i]
            fu = bank.apply(  # each input its own τ_i, less its rest level when estimated
                ui - u0_hats[i] if flags_in[i] else ui, how, cols, delay=grid.delays[i]
            )
            fus.append(fu[:, :mi])
            x_u = x_u + fu[:, mi]
            if i == 0:
                u_first = fu[:, mi - 1]  # u/Â: a step test's u columns are U·s^{kα−1}/Â
            if shares is not None:  # closed loop: instruments from r's share of u_i only
                si = shares[i]
                fz = bank.apply(si - u0_hats[i] if flags_in[i] else si, how, cols,
                                delay=grid.delays[i])  # fmt: skip
                zus.append(fz[:, :mi])
                x_hat = x_hat + fz[:, mi]
        if shares is None:
            zus, x_hat = fus, x_u
        bank.release_spectra("zoh")  # the held inputs done: one set of kernel FFTs at a time
        y_in = y - y0_hat if y0 else y
        fy = bank.apply(y_in, "foh", slice(0, n + 1))
        cols_ic = None
        if ic or levels:
            cols_ic = free_response_columns(bank.poles, alpha, grid.dt, grid.n_grid, n)
            if ic:
                free = cols_ic @ x0
                x_hat = x_hat + free
                x_u = x_u + free if shares is not None else x_hat
        basis, keep, U = None, [], None
        delayed_u0 = u0 and not ic and grid.delays[0] > 0
        y0_only = y0 and not (u0 or ic) and not general
        one_column = delayed_u0 or y0_only or general  # each level one correction column
        if general:
            # every estimated input's correction −Δu0_i·N_i(p)[H(t − τ_i)]/Â is, at the fixed
            # point, Δu0_i times the current model's response N̂_i/Â to a unit step at t0 + τ_i
            # (check_levels: these columns are independent); y0's the unit step, as below
            ones = np.ones(grid.n_grid)
            steps = [
                -bank.apply(ones, grid.intersamples[i], [n + 1 + i], delay=grid.delays[i])[:, 0]
                for i in which
            ]
            basis = np.column_stack(([ones] if y0 else []) + steps)
            keep = list(range(basis.shape[1]))
        elif delayed_u0:
            # u0 with a dead time: its correction −Δu0·N(p)[H(t − τ)]/Â is, at the fixed point
            # N = N̂, D = Â, Δu0 times the current model's response to a unit step at t0 + τ
            # (one column, delayed; y0's, when estimated too, the unit step as below)
            ones = np.ones(grid.n_grid)
            step_u = -bank.apply(ones, grid.intersamples[0], [n + 1], delay=grid.delays[0])[:, 0]
            basis = np.column_stack([ones, step_u]) if y0 else step_u[:, None]
            keep = list(range(basis.shape[1]))
        elif y0_only:
            # y0 alone: its correction Δy0 enters as Δy0·D(p)[H]/Â, n + 1 columns whose
            # coefficients Δy0·D_k are bilinear; with D = Â (the fixed point, and Δy0 → 0 at
            # it, so the difference is second order) that is Δy0·H, one column: the unit step.
            # Free coefficients would span the delayed step's columns too (a step at t0
            # with a dead time: nearly one space at small τ, srivc singular)
            basis, keep = np.ones((grid.n_grid, 1)), [0]
        elif levels and cols_ic is not None and u_first is not None:
            # s^{kα−1}/Â, k = 0 … n: the level (and x(0)) columns, each its own instrument
            basis = np.column_stack([bank.step[:, n] + bank.direct[n], cols_ic[:, ::-1]])
            keep, U = level_basis(grid.at_samples(basis), grid.at_samples(u_first), n, ms[0],
                                  **flags)  # fmt: skip
        fx = bank.apply(np.asarray(x_hat), "foh", slice(1, n + 1))
        del bank  # its kernel FFTs: freed before the solve's (N, p) arrays
        z = fy[:, 0]
        phi_cols = [-fy[:, 1 : n + 1], *fus]
        z_cols = [-fx, *zus]
        if basis is not None:
            phi_cols.append(basis[:, keep])
            z_cols.append(basis[:, keep])
        elif cols_ic is not None:
            phi_cols.append(cols_ic)
            z_cols.append(cols_ic)
        Phi, Z = np.hstack(phi_cols), np.hstack(z_cols)
        del phi_cols, z_cols  # they hold -fy, -fx and views of fu
        if grid.rows is not None:
            Phi, Z, z = Phi[grid.rows], Z[grid.rows], z[grid.rows]
        if orders != "white":
            # RIVC: the current model's output error → its ARMA model → D̂/Ĉ on every column
            # (the equation z = Φθ + v filtered exactly, the instruments alike); BIC picks
            # the orders until two iterations (from the NOISE_SELECT-th on) agree on them
            # with the plant already moving by less than NOISE_STEP
            xi = y_in - x_u
            if orders == "auto" and not settled:  # orders by BIC, HR's coefficients only
                previous = None if noise is None else noise.order
                noise = select_arma(xi, refine=False)
                # the model's error gone from ξ first: early iterations' ξ still carries it
                settled = it >= NOISE_SELECT and noise.order == previous and step < NOISE_STEP
            elif orders == "auto":  # refined by prediction error from the last iteration's
                noise = fit_arma(xi, *noise.order, chosen="bic", start=noise)
            else:
                noise = fit_arma(xi, *orders, start=noise)
            Phi, Z, z = whiten(noise, Phi), whiten(noise, Z), whiten(noise, z)
        theta, cond = _iv_solve(Phi, Z, z, method)
        resid = z - Phi @ theta
        sigma2 = float(resid @ resid / (N - Phi.shape[1]))  # the columns solved for
        cov = _iv_cov(Z, sigma2)
        theta_raw = theta
        to_physical: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
        if one_column:  # [a; b; (Δy0); (Δu0 …)] → [a; b; (y0); (u0 …)]
            at = np.array(([y0_hat] if y0 else []) + [u0_hats[i] for i in which])

            def shifted(th, cv, at=at):
                th = th.copy()
                th[nb + n :] += at
                return th, cv

            to_physical = shifted
        elif levels:  # [a; b; c] → [a; b; (x0); (y0); (u0)]
            m = ms[0]

            def physical(th, keep=keep, U=U, at=(y0_hat, u0_hats[0]), m=m):
                # the other inputs' b (th[n + m : n + nb]) pass through; the level is y's
                b_, x0_, yy, uu = map_levels(th[:n], th[n : n + m], th[n + nb :], keep, n, m,
                                             U=U, **flags)  # fmt: skip
                out = [th[:n], b_, th[n + m : n + nb], x0_, [at[0] + yy] if y0 else [],
                       [at[1] + uu] if u0 else []]  # fmt: skip
                return np.concatenate([np.asarray(v, dtype=float) for v in out])

            def mapped(th, cv, physical=physical):
                return delta_method(physical, th, cv)

            to_physical = mapped
        else:

            def unchanged(th, cv):
                return th, cv

            to_physical = unchanged

        theta, cov = to_physical(theta_raw, cov)
        step = float(np.linalg.norm(theta - theta_prev) / max(float(np.linalg.norm(theta)), 1e-300))
        # a change far below the standard errors is converged too: on long records the
        # relative step stalls at the round-off of the long convolutions (~1e-9 at N = 1e6)
        std = np.sqrt(np.maximum(np.diag(cov), 1e-300))
        if np.max(np.abs(theta - theta_prev) / std) <= STD_TOL:
            step = min(step, tol)
        theta_prev = theta
        a_new = theta[:n]
        b, x0 = theta[n : n + nb], (theta[n + nb : 2 * n + nb] if ic else x0)
        k = n + nb + (n if ic else 0)
        if y0:
            y0_hat, k = float(theta[k]), k + 1
        for j, i in enumerate(which):
            u0_hats[i] = float(theta[k + j])
        a, moved = stabilise(a_new, alpha)
        if moved:
            notes.append(
                f"{method}: iteration {it} gave an unstable denominator; its unstable roots were "
                "mirrored for the next prefilter"
            )
        if step <= tol:
            converged = not moved
            break
    if not converged:
        notes.append(
            f"{method} did not converge in {it} iterations (last relative step {step:.2g}); "
            "the estimate is the last iterate — try a richer input, a longer record or lower n/m"
        )
    # residuals the whiteness test rejects: the sandwich over their AR model, mapped as θ was
    # (with a noise model: of the whitened residuals, which it should have made white)
    covariance = "white" if noise is None or noise.order == (0, 0) else f"noise model {noise.label}"
    cov_c, ar = coloured_covariance(Phi, Z, resid, uniform=grid.rows is None)
    if cov_c is not None and ar is not None:
        _, cov = to_physical(theta_raw, cov_c)
        if noise is None:
            covariance, noise = f"coloured {ar.label}", ar
        else:
            covariance += f", coloured {ar.label} left"
        notes.append(covariance_note(method, ar))
    if shares is not None and grid.instruments_note:
        notes.append(f"{method}: {grid.instruments_note}")
    return model_estimate(
        method,
        structure,
        theta,
        names,
        cov,
        sigma2,
        resid,
        cond,
        ic=ic,
        n_iter=it,
        converged=converged,
        notes=tuple(dict.fromkeys(notes)),
        delays=grid.delays,
        covariance=covariance,
        noise=noise,
    )
