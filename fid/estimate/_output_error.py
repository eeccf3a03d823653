"""Output-error refinement: least squares on y - ŷ(θ), ŷ simulated exactly, analytic sensitivities.

ŷ = N(p^α)/D(p^α) u (+ Σ x0_i p^{(n-i)α}/D s^{α-1}); its sensitivities are filters too:
∂ŷ/∂b_j = p^{(m-j)α}/D u, ∂ŷ/∂x0_i = p^{(n-i)α}/D s^{α-1}, and ∂ŷ/∂a_i = -p^{(n-i)α}/D ŷ,
computed exactly over D² (double roots: Prabhakar kernels). A direct term (m = n + 1) is the
b1 of p^{nα}/D u, a biproper column (1 + (λ^n − D)/D: u itself plus a strictly proper part);
p^{(n-i)α}N/D² stays strictly proper. ∂ŷ/∂α (when α is estimated) is a
second-order difference in α of the exact simulation; ∂ŷ/∂τ (a dead time τ estimated) is
−N/D u̇ delayed by τ, exact (``FilterBank.rate``). The optimiser is scipy's trust-region
reflective least squares (α bounded to (0, 1], τ to [0, the record)).
"""

from __future__ import annotations

import numpy as np

from ..errors import IdentifiabilityError, SpecError
from ..fractional import (
    FilterBank,
    PoleSet,
    free_response_columns,
    powers,
    rational_response,
    stability_margin,
)
from ..types import Estimate, Grid, ModelStructure, NoiseModel
from ._common import column_norms, model_estimate
from ._levels import check_levels, level_inputs, only_first, start_levels
from ._noise import (
    coloured_covariance,
    covariance_note,
    fit_arma,
    noise_orders,
    noise_text,
    select_arma,
    whiten,
)
from ._refined import model_names

__all__ = ["ALPHA_MIN", "OE_MAX_NFEV", "OutputErrorModel", "output_error"]

# lower bound of α in the joint refinement and the α search
ALPHA_MIN = 0.05
#: oe's model evaluations unless told otherwise (its trust-region solver's max_nfev)
OE_MAX_NFEV = 60
#: Box–Jenkins (``noise``): at most this many rounds of noise model then plant, ending when the
#: plant moves by less than BJ_TOL of its standard errors
BJ_ROUNDS, BJ_TOL = 6, 1e-2
_DALPHA = 1e-5  # step of the α difference: truncation ~δ² and round-off ~1e-16/δ both ≲ 1e-10


