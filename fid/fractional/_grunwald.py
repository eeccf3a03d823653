"""Grünwald–Letnikov simulation: the classical full-memory scheme, O(N²), first order in dt.

Kept as an independent cross-check and as the benchmark baseline (it is how FOMCON's ``lsim``
simulates). Not used by any estimator.
"""

from __future__ import annotations

import numpy as np

from ._tf import CommensurateTF

__all__ = ["gl_weights", "gl_simulate"]


def gl_weights(order: float, n: int) -> np.ndarray:
    """w_k = (-1)^k binom(order, k), k < n, by the recurrence w_k = w_{k-1}(1 - (order+1)/k).

    Parameters
    ----------
    order : float
        The order β of the difference D^β.
    n : int
        The number of weights.

    Returns
    -------
    numpy.ndarray
        w_0 … w_{n-1}, shape (n,).
    """
    w = np.empty(n)
    w[0] = 1.0
    k = np.arange(1, n)
    w[1:] = np.cumprod(1.0 - (order + 1.0) / k)
    return w


def gl_simulate(G: CommensurateTF, u, dt: float) -> np.ndarray:
    """Output of G to u (zero initial conditions) by Grünwald–Letnikov, full memory.

    Σ_i a_i D^{(n-i)α} y = Σ_j b_j D^{(m-j)α} u with D^β f(t_k) ≈ h^{-β} Σ_j w^{(β)}_j f_{k-j}.

    Parameters
    ----------
    G : CommensurateTF
        The model.
    u : array_like
        Input samples on t_k = k·dt, shape (N,).
    dt : float
        The step h in s.

    Returns
    -------
    numpy.ndarray
        y at the samples, shape (N,); first order in dt, O(N²) work.
    """
    u = np.asarray(u, dtype=float)
    N = u.size
    n, m, al = G.n, G.m, G.alpha
    wy = np.zeros(N)
    for i, a in enumerate(G.den):
        order = (n - i) * al
        wy += a * dt**-order * gl_weights(order, N)
    wu = np.zeros(N)
    for j, b in enumerate(G.num):
        order = (m - 1 - j) * al
        wu += b * dt**-order * gl_weights(order, N)
    # rhs_k = Σ_j wu_j u_{k-j}: a convolution, but computed in the loop as FOMCON does
    y = np.zeros(N)
    wy_rev = wy[::-1]
    wu_rev = wu[::-1]
    for k in range(N):
        hist_y = wy_rev[N - 1 - k : N - 1] @ y[:k] if k else 0.0
        rhs = wu_rev[N - 1 - k :] @ u[: k + 1]
        y[k] = (rhs - hist_y) / wy[0]
    return y
