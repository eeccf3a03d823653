"""Closed-loop logs: the part of each input a reference signal r explains (no I/O).

Under feedback u carries the output noise (u = S_ur r − C S v for a controller C on the measured
y), so instruments built from u are correlated with the noise and every estimator that uses
them is biased unless the noise model is right. Instruments built from r alone are not: the
closed-loop SRIVC/RIVC (Gilson & Van den Hof, Automatica 2005) take as instruments the
noise-free parts of the regressors, û = S_ur r and x̂ = Ĝ û, in place of u and Ĝu.

û is estimated here without a model of the controller: u regressed on a discrete Laguerre
network of r (Wahlberg 1991), L_0(q) = √(1 − a²)/(1 − a q⁻¹), L_{k+1} = L_k (q⁻¹ − a)/(1 − a q⁻¹),
which spans any stable causal filter of r as K grows (lag 0 included: a discrete controller's
u(t_k) reads r(t_k)), plus a constant. The pole a and the number K of functions are chosen by
BIC over :data:`POLES` × :data:`TERMS`, each pole's nested fits from one QR factorisation. The
regression is linear in its coefficients and r is independent of the noise, so û is consistent
(an output-error fit of u on r); its error, O(√(K/N)), leaves the instruments' correlation with
the noise at O(K/N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["POLES", "TERMS", "ReferenceFit", "reference_projection"]

#: the Laguerre poles tried (0: a plain FIR of r), and the numbers of functions
POLES = (0.0, 0.5, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995, 0.998)
TERMS = (1, 2, 4, 6, 8, 12, 16, 24)


@dataclass(frozen=True)
class ReferenceFit:
    """û = the fitted share of u from r, and how it was fitted (see the module docstring).

    Attributes
    ----------
    u_hat : numpy.ndarray
        û at the samples.
    pole : float
        The Laguerre pole a chosen.
    terms : int
        The number K of Laguerre functions.
    explained : float
        The share of u's variance û explains, in [0, 1].
    """

    u_hat: np.ndarray
    pole: float
    terms: int
    explained: float

    @property
    def label(self) -> str:
        """``K Laguerre functions of r (pole a), R² x``."""
        return f"{self.terms} Laguerre functions of r (pole {self.pole:g}), R² {self.explained:.3f}"


def _laguerre(r: np.ndarray, a: float, K: int) -> np.ndarray:
    """(N, K + 1): a constant, then L_0 r … L_{K−1} r."""
    from scipy.signal import lfilter

    out = np.empty((r.size, K + 1))
    out[:, 0] = 1.0
    x = lfilter([math.sqrt(1 - a * a)], [1.0, -a], r)
    for k in range(K):
        out[:, k + 1] = x
        if k + 1 < K:
            x = lfilter([-a, 1.0], [1.0, -a], x)
    return out


def reference_projection(u, r) -> ReferenceFit:
    """û, the part of u that a stable causal filter of r (and a constant) explains.

    Parameters
    ----------
    u, r : array_like
        The input and the reference at the same uniform samples, 1-D.

    Returns
    -------
    ReferenceFit
        û and the Laguerre pole and order BIC chose.
    """
    u = np.asarray(u, dtype=float)
    r = np.asarray(r, dtype=float)
    N = u.size
    K_max = max(k for k in TERMS if k < max(N // 20, 2))
    uu = float(u @ u)
    best: tuple[float, float, int] = (np.inf, 0.0, 1)
    for a in POLES:
        B = _laguerre(r, a, K_max)
        norms = np.sqrt(np.einsum("ij,ij->j", B, B))
        norms[norms == 0] = 1.0
        Q, _ = np.linalg.qr(B / norms)
        c = Q.T @ u
        fitted = np.cumsum(c**2)  # nested fits: the constant and the first K functions
        for K in TERMS:
            if K > K_max:
                break
            rss = max(uu - float(fitted[K]), 1e-300 * max(uu, 1e-300))
            bic = N * math.log(rss / N) + (K + 1) * math.log(N)
            if bic < best[0]:
                best = (bic, a, K)
    _, a, K = best
    B = _laguerre(r, a, K)
    coef = np.linalg.lstsq(B, u, rcond=None)[0]
    u_hat = B @ coef
    du = u - u.mean()
    var = float(du @ du)
    explained = 1.0 - float((u - u_hat) @ (u - u_hat)) / var if var > 0 else 1.0
    return ReferenceFit(u_hat, float(a), int(K), max(0.0, min(1.0, explained)))