class OutputErrorModel:
    """ŷ(θ) and ∂ŷ/∂θ on a grid for one structure; θ = [a; b; (x0); (y0); (u0); (α); (τ)], τ
    the dead time of u (``grid.delay`` when it is not free).

    With the rest levels, ŷ = y0 + Σ N_i/D e^{-τ_i p}(u_i − u0_i) (+ free response):
    ∂ŷ/∂y0 = 1 and ∂ŷ/∂u0_i = −(N_i/D applied to a unit step at t0 + τ_i), input i's delayed
    step response (``u0``: True for the first input's level, or one flag per input).
    """

    def __init__(
        self,
        grid: Grid,
        structure: ModelStructure,
        *,
        ic: bool,
        alpha_free: bool,
        delay_free: bool = False,
        y0: bool = False,
        u0: bool | tuple[bool, ...] = False,
    ):
        self.grid, self.st, self.ic, self.alpha_free = grid, structure, ic, alpha_free
        self.delay_free = delay_free
        self.level_flags = level_inputs(u0, structure.n_inputs)
        self.which = [i for i, f in enumerate(self.level_flags) if f]  # estimated levels
        self.fit_y0, self.fit_u0 = y0, bool(self.which)
        # free dead times: every input's (``delay`` the first's, ``delay_u{i}`` input i ≥ 2)
        self.n_delays = structure.n_inputs if delay_free else 0
        self.names = (
            model_names(structure, ic, y0=y0, u0=u0)
            + (("alpha",) if alpha_free else ())
            + delay_names(self.n_delays)
        )
        self.t = grid.dt * np.arange(grid.n_grid)
        self._last: tuple = (None, None)  # the optimiser asks for ŷ, then ∂ŷ/∂θ, at one θ

    def split(self, x):
        """(a, b, x0, (u0s, y0), α) with b every input's numerator concatenated (Σ m_i) and
        u0s every input's level (0 where it is not a parameter)."""
        n, k = self.st.n, self.st.n_params
        a, b = x[:n], x[n:k]
        x0 = x[k : k + n] if self.ic else None
        k += n if self.ic else 0
        y0 = float(x[k]) if self.fit_y0 else 0.0
        k += 1 if self.fit_y0 else 0
        u0s = [0.0] * self.st.n_inputs
        for i in self.which:
            u0s[i], k = float(x[k]), k + 1
        alpha = float(x[k]) if self.alpha_free else self.st.alpha  # α follows the levels
        return a, b, x0, (tuple(u0s), y0), alpha

    def delay(self, x) -> float:
        """The first input's τ of θ (the grid's when it is not a parameter)."""
        return self.delays(x)[0]

    def delays(self, x) -> tuple[float, ...]:
        """Every input's τ_i of θ (the grid's when they are not parameters)."""
        if not self.delay_free:
            return self.grid.delays
        return tuple(float(v) for v in x[x.size - self.n_delays :])

    def _numerators(self, b) -> list[np.ndarray]:
        out, k = [], 0
        for m in self.st.ms:
            out.append(b[k : k + m])
            k += m
        return out

    def stable(self, x) -> bool:
        a, *_, alpha = self.split(x)
        return stability_margin(np.concatenate([[1.0], a]), alpha)[0] > 0

    def _simulate(self, a, b, x0, levels, alpha, with_columns=False, delay=None):
        taus = self.grid.delays if delay is None else tuple(delay)  # one per input
        u0s, y0 = levels
        key = np.concatenate([a, b, [] if x0 is None else x0, u0s, [y0, alpha, *taus]]).tobytes()
        if self._last[0] == key:
            out = self._last[1]
        else:
            self._last = (None, None)  # the previous point's ŷ and columns: freed first
            n, g = self.st.n, self.grid
            top = max(self.st.ms)
            den = np.concatenate([[1.0], a])
            # λ^{m-1} … λ^0 over D, degree < n (λ^n/D too for a direct term: biproper)
            width = max(n, top)
            bank = FilterBank(powers(top - 1, width), den, alpha, g.dt, g.n_grid,
                              keep_kernels=False)  # fmt: skip
            # p^{kα}/D u_i, k = m_i-1 … 0, each input with its own inter-sample assumption and
            # dead time; each less its rest level u0_i
            ins = _less_levels(g.inputs, u0s)
            parts = [
                bank.apply(ui, how, slice(top - mi, top), delay=taus[i])
                for i, (ui, how, mi) in enumerate(zip(ins, g.intersamples, self.st.ms, strict=True))
            ]
            cols_u = parts[0] if len(parts) == 1 else np.hstack(parts)
            y = cols_u @ b + y0
            cols_x = None
            if x0 is not None:
                g = self.grid
                cols_x = free_response_columns(bank.poles, alpha, g.dt, g.n_grid, n)
                y = y + cols_x @ x0
            steps = []  # N_i/D applied to a unit step at t0 + τ_i, each estimated level's
            bs = self._numerators(b)
            for i in self.which:
                mi = self.st.ms[i]
                sl = slice(top - mi, top)
                if taus[i]:  # the step delayed by τ_i, exact like the input's columns
                    ones = np.ones(self.grid.n_grid)
                    how = self.grid.intersamples[i]
                    steps.append(bank.apply(ones, how, sl, delay=taus[i]) @ bs[i])
                else:
                    steps.append((bank.step[:, sl] + bank.direct[None, sl]) @ bs[i])
            out = (y, cols_u, cols_x, bank.poles, bank, steps)
            self._last = (key, out)
        return out if with_columns else out[0]

    def output(self, x) -> np.ndarray:
        """ŷ on the grid."""
        a, b, x0, levels, alpha = self.split(x)
        return self._simulate(a, b, x0, levels, alpha, delay=self.delays(x))

    def jacobian(self, x) -> tuple[np.ndarray, np.ndarray]:
        """ŷ and ∂ŷ/∂θ on the grid, (N_grid,) and (N_grid, p)."""
        a, b, x0, levels, alpha = self.split(x)
        tau = self.delays(x)
        n = self.st.n
        y, cols_u, cols_x, poles, bank, steps = self._simulate(
            a, b, x0, levels, alpha, with_columns=True, delay=tau
        )
        # ∂ŷ/∂a_i = -λ^{n-i} N / D² u - λ^{n-i} Q / D² s^{α-1}
        den = np.concatenate([[1.0], a])
        p2 = PoleSet(poles.roots, tuple(2 * k for k in poles.mult), poles.paired)
        width = 2 * n

        def shifted(c):  # rows λ^{n-i} c(λ), i = 1 … n, padded to degree 2n-1
            out = np.zeros((n, width))
            for i in range(1, n + 1):
                row = np.concatenate([np.asarray(c, dtype=float), np.zeros(n - i)])
                out[i - 1, width - row.size :] = row
            return out

        den2 = np.polymul(den, den)
        g = self.grid
        bs = self._numerators(b)
        # one bank over D² for every input: rows λ^{n-i} N_j, input j's n rows in a block
        bank2 = FilterBank(
            np.vstack([shifted(bj) for bj in bs]), den2, alpha, g.dt, g.n_grid,
            roots=p2.all_roots(),
            keep_kernels=False,
        )  # fmt: skip
        da = np.zeros((g.n_grid, n))
        ins = _less_levels(g.inputs, levels[0])
        for j, (uj, how) in enumerate(zip(ins, g.intersamples, strict=True)):
            da -= bank2.apply(uj, how, slice(j * n, (j + 1) * n), delay=tau[j])
        del bank2
        if x0 is not None:
            fx = rational_response(shifted(x0), p2, alpha, 1 - alpha, self.t)
            da = da - np.atleast_2d(fx.T).T
        J = [da, cols_u]
        if x0 is not None:
            J.append(cols_x)
        if self.fit_y0:
            J.append(np.ones((y.size, 1)))
        for step in steps:
            J.append(-step[:, None])
        if self.alpha_free:
            d = _DALPHA
            if alpha + d <= 1.0:
                yp = self._simulate(a, b, x0, levels, alpha + d, delay=tau)
                ym = self._simulate(a, b, x0, levels, alpha - d, delay=tau)
                J.append(((yp - ym) / (2 * d))[:, None])
            else:  # at α = 1: one-sided, second order
                y1 = self._simulate(a, b, x0, levels, alpha - d, delay=tau)
                y2 = self._simulate(a, b, x0, levels, alpha - 2 * d, delay=tau)
                J.append(((3 * y - 4 * y1 + y2) / (2 * d))[:, None])
        if self.delay_free:  # ∂ŷ/∂τ_i = −N_i/D u̇_i(t − τ_i) of each (delayed) input, exact
            top = max(self.st.ms)
            # each of u_i − u0_i: the rest level's step at t0 is part of its input
            for j, (uj, how, mj, bj) in enumerate(
                zip(ins, g.intersamples, self.st.ms, bs, strict=True)
            ):
                rate = bank.rate(uj, how, delay=tau[j])[:, top - mj : top]
                J.append(-(rate @ bj)[:, None])
        return y, np.hstack(J)


