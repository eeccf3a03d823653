"""Shared pieces of the estimators: parameter maps, least squares with diagnostics, v̂ filtering."""

from __future__ import annotations

import numpy as np

from ..errors import IdentifiabilityError
from ..fractional import Convolver
from ..types import Estimate, Filtered, numerator_names

__all__ = [
    "delta_method",
    "level_basis",
    "map_levels",
    "make_estimate",
    "model_estimate",
    "COND_LIMIT",
    "COND_WARN",
    "filter_noise",
    "noise_convolver",
    "predict",
    "solve_ls",
    "to_physical",
    "theta_names",
]

# Above this condition number of the column-equilibrated normal matrix the regression is
# treated as rank-deficient (the input does not excite the model): 1e12 leaves ~4 significant
# digits in double precision.
COND_LIMIT = 1e12
# Above this the estimate is reported with a warning: poorly excited, trust the std errors only.
COND_WARN = 1e8


def theta_names(f: Filtered, noise: bool) -> tuple[str, ...]:
    n = f.structure.n
    first = (
        [f"f{i}-a{i}" for i in range(1, n + 1)]
        if f.spec.kind == "svf"
        else [f"a{i}" for i in range(1, n + 1)]
    )
    names = first + numerator_names(f.structure.ms)
    if noise:
        names += [f"c{i}" for i in range(1, n + 1)]
    return tuple(names)


