"""Discrete-time noise models of the residuals and the covariances they imply (no I/O).

The output noise of a hybrid Box–Jenkins model is an ARMA process at the samples,

    v(t_k) = C(q⁻¹)/D(q⁻¹) e(t_k),   C = 1 + c1 q⁻¹ + … + c_q q^{-q},
                                    D = 1 + d1 q⁻¹ + … + d_p q^{-p},

e white with variance σ_e². Written as matrices over the record, v = H e with H the lower
triangular Toeplitz matrix of C/D's impulse response, so Cov v = σ_e² H Hᵀ.

Two uses:

- **Covariance on coloured residuals** (no noise model estimated): an IV estimate
  θ̂ = (ZᵀΦ)⁻¹Zᵀz whose equation error is v has Cov θ̂ = (ZᵀΦ)⁻¹ Zᵀ Cov(v) Z (ZᵀΦ)⁻ᵀ =
  σ_e² (ZᵀΦ)⁻¹ (HᵀZ)ᵀ(HᵀZ) (ZᵀΦ)⁻ᵀ — the sandwich, with the noise's colour from an AR model
  of the residuals fitted by Burg's method, its order by BIC (the parametric spectral estimate
  of den Haan & Levin's VARHAC, which unlike a Newey–West kernel keeps its accuracy when the
  noise is correlated over hundreds of samples). Hᵀ Z is Z filtered by C/D backwards in time,
  O(N·p). Gauss–Newton (oe) is the case Z = Φ = J.
- **A noise model** (RIVC, Box–Jenkins oe): ARMA(p, q) fitted to the output error by
  Hannan–Rissanen's two regressions and refined by prediction error (the exact Gaussian
  likelihood's conditional form); its inverse D/C whitens the prefiltered columns.
"""

from __future__ import annotations

import math

import numpy as np

from ..spectra import burg as _burg
from ..spectra import burg_by_bic
from ..types import NoiseModel

__all__ = [
    "AR_MAX",
    "NOISE_SELECT",
    "NOISE_STEP",
    "WHITE",
    "colour_of",
    "noise_orders",
    "noise_text",
    "coloured_covariance",
    "covariance_note",
    "fit_arma",
    "select_arma",
    "sandwich",
    "whiten",
]

#: the largest AR order the covariance's colour model tries (BIC picks the order below it)
AR_MAX = 20
#: the white noise model (no colour)
WHITE = NoiseModel(d=np.array([1.0]), c=np.array([1.0]), sigma2=1.0, chosen="white")


def colour_of(e, *, pmax: int = AR_MAX) -> NoiseModel:
    """An AR model of the residuals ``e`` by Burg's method, its order by BIC (0: white).

    Parameters
    ----------
    e : array_like
        The residuals at uniform samples, 1-D.
    pmax : int, optional
        The largest order tried (kept below N/10).

    Returns
    -------
    NoiseModel
        D of the chosen order, C = 1, σ_e² the variance of the whitened residuals.
    """
    x = np.asarray(e, dtype=float)
    x = x - x.mean()
    p, d, power = burg_by_bic(x, pmax)
    if not power > 0:
        return WHITE
    from scipy.signal import lfilter

    w = lfilter(d, [1.0], x)[p:]
    return NoiseModel(d=d, c=np.array([1.0]), sigma2=float(w @ w / w.size), chosen="bic")


def whiten(noise: NoiseModel, x: np.ndarray) -> np.ndarray:
    """The innovations of a series with this noise: D/C applied along the first axis.

    Parameters
    ----------
    noise : NoiseModel
        v = C/D e.
    x : numpy.ndarray
        A series (N,) or columns (N, p) at uniform samples.

    Returns
    -------
    numpy.ndarray
        D/C x from rest (x itself for white noise).
    """
    from scipy.signal import lfilter

    if noise.order == (0, 0):
        return x
    return lfilter(noise.d, noise.c, x, axis=0)


def _adjoint(noise: NoiseModel, x: np.ndarray) -> np.ndarray:
    """Hᵀx: x filtered by C/D backwards in time (H the noise's lower-triangular Toeplitz)."""
    from scipy.signal import lfilter

    return lfilter(noise.c, noise.d, x[::-1], axis=0)[::-1]


def sandwich(Phi: np.ndarray, Z: np.ndarray, noise: NoiseModel) -> np.ndarray:
    """σ_e² (ZᵀΦ)⁻¹ (HᵀZ)ᵀ(HᵀZ) (ZᵀΦ)⁻ᵀ, columns equilibrated (Z = Φ: Gauss–Newton's)."""
    from ._common import column_norms

    nP, nZ = column_norms(Phi), column_norms(Z)
    nP[nP == 0] = 1.0
    nZ[nZ == 0] = 1.0
    M = (Z.T @ Phi) / np.outer(nZ, nP)
    HZ = _adjoint(noise, Z / nZ)
    Minv = np.linalg.pinv(M)
    cov = noise.sigma2 * (Minv @ (HZ.T @ HZ) @ Minv.T)
    return cov / np.outer(nP, nP)