def output_error(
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
    alpha_free: bool = False,
    delay_free: bool = False,
    max_delay: float | None = None,
    max_nfev: int = OE_MAX_NFEV,
    method: str = "oe",
    noise="white",
) -> Estimate:
    """Output-error estimate from the start (a0, b0[, x0_start]), typically the ``srivc`` one.

    With ``alpha_free`` α is refined jointly (start: ``structure.alpha``) within
    [``ALPHA_MIN``, 1]. The covariance is the Gauss–Newton one, σ̂²(JᵀJ)⁻¹, σ̂² = ‖y - ŷ‖²/(N - p).

    Parameters
    ----------
    grid : Grid
        u and y on the filters' uniform grid (ŷ is simulated exactly on it and compared at
        the samples).
    structure : ModelStructure
        α, n, m (α the start when ``alpha_free``).
    a0, b0 : array_like
        The starting denominator (n,) and numerator (m,) coefficients; the start must be
        stable. With several inputs ``b0`` holds every numerator in order (Σ m_i entries).
    x0_start : array_like, optional
        The starting x(0), shape (n,), used with ``ic`` (zeros when None).
    ic : bool, optional
        Estimate the initial pseudo-state x(0) too.
    y0, u0 : bool, optional
        Estimate the rest level of y / u too (ŷ = y0 + Σ N_i/D (u_i − u0_i)); ``u0`` True for
        the first input's level, or one flag per input
        (:func:`~fid.estimate._levels.check_levels` says whether the data determine them).
    offsets_start : (float or None or tuple, float or None)
        The starting (u0, y0) (0 when None); u0 the first input's, or one per input.
    alpha_free : bool, optional
        Refine α jointly, bounded to [``ALPHA_MIN``, 1].
    delay_free : bool, optional
        Refine the dead time τ jointly (start: ``grid.delay``), bounded to [0, ``max_delay``].
    max_delay : float, optional
        The upper bound of τ [default: the record's length less two samples].
    max_nfev : int, optional
        Largest number of model evaluations of the trust-region solver.
    method : str, optional
        The name the estimate carries (and its messages use).
    noise : str or (int, int), optional
        ``white`` (output error), or the Box–Jenkins prediction error with a discrete ARMA
        noise model at the samples: ``auto`` (p ≤ 4, q ≤ 2 by BIC) or the orders (p, q). The
        criterion Σ (D̂/Ĉ (y − ŷ))² is minimised alternately over the plant (the trust-region
        solver on the whitened error) and the noise model (fitted to the output error),
        until the plant moves by less than ``BJ_TOL`` of its standard errors; the covariance
        is then σ̂_e²(J_wᵀJ_w)⁻¹ of the whitened Jacobian. Needs uniform sampling.

    Returns
    -------
    Estimate
        θ = [a; b; (x0); (y0); (u0); (α); (τ)] with the Gauss–Newton covariance, ``n_iter``
        (evaluations), ``converged``, and notes (not converged, α at a bound).

    Raises
    ------
    IdentifiabilityError
        Fewer samples than parameters, an unstable start, or a singular Jacobian.
    """
    from scipy.optimize import least_squares

    model = OutputErrorModel(
        grid,
        structure,
        ic=ic,
        alpha_free=alpha_free,
        delay_free=delay_free,
        y0=y0,
        u0=u0,
    )
    n = structure.n
    if not only_first(model.level_flags):
        check_levels(structure, model.level_flags, grid.delays, ic=ic, y0=y0)
    x0s = np.zeros(n) if (x0_start is None or not ic) else np.asarray(x0_start, dtype=float)
    u0_start = start_levels(offsets_start[0], structure.n_inputs)
    y0s = 0.0 if offsets_start[1] is None else float(offsets_start[1])
    x = np.concatenate(
        [
            np.asarray(a0, float),
            np.asarray(b0, float),
            x0s if ic else [],
            [y0s] if y0 else [],
            [u0_start[i] for i in model.which],
            [structure.alpha] if alpha_free else [],
            grid.delays if delay_free else [],
        ]
    )
    p = x.size
    N = grid.n_samples
    if N <= p:
        raise IdentifiabilityError(
            f"{method} needs more samples than parameters: {N} samples for {p} parameters"
        )
    if not model.stable(x):
        raise IdentifiabilityError(
            f"{method} cannot start: its starting model is unstable; run srivc first"
        )
    orders = noise_orders(noise)
    if orders != "white" and grid.rows is not None:
        raise SpecError(
            f"{method}: a noise model (--noise {noise_text(noise)}) needs uniform sampling; "
            "this log is not (resample it: --resample DT for an MCAP log)"
        )
    y = grid.y_samples
    penalty = 1e3 * (np.abs(y) + np.std(y) + 1.0)
    box: list[NoiseModel | None] = [None]  # the noise model the criterion whitens with

    def fun(x):  # the model keeps the last simulation: jac(x) after fun(x) reuses it
        r = y - grid.at_samples(model.output(x)) if model.stable(x) else penalty
        return r if box[0] is None else whiten(box[0], r)

    def jac(x):
        _, J = model.jacobian(x)
        J = grid.at_samples(J)  # a new array (the model keeps none): negated in place
        J = np.negative(J, out=J)
        return J if box[0] is None else whiten(box[0], J)

    lo = np.full(p, -np.inf)
    hi = np.full(p, np.inf)
    kd = model.n_delays
    if alpha_free:
        i = p - 1 - kd
        lo[i], hi[i] = ALPHA_MIN, 1.0
        x[i] = min(max(x[i], ALPHA_MIN), 1.0)
    if delay_free:
        top = (grid.n_grid - 2) * grid.dt if max_delay is None else float(max_delay)
        lo[p - kd :], hi[p - kd :] = 0.0, top
        x[p - kd :] = np.clip(x[p - kd :], 0.0, top)
    res = least_squares(
        fun,
        x,
        jac=jac,
        bounds=(lo, hi),
        method="trf",
        x_scale="jac",
        ftol=1e-12,
        xtol=1e-12,
        gtol=1e-12,
        max_nfev=max_nfev,
    )
    nfev = int(res.nfev)
    noise_model = None
    if orders != "white":  # Box–Jenkins: the plant and the noise model in turn
        for _ in range(BJ_ROUNDS):
            xi = y - grid.at_samples(model.output(res.x))
            noise_model = select_arma(xi) if orders == "auto" else fit_arma(xi, *orders)
            box[0] = noise_model
            prev = res.x
            res = least_squares(fun, prev, jac=jac, bounds=(lo, hi), method="trf",
                                x_scale="jac", ftol=1e-12, xtol=1e-12, gtol=1e-12,
                                max_nfev=max_nfev)  # fmt: skip
            nfev += int(res.nfev)
            Jw = res.jac
            # the plant's step against its white-noise standard errors: the whitened residuals
            std = np.sqrt(np.maximum(np.diag(_gauss_newton(Jw, res.fun, coloured=False)[0]),
                                     1e-300))  # fmt: skip
            if np.max(np.abs(res.x - prev) / std) <= BJ_TOL:
                break
    x = res.x
    notes: list[str] = []
    if not model.stable(x):  # pragma: no cover - the penalty keeps iterates stable
        raise IdentifiabilityError(f"{method} ended at an unstable model")
    # res.fun and res.jac: both at res.x (loss "linear": the Jacobian is not modified);
    # whitened by the noise model when there is one — the residuals reported are y − ŷ
    cov, sigma2, cond, ar = _gauss_newton(res.jac, res.fun, uniform=grid.rows is None)
    r = res.fun if noise_model is None else y - grid.at_samples(model.output(x))
    if not np.isfinite(cond) or cond > 1e14:
        raise IdentifiabilityError(
            f"the {method} Jacobian is singular (condition number {cond:.3g}): the data do not "
            "determine the parameters; use a richer input or lower n/m"
        )
    converged = res.status > 0
    if ar is not None:
        notes.append(covariance_note(method, ar))
    covariance = "white" if ar is None else f"coloured {ar.label}"
    if noise_model is not None and noise_model.order != (0, 0):
        covariance = f"noise model {noise_model.label}" + (
            "" if ar is None else f", coloured {ar.label} left"
        )
        sigma2 = float(r @ r / (N - p))  # the output error's, as without a noise model
    if not converged:
        notes.append(
            f"{method} did not converge in {nfev} evaluations; the estimate is the last "
            "iterate — try a better start (srivc), a richer input or lower n/m"
        )
    *_, alpha = model.split(x)
    if alpha_free and (alpha >= 1.0 - 1e-9 or alpha <= ALPHA_MIN + 1e-9):
        notes.append(
            f"{method}: α reached the bound {alpha:g} of [{ALPHA_MIN}, 1]; its standard error "
            "is not meaningful there"
        )
    st = structure.with_alpha(alpha)
    return model_estimate(
        method,
        st,
        x,
        model.names,
        cov,
        sigma2,
        r,
        cond,
        ic=ic,
        n_iter=nfev,
        converged=converged,
        notes=tuple(notes),
        delays=model.delays(x),
        covariance=covariance,
        noise=noise_model if noise_model is not None else ar,
    )