def to_physical(f: Filtered, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """θ (…, p) → a, b, c by (26) (svf: a = f - θ_1) or (27) (gpmf).

    Parameters
    ----------
    f : Filtered
        The regression θ belongs to (its filter kind and F's coefficients f).
    theta : array_like
        Regression parameters, shape (p,) or (N, p) (a trajectory), p = n + m (+ n noise
        coefficients).

    Returns
    -------
    a : numpy.ndarray
        Denominator coefficients a1…an, shape (…, n).
    b : numpy.ndarray
        Numerator coefficients b1…bm, shape (…, m).
    c : numpy.ndarray or None
        Noise-column coefficients, shape (…, n), when θ has them.
    """
    n, m = f.structure.n, f.structure.m
    k = f.structure.n_params
    theta = np.asarray(theta)
    first = theta[..., :n]
    a = (f.filter_den[1:] - first) if f.spec.kind == "svf" else first
    b = theta[..., n : n + m]
    c = theta[..., k : k + n] if theta.shape[-1] > k else None
    return a, b, c


def split_numerators(structure, theta) -> tuple[np.ndarray, ...]:
    """The numerators of the second, third … inputs from θ = [a; b; b_2; …; (…)]."""
    theta = np.asarray(theta)
    out, k = [], structure.n + structure.m
    for m in structure.ms[1:]:
        out.append(theta[..., k : k + m])
        k += m
    return tuple(out)


# rows per block of the blocked QR: a (16384, p+1) block stays in cache, and no (N, p) copy
# is ever made (a fresh 50 MB copy costs more in page faults than the factorisation itself)
QR_BLOCK = 16384


def column_norms(a: np.ndarray) -> np.ndarray:
    """The 2-norm of each column of a (N, p) array, by one einsum pass (np.linalg.norm(axis=0)
    squares an (N, p) copy first: 10× slower at 1e6 × 6, and erratic with the page faults)."""
    a = np.asarray(a)
    return np.sqrt(np.einsum("ij,ij->j", a, a))


def _blocks(phi) -> tuple[np.ndarray, ...]:
    """Φ as its column blocks: one (N, p) array, or a sequence of (N, p_i) arrays side by side
    (so that [Φ, V] is never concatenated: a 50 MB copy at 1e6 × 6)."""
    if isinstance(phi, (list, tuple)):
        return tuple(np.asarray(b) for b in phi)
    return (np.asarray(phi),)


def _times(blocks: tuple[np.ndarray, ...], theta: np.ndarray) -> np.ndarray:
    """Φθ for Φ given by its column blocks."""
    out, k = blocks[0] @ theta[: blocks[0].shape[1]], blocks[0].shape[1]
    for b in blocks[1:]:
        out = out + b @ theta[k : k + b.shape[1]]
        k += b.shape[1]
    return out


def _equilibrated_qr(phi, z: np.ndarray | None = None):
    """(column norms, R) of the QR factorisation of [Φ/norms | z] (z optional); Φ one array
    or its column blocks (see :func:`_blocks`).

    Blocked ("tall-skinny") Householder QR: each block of ``QR_BLOCK`` rows is factorised by
    LAPACK's dgeqrf, their R's are stacked and factorised once more. The result is the R of
    the whole matrix (up to the signs of its rows) and, like any Householder QR, backward
    stable: R carries Φ/norms' singular values and the least-squares solution to the accuracy
    of an SVD, at ~10× less cost on an (N, p) block. Zero columns keep norm 1 (their R column
    is zero and the condition number infinite).
    """
    from scipy.linalg import lapack

    blocks = _blocks(phi)
    N = blocks[0].shape[0]
    widths = [b.shape[1] for b in blocks]
    p = sum(widths)
    q = p + (z is not None)
    norms = np.concatenate([column_norms(b) for b in blocks])
    norms[norms == 0] = 1.0
    buf = np.empty((min(QR_BLOCK, N), q), order="F")
    rs = []
    for i in range(0, N, QR_BLOCK):
        m = min(QR_BLOCK, N - i)
        blk = buf if m == buf.shape[0] else np.empty((m, q), order="F")
        k = 0
        for b, w in zip(blocks, widths, strict=True):
            np.divide(b[i : i + m], norms[k : k + w], out=blk[:, k : k + w])
            k += w
        if z is not None:
            blk[:, p] = z[i : i + m]
        rs.append(_r_factor(lapack, blk))
    r = rs[0] if len(rs) == 1 else _r_factor(lapack, np.asfortranarray(np.vstack(rs)))
    return norms, r


def _r_factor(lapack, a: np.ndarray) -> np.ndarray:
    """The upper-triangular R (min(m, q), q) of the Fortran-ordered a, which is overwritten."""
    qr, _, _, info = lapack.dgeqrf(a, overwrite_a=True)
    if info != 0:  # pragma: no cover (only for an illegal argument)
        raise RuntimeError(f"LAPACK dgeqrf failed (info={info})")
    return np.triu(qr[: min(a.shape), :])


def _cond_of_r(r: np.ndarray) -> float:
    """cond(ΦᵀΦ) of the equilibrated columns from R (the same singular values as Φ/norms)."""
    if not np.all(np.isfinite(r)):
        return float("inf")
    s = np.linalg.svd(r, compute_uv=False)
    return float(np.inf if s[-1] == 0 else (s[0] / s[-1]) ** 2)


def equilibrated_cond(phi) -> float:
    """cond(ΦᵀΦ) with Φ's columns scaled to unit norm (through the QR's R); Φ one array or its
    column blocks."""
    _, r = _equilibrated_qr(phi)
    return _cond_of_r(r)


def solve_ls(phi, z: np.ndarray, what: str):
    """θ, residuals, σ̂², cov = σ̂²(ΦᵀΦ)⁻¹ and cond(ΦᵀΦ) (columns equilibrated), or raise.

    Φ is one (N, p) array or a sequence of column blocks [Φ₁, Φ₂, …] (nc-ls's [Φ, V̂]),
    never concatenated.

    One QR of [Φ/norms | z] gives all of it: R = [[R₁, q], [0, ρ]] with R₁ (p, p), so
    θ = R₁⁻¹q / norms, cond from R₁'s singular values and (ΦᵀΦ)⁻¹ = D⁻¹R₁⁻¹R₁⁻ᵀD⁻¹ (never the
    normal matrix, whose inverse loses cond·ε). The residuals are recomputed as z − Φθ.
    """
    from scipy.linalg import solve_triangular

    blocks = _blocks(phi)
    N, p = blocks[0].shape[0], sum(b.shape[1] for b in blocks)
    if N <= p:
        raise IdentifiabilityError(
            f"{what} needs more samples than parameters: {N} samples for {p} parameters"
        )
    norms, r = _equilibrated_qr(blocks, z)
    r1 = r[:p, :p]
    cond = _cond_of_r(r1)
    if not cond < COND_LIMIT:
        raise IdentifiabilityError(
            f"the input does not excite the model: the {what} regression is rank-deficient "
            f"(condition number of ΦᵀΦ {cond:.3g} ≥ {COND_LIMIT:.0e}); "
            "use a richer input or lower n/m"
        )
    theta = solve_triangular(r1, r[:p, p]) / norms
    resid = z - _times(blocks, theta)
    sigma2 = float(resid @ resid / (N - p))
    r1_inv = solve_triangular(r1, np.eye(p))
    cov = sigma2 * (r1_inv @ r1_inv.T) / np.outer(norms, norms)
    return theta, resid, sigma2, cov, cond


def noise_convolver(f: Filtered):
    """v ↦ p^{kα}v/F (k = n-1 … 0) for v linear between samples, kernel FFTs computed once."""
    conv = Convolver(np.asarray(f.noise_hat))
    first = np.asarray(f.noise_hat_first)

    def apply(v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        out = conv(v)
        if v[0] != 0:  # (+ v₀·first in place: the same sum, no (N, n) temporaries)
            for j in range(out.shape[1]):
                out[:, j] += v[0] * first[:, j]
        return out

    return apply


def filter_noise(f: Filtered, v: np.ndarray) -> np.ndarray:
    """p^{kα}v/F (k = n-1 … 0) for v linear between samples, with the exact kernels of ``f``.

    Parameters
    ----------
    f : Filtered
        The regression whose filter F (and its noise kernels) is applied.
    v : array_like
        A signal on the filter grid, shape (N,), linear between samples (v̂ of nc-ls, rls).

    Returns
    -------
    numpy.ndarray
        The filtered columns, shape (N, n), k = n-1 … 0.
    """
    return noise_convolver(f)(v)


def implied_model(structure, a, b):
    """The transfer function N(s^α)/D(s^α) of the physical parameters a, b.

    Parameters
    ----------
    structure : ModelStructure
        Supplies α.
    a : array_like
        Denominator coefficients a1…an (D = λ^n + a1 λ^{n-1} + …), shape (n,).
    b : array_like
        Numerator coefficients b1…bm, shape (m,).

    Returns
    -------
    CommensurateTF
        N(s^α)/D(s^α).

    Raises
    ------
    SpecError
        Non-finite coefficients (see :class:`~fid.fractional.CommensurateTF`).
    """
    from ..fractional import CommensurateTF

    return CommensurateTF(b, np.concatenate([[1.0], np.asarray(a, dtype=float)]), structure.alpha)


def make_estimate(f: Filtered, method, theta, resid, sigma2, cov, cond, noise, **extra) -> Estimate:
    """An Estimate from a solved regression on ``f``."""
    a, b, c = to_physical(f, theta)
    k = f.structure.n + f.structure.m
    return Estimate(
        method=method,
        structure=f.structure,
        theta=theta,
        theta_names=theta_names(f, noise),
        cov=cov,
        sigma2=sigma2,
        residuals=resid,
        cond=cond,
        a=a,
        numerators=(b, *split_numerators(f.structure, theta)),
        c=c,
        cov_ab=cov[:k, :k],
        model=implied_model(f.structure, a, b),
        **extra,
    )


def predict(est: Estimate, grid) -> np.ndarray | None:
    """The model's output simulated from u alone (plus its estimated free response) on the
    grid, or None when the estimated model is unstable.

    Parameters
    ----------
    est : Estimate
        The estimate whose transfer function (and x0, if estimated) is simulated.
    grid : Grid
        u on the filters' uniform grid, with its dt and inter-sample assumption.

    Returns
    -------
    numpy.ndarray or None
        ŷ on the grid, shape (N_grid,), or None for an unstable model.
    """
    from ..fractional import simulate

    G = est.tf()
    if not G.is_stable():
        return None
    y = simulate(G, grid.u, grid.dt, x0=est.x0, intersample=grid.intersample, delay=est.delay).y
    others = zip(est.models[1:], grid.inputs[1:], grid.intersamples[1:], est.delays[1:],
                 strict=True)  # fmt: skip
    for Gi, ui, si, di in others:
        y = y + simulate(Gi, ui, grid.dt, intersample=si, delay=di).y
    return y


def model_estimate(method, structure, theta, names, cov, sigma2, resid, cond, *, ic, **extra):
    """An Estimate in the physical parameterisation θ = [a; b; (x0); (y0); (u0); (α)] (srivc,
    oe)."""
    n, k = structure.n, structure.n_params
    theta = np.asarray(theta, dtype=float)
    k1 = n + structure.m  # [a; b] of the first input: cov_ab, model
    names = tuple(names)
    for level in ("y0", "u0"):
        if level in names:
            extra[level] = float(theta[names.index(level)])
    return Estimate(
        method=method,
        structure=structure,
        theta=theta,
        theta_names=tuple(names),
        cov=cov,
        sigma2=sigma2,
        residuals=resid,
        cond=cond,
        a=theta[:n],
        numerators=(theta[n:k1], *split_numerators(structure, theta)),
        c=None,
        cov_ab=cov[:k1, :k1],
        model=implied_model(structure, theta[:n], theta[n:k1]),
        x0=theta[k : k + n] if ic else None,
        **extra,
    )


def level_basis(basis: np.ndarray, u_last: np.ndarray, n: int, m: int, *, ic, y0, u0):
    """The columns s^{kα−1}/Q (k = 0 … n, ``basis``) a regression with rest levels needs.

    D(p)[y0·H]/Q − N(p)[u0·H]/Q = Σ_k (y0 D_k − u0 N_k) s^{kα−1}/Q (D_k, N_k the coefficients
    of λ^k): bilinear in (a, b) and the levels, so each column gets a free coefficient c_k
    (linear and exact; the k ≥ 1 columns are also the x(0) columns). A step test (u = U·H:
    ``u_last`` = u/Q is U times the k = 0 column) makes the u columns U·s^{kα−1}/Q, k < m: those
    c_k are left out, merged into b (see :func:`map_levels`).

    Returns
    -------
    keep : list of int
        The k whose columns are regressors.
    U : float or None
        The step's level (None: not a step test).

    Raises
    ------
    IdentifiabilityError
        x(0) with both levels (only c_0 = y0 a_n − u0 b_m is new), or x(0) with a level on a
        step test (c_0 merges with b).
    """
    if ic and y0 and u0:
        raise IdentifiabilityError(
            "with x(0) estimated, u0 and y0 are not determined together (only y0·a_n − u0·b_m "
            "is): give one of them as a value or first"
        )
    ref = basis[:, 0]
    j = int(np.argmax(np.abs(ref)))
    U = float(u_last[j] / ref[j]) if ref[j] != 0 else 0.0
    step = U != 0 and bool(np.allclose(u_last, U * ref, rtol=1e-9, atol=1e-12 * abs(U)))
    need = set(range(1, n + 1)) if ic else set()
    need |= set(range(n + 1)) if y0 else set(range(m)) if u0 else set()
    if step:
        need -= set(range(m))
    if step and y0 and m > n:
        raise IdentifiabilityError(
            "a step at t0 does not determine y0 with a direct term (m = n + 1): y just after "
            "the step is y0 + b1·U either way; give y0 as a value or first, or fit m ≤ n"
        )
    if ic and (y0 or u0) and 0 not in need:
        raise IdentifiabilityError(
            "a step test does not determine x(0) and the rest level together"
        )
    return sorted(need), (U if step else None)


def map_levels(a, b, c_keep, keep, n: int, m: int, *, ic, y0, u0, U):
    """b, x0, y0, u0 from the physical a, b and the level columns' coefficients.

    Without x(0): y0 = c_n (D_n = 1, N_n = 0) and u0 the least-squares solution of
    c_k − y0 D_k = −u0 N_k, k < m; with a direct term (N_n = b1) both levels together are the
    least-squares solution of c_k = y0 D_k − u0 N_k, k = 0 … n. With x(0) only
    c_0 = y0 a_n − u0 b_m is new (one level), x0_i = c_{n−i+1} − y0 D_{n−i+1} + u0 N_{n−i+1}.
    A step test's b_j carries y0 D_{m−j}/U.
    """
    D = np.concatenate([[1.0], np.asarray(a, dtype=float)])[::-1]  # D[k]: coefficient of λ^k
    c = np.zeros(n + 1)
    c[keep] = c_keep
    b = np.array(b, dtype=float)
    yy = (c[0] / D[0] if ic else c[n]) if y0 else 0.0
    if U is not None:  # b_j + y0 D_{m−j}/U merged
        b = b - yy * D[m - np.arange(1, m + 1)] / U
    N = np.zeros(n + 1)
    N[:m] = b[::-1]
    if ic:
        uu = -c[0] / N[0] if u0 else 0.0
        x0 = (c[1:] - yy * D[1:] + uu * N[1:])[::-1]
    elif y0 and u0 and m > n:  # N_n = b1: c_n holds both levels
        yy, uu = np.linalg.lstsq(np.column_stack([D, -N]), c, rcond=None)[0]
        x0 = np.zeros(0)
    else:
        uu = -float(N[:m] @ (c[:m] - yy * D[:m])) / float(N[:m] @ N[:m]) if u0 else 0.0
        x0 = np.zeros(0)
    return b, x0, yy, uu


def delta_method(fun, theta: np.ndarray, cov: np.ndarray):
    """g = fun(θ) and its covariance J cov Jᵀ (J by central differences, steps 1e-6 of |θ| + σ).

    Raises
    ------
    IdentifiabilityError
        g is not finite (a level cannot be read off: a_n or b_m is 0).
    """
    g = fun(theta)
    if not np.all(np.isfinite(g)):
        raise IdentifiabilityError(
            "the rest level cannot be read off the regression (a_n or b_m is 0)"
        )
    J = np.empty((g.size, theta.size))
    std = np.sqrt(np.maximum(np.diag(cov), 0))
    for i in range(theta.size):
        h = 1e-6 * (abs(theta[i]) + std[i]) or 1e-12
        d = np.zeros(theta.size)
        d[i] = h
        J[:, i] = (fun(theta + d) - fun(theta - d)) / (2 * h)
    return g, J @ cov @ J.T