def coloured_covariance(Phi, Z, resid, *, uniform: bool = True):
    """(cov, AR model) on residuals the whiteness test rejects, else (None, None).

    The sandwich :func:`sandwich` over :func:`colour_of` ``resid``; None too where the
    residuals are not at uniform samples (a discrete noise model needs them) or BIC keeps
    order 0."""
    from ..validation import is_white

    if not uniform or is_white(resid):
        return None, None
    noise = colour_of(resid)
    if noise.order == (0, 0):
        return None, None
    return sandwich(Phi, Z, noise), noise


def covariance_note(method: str, noise: NoiseModel) -> str:
    """The note an estimate carries when its covariance is the coloured-noise one."""
    return (
        f"{method}: the residuals are not white ({noise.label} by BIC); its standard errors "
        "are the coloured-noise (sandwich) ones, not σ̂² times the inverse information"
    )


def _stable(poly: np.ndarray) -> np.ndarray:
    """1 + p1 z⁻¹ + … with every root z outside the unit disc mirrored in (z → 1/z̄) and any
    on the circle pulled to radius 0.999: a stable D, an invertible C."""
    if poly.size <= 1:
        return poly
    r = np.roots(poly)
    if np.all(np.abs(r) < 0.999):
        return poly
    r = np.where(np.abs(r) > 1, 1 / np.conj(r), r)
    r = np.where(np.abs(r) >= 0.999, 0.999 * r / np.abs(r), r)
    return np.real(np.poly(r))