def gauss_newton_covariance(
    grid: Grid,
    structure: ModelStructure,
    a,
    b,
    *,
    x0=None,
    u0=None,
    y0=None,
    alpha_free: bool = True,
    delay_free: bool = False,
):
    """(names, cov, σ̂²) of the output-error problem at a given estimate (e.g. srivc's): the
    uncertainty of α jointly with θ without running the refinement.

    Parameters
    ----------
    grid : Grid
        u and y on the filters' uniform grid.
    structure : ModelStructure
        α, n, m of the estimate.
    a, b : array_like
        The estimate's denominator (n,) and numerator (m,) coefficients.
    x0 : array_like, optional
        Its initial pseudo-state (n,); when given, x(0) is a parameter too.
    u0, y0 : float, optional
        Its rest levels; each given is a parameter too (``u0`` the first input's, or a tuple
        with one entry per input, None where the level is not a parameter).
    alpha_free : bool, optional
        Include α as a parameter (the point of this function); False gives θ's covariance at
        fixed α.
    delay_free : bool, optional
        Include the dead time τ = ``grid.delay`` as a parameter (every input's τ_i,
        ``grid.delays``, with several inputs).

    Returns
    -------
    names : tuple of str
        The parameter names, ``a1…, b1…, (x0_1…), (y0), (u0), (alpha), (delay)``.
    cov : numpy.ndarray
        σ̂²(JᵀJ)⁻¹, shape (p, p), in the order of ``names``.
    sigma2 : float
        σ̂² = ‖y − ŷ‖²/(N − p).
    """
    ic = x0 is not None
    model = OutputErrorModel(
        grid,
        structure,
        ic=ic,
        alpha_free=alpha_free,
        delay_free=delay_free,
        y0=y0 is not None,
        u0=tuple(v is not None for v in u0) if isinstance(u0, tuple) else u0 is not None,
    )
    u0_values = [v for v in (u0 if isinstance(u0, tuple) else (u0,)) if v is not None]
    levels = [v for v in (y0, *u0_values) if v is not None]
    x = np.concatenate(
        [
            a,
            b,
            x0 if ic else [],
            levels,
            [structure.alpha] if alpha_free else [],
            grid.delays if delay_free else [],
        ]
    )
    y_hat, J = model.jacobian(x)
    r = grid.y_samples - grid.at_samples(y_hat)
    cov, sigma2, *_ = _gauss_newton(grid.at_samples(J), r, uniform=grid.rows is None)
    return model.names, cov, sigma2


