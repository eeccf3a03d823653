"""Exact simulation of commensurate fractional systems on a uniform grid.

With the input interpolated between samples — held (ZOH) or linear (FOH) — the sampled response
is a discrete convolution of the input increments with the step response S (ZOH),

    y_k = Σ_j (u_j - u_{j-1}) S(t_k - t_j),

or of the slope increments with the ramp response R (FOH),

    y_k = u_0 S(t_k) + Σ_j (m_j - m_{j-1}) R(t_k - t_j),   m_j = (u_{j+1} - u_j)/dt.

S and R come from Mittag-Leffler functions (``_kernels``), the convolution from FFT: exact at the
samples up to round-off, O(N log N).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SpecError
from ._kernels import PoleSet, poles_of, rational_response
from ._realization import canonical_state_numerators
from ._tf import CommensurateTF

__all__ = [
    "INTERSAMPLE",
    "TimeResponse",
    "causal_convolve",
    "check_grid",
    "interpolated_response",
    "simulate",
]

INTERSAMPLE = ("zoh", "foh")


class TimeResponse:
    """Result of :func:`simulate`: time-first arrays.

    Attributes
    ----------
    t : ndarray (N,)
    u : ndarray (N,)
    y : ndarray (N,)      output y = x1
    x : ndarray (N, n)    pseudo-state of the observable canonical form (9)
    """

    __slots__ = ("t", "u", "y", "x")

    def __init__(self, t, u, y, x) -> None:
        self.t, self.u, self.y, self.x = t, u, y, x
        for a in (t, u, y, x):
            a.setflags(write=False)


def check_grid(dt: float, n_samples: int) -> float:
    """Validate a uniform grid: dt > 0 finite, at least two samples."""
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        raise SpecError(f"dt must be a positive number, got {dt!r}") from None
    if not (math.isfinite(dt) and dt > 0):
        raise SpecError(f"dt must be a positive finite number of seconds, got {dt}")
    if n_samples < 2:
        raise SpecError(f"need at least 2 samples, got {n_samples}")
    return dt


def causal_convolve(x: np.ndarray, kernels: np.ndarray) -> np.ndarray:
    """First N terms of the convolution of x (N,) with each column of kernels (N, k) by FFT."""
    from scipy import fft

    x = np.asarray(x, dtype=float)
    kernels = np.asarray(kernels, dtype=float)
    single = kernels.ndim == 1
    K = kernels[:, None] if single else kernels
    n = x.size
    nfft = fft.next_fast_len(2 * n - 1, real=True)
    X = fft.rfft(x, nfft)
    out = fft.irfft(fft.rfft(K, nfft, axis=0) * X[:, None], nfft, axis=0)[:n]
    return out[:, 0] if single else out


def interpolated_response(
    nums, poles: PoleSet, alpha: float, u: np.ndarray, dt: float, intersample: str = "zoh"
) -> np.ndarray:
    """Exact sampled response of N_k(s^α)/Π(s^α - λ_i)^{m_i} to u interpolated between samples.

    Zero initial conditions, u(t) = 0 for t < 0 (so a ZOH input with u_0 ≠ 0 is a step at t=0).

    Returns
    -------
    ndarray, shape (N, k) (or (N,) for one numerator).
    """
    if intersample not in INTERSAMPLE:
        raise SpecError(f"intersample must be one of {', '.join(INTERSAMPLE)}, got {intersample!r}")
    u = np.asarray(u, dtype=float)
    t = dt * np.arange(u.size)
    if intersample == "zoh":
        S = rational_response(nums, poles, alpha, 1.0, t)
        return causal_convolve(np.diff(u, prepend=0.0), S)
    S = rational_response(nums, poles, alpha, 1.0, t)
    R = rational_response(nums, poles, alpha, 2.0, t)
    slope = np.zeros_like(u)
    slope[:-1] = np.diff(u) / dt
    # the slope on the last interval does not reach any sample
    out = causal_convolve(np.diff(slope, prepend=0.0), R)
    return out + (u[0] * S if S.ndim == 1 else u[0] * S)


def simulate(
    G: CommensurateTF,
    u,
    dt: float,
    *,
    x0=None,
    intersample: str = "zoh",
) -> TimeResponse:
    """Simulate G from sampled input u on the grid t_k = k·dt, exactly at the samples.

    Parameters
    ----------
    G : CommensurateTF
        Must be stable (Matignon); an unstable model raises :class:`~fid.errors.UnstableError`.
    u : array_like (N,)
        Input samples, finite.
    dt : float
        Sample interval (s).
    x0 : array_like (n,), optional
        Initial pseudo-state of the observable canonical form (Caputo: the free response is
        E_α(A t^α) x0). Default zero.
    intersample : {"zoh", "foh"}
        How u moves between samples: held (zero-order hold) or linear.

    Returns
    -------
    TimeResponse
        t, u, y (= x1) and x (N, n).
    """
    G.check_stable()
    u = np.array(u, dtype=float).reshape(-1)
    dt = check_grid(dt, u.size)
    bad = np.flatnonzero(~np.isfinite(u))
    if bad.size:
        raise SpecError(f"input u must be finite, got {u[bad[0]]} at sample {bad[0]}")
    n = G.n
    B = np.zeros(n)
    B[n - G.m :] = G.b
    poles = poles_of(G.den)
    x = interpolated_response(canonical_state_numerators(G.den, B), poles, G.alpha, u, dt,
                              intersample)
    t = dt * np.arange(u.size)
    if x0 is not None:
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.size != n:
            raise SpecError(f"x0 must have n={n} entries, got {x0.size}")
        if not np.all(np.isfinite(x0)):
            raise SpecError(f"x0 must be finite, got {x0.tolist()}")
        if np.any(x0 != 0):
            x = x + rational_response(canonical_state_numerators(G.den, x0), poles, G.alpha,
                                      1.0 - G.alpha, t)
    return TimeResponse(t, u, x[:, 0].copy(), x)