def _skip(N: int, p: int, q: int) -> int:
    """The first innovations left out of the criterion (the filters' start-up)."""
    return min(max(p, q) * 5 + 10, N // 10)


def _long_ar_innovations(x: np.ndarray, p: int, q: int) -> tuple[np.ndarray, int]:
    """Hannan–Rissanen's first stage: the innovations of a long AR model (Burg), and its order."""
    from scipy.signal import lfilter

    L = min(max(p + q + 10, 30), x.size // 10)
    return lfilter(_burg(x, L)[-1][0], [1.0], x), L


def _hannan_rissanen(x: np.ndarray, p: int, q: int, e_long: np.ndarray, L: int):
    """(D, C) of ARMA(p, q) by Hannan–Rissanen's second stage: x_t on its own past and the long
    AR model's past innovations, by least squares (for q = 0 the conditional ML itself)."""
    N = x.size
    k0 = L + max(p, q) if q else p
    cols = [-x[k0 - i : N - i] for i in range(1, p + 1)]
    cols += [e_long[k0 - j : N - j] for j in range(1, q + 1)]
    th = np.linalg.lstsq(np.column_stack(cols), x[k0:], rcond=None)[0]
    return _stable(np.concatenate([[1.0], th[:p]])), _stable(np.concatenate([[1.0], th[p:]]))


def _innovation_variance(x: np.ndarray, d: np.ndarray, c: np.ndarray, skip: int) -> float:
    from scipy.signal import lfilter

    w = lfilter(d, c, x)[skip:]
    return float(w @ w / w.size)


def _pem(x: np.ndarray, p: int, q: int, skip: int | None = None, start=None,
         chosen: str = "given") -> NoiseModel:  # fmt: skip
    """ARMA(p, q) by Hannan–Rissanen (or from ``start`` = (D, C)), an MA part refined by
    minimising Σ_{t ≥ skip} (D/C x)² (prediction error); σ_e² over the same samples, so that
    fits of other orders compare on them. An AR model (q = 0) is the least-squares fit itself.
    ``chosen``: how its orders were (the model's ``chosen``)."""
    from scipy.optimize import least_squares
    from scipy.signal import lfilter

    N = x.size
    skip = _skip(N, p, q) if skip is None else skip
    if p == 0 and q == 0:
        one = np.array([1.0])
        return NoiseModel(d=one, c=one, sigma2=_innovation_variance(x, one, one, skip),
                          chosen=chosen)  # fmt: skip
    if start is None:
        e_long, L = _long_ar_innovations(x, p, q) if q else (x, 0)
        start = _hannan_rissanen(x, p, q, e_long, L)
    d0, c0 = start
    if q == 0:
        return NoiseModel(d=d0, c=c0, sigma2=_innovation_variance(x, d0, c0, skip), chosen=chosen)

    def resid(v):
        d, c = np.concatenate([[1.0], v[:p]]), np.concatenate([[1.0], v[p:]])
        if c.size > 1 and np.max(np.abs(np.roots(c))) >= 0.9995:
            return np.full(N - skip, 1e3 * np.std(x))
        return lfilter(d, c, x)[skip:]

    v0 = np.concatenate([d0[1:], c0[1:]])
    sol = least_squares(resid, v0, method="lm", xtol=1e-8, ftol=1e-10, max_nfev=PEM_MAX_NFEV)
    d = _stable(np.concatenate([[1.0], sol.x[:p]]))
    c = _stable(np.concatenate([[1.0], sol.x[p:]]))
    return NoiseModel(d=d, c=c, sigma2=_innovation_variance(x, d, c, skip), chosen=chosen)


def fit_arma(e, p: int, q: int, *, chosen: str = "given", start=None) -> NoiseModel:
    """ARMA(p, q) of the residuals ``e`` (see the module docstring); ``chosen`` says how the
    orders were (``given``, or ``bic`` where an earlier selection picked them); ``start`` an
    earlier model of these orders to refine from (RIVC's previous iteration) instead of
    Hannan–Rissanen's."""
    x = np.asarray(e, dtype=float)
    x = x - x.mean()
    if start is not None and start.order != (int(p), int(q)):
        start = None
    return _pem(x, int(p), int(q), start=None if start is None else (start.d, start.c),
                chosen=chosen)  # fmt: skip


#: the ARMA orders ``--noise auto`` tries: p ≤ P_MAX, q ≤ Q_MAX; RIVC picks them again each
#: iteration until two in a row from the NOISE_SELECT-th on agree, with θ's last relative step
#: below NOISE_STEP, then keeps them (the coefficients refitted every iteration)
P_MAX, Q_MAX, NOISE_SELECT, NOISE_STEP = 4, 2, 2, 1e-3
#: the prediction-error refinement's most evaluations of the innovations (one lfilter pass each)
PEM_MAX_NFEV = 100
#: the largest orders ``--noise arma:P,Q`` takes
ORDER_MAX = 10


def noise_orders(noise) -> str | tuple[int, int]:
    """The orders a noise setting asks for.

    Parameters
    ----------
    noise : str or (int, int)
        ``white``, ``auto``, ``arma:P,Q``, ``ar:P``, ``ma:Q`` or a (p, q) pair.

    Returns
    -------
    str or (int, int)
        ``white`` (also for order (0, 0)), ``auto`` or (p, q).

    Raises
    ------
    SpecError
        Anything else, or orders outside 0 … ``ORDER_MAX``.
    """
    from ..errors import SpecError

    expected = "white, auto, arma:P,Q, ar:P or ma:Q (orders 0 to 10)"
    if isinstance(noise, tuple | list) and len(noise) == 2:
        p, q = noise
    elif noise in ("white", "auto"):
        return noise
    elif isinstance(noise, str) and ":" in noise:
        kind, _, rest = noise.partition(":")
        try:
            vals = [int(v) for v in rest.split(",")]
        except ValueError:
            raise SpecError(f"noise must be {expected}, got {noise!r}") from None
        if kind == "arma" and len(vals) == 2:
            p, q = vals
        elif kind in ("ar", "ma") and len(vals) == 1:
            p, q = (vals[0], 0) if kind == "ar" else (0, vals[0])
        else:
            raise SpecError(f"noise must be {expected}, got {noise!r}")
    else:
        raise SpecError(f"noise must be {expected}, got {noise!r}")
    if not all(isinstance(v, int) and 0 <= v <= ORDER_MAX for v in (p, q)):
        raise SpecError(f"noise must be {expected}, got {noise!r}")
    return "white" if p == q == 0 else (int(p), int(q))


def noise_text(noise) -> str:
    """The noise setting as ``--noise`` spells it.

    Parameters
    ----------
    noise : str or (int, int)
        A setting :func:`noise_orders` reads.

    Returns
    -------
    str
        ``white``, ``auto`` or ``arma:P,Q``.
    """
    o = noise_orders(noise)
    return o if isinstance(o, str) else f"arma:{o[0]},{o[1]}"


def select_arma(e, *, p_max: int = P_MAX, q_max: int = Q_MAX, refine: bool = True) -> NoiseModel:
    """The ARMA(p, q), p ≤ ``p_max``, q ≤ ``q_max``, of least BIC on the residuals ``e``.

    Every order is fitted by Hannan–Rissanen's two regressions (one long AR model for all) and
    judged by BIC on the same innovations; only the chosen one is refined by prediction error
    (an ARMA's HR estimate is consistent, so the choice rarely differs, at 1/(p+1)(q+1) of the
    cost), and not at all with ``refine`` False (RIVC's first iterations, whose output error
    still carries the model's error)."""
    x = np.asarray(e, dtype=float)
    x = x - x.mean()
    N = x.size
    skip = _skip(N, p_max, q_max)  # every order judged on the same innovations
    e_long, L = _long_ar_innovations(x, p_max, q_max)
    best, best_bic = None, np.inf
    for p in range(p_max + 1):
        for q in range(q_max + 1):
            if p + q >= N // 20:
                continue
            if p == q == 0:
                d, c = np.array([1.0]), np.array([1.0])
            else:
                d, c = _hannan_rissanen(x, p, q, e_long if q else x, L if q else 0)
            s2 = _innovation_variance(x, d, c, skip)
            if not s2 > 0:
                continue
            bic = (N - skip) * math.log(s2) + (p + q) * math.log(N - skip)
            if bic < best_bic:
                best, best_bic = (p, q, d, c), bic
    if best is None:
        return WHITE
    p, q, d, c = best
    if not refine:
        return NoiseModel(d=d, c=c, sigma2=_innovation_variance(x, d, c, skip), chosen="bic")
    return _pem(x, p, q, skip, start=(d, c), chosen="bic")