def equilibrated_inverse(J: np.ndarray):
    """(J/norms, the column norms, (JnᵀJn)⁺, cond(JnᵀJn)) of a Jacobian J, its columns scaled
    to unit norm first: the parts of every Gauss–Newton covariance here."""
    norms = column_norms(J)
    norms[norms == 0] = 1.0
    Jn = J / norms
    s = np.linalg.svd(Jn, compute_uv=False)
    cond = float(np.inf if s[-1] == 0 else (s[0] / s[-1]) ** 2)
    return Jn, norms, np.linalg.pinv(Jn.T @ Jn), cond


def _gauss_newton(J: np.ndarray, r: np.ndarray, *, uniform: bool = True, coloured: bool = True):
    """(cov, σ̂², cond, AR model or None): σ̂²(JᵀJ)⁻¹ (columns equilibrated), σ̂² = ‖r‖²/(N − p),
    cond(JᵀJ) equilibrated; on residuals the whiteness test rejects (``coloured``: tested),
    the coloured-noise sandwich (JᵀJ)⁻¹ Jᵀ Cov(v) J (JᵀJ)⁻¹ instead, with the AR model it
    used."""
    N, p = J.shape
    _, norms, inv, cond = equilibrated_inverse(J)
    sigma2 = float(r @ r / (N - p))
    if coloured:
        cov, ar = coloured_covariance(J, J, r, uniform=uniform)
        if cov is not None:
            return cov, sigma2, cond, ar
    return sigma2 * inv / np.outer(norms, norms), sigma2, cond, None


def _less_levels(inputs, u0s) -> list:
    """Every input less its rest level (the same array where the level is 0)."""
    return [ui - v if v else ui for ui, v in zip(inputs, u0s, strict=True)]


def delay_names(k: int) -> tuple[str, ...]:
    """θ names of ``k`` free dead times: ``delay`` (the first input's, as with one input),
    then ``delay_u2``, ``delay_u3`` …"""
    return ("delay",)[:k] + tuple(f"delay_u{i}" for i in range(2, k + 1))
