"""An exact generator of open- and closed-loop logs with white or coloured output noise.

The held-out cases of the coloured-noise and feedback issue: the plant
G(s) = 2/(s^1.2 + 1.5 s^0.6 + 1) (α = 0.6), its input held between samples (ZOH) at
dt = 0.01 s, and in closed loop a discrete PI controller (kp 0.8, ki 0.5, the integral by the
rectangle rule at dt) on the measured output, following a multisine reference r.

Nothing here comes from fid. The output at the samples is the sum over the plant's exact step
response, y(t_k) = Σ_{j<k} (u_j − u_{j−1}) S(t_k − t_j) (exact for a held input from rest; S(0)
is 0, the plant being strictly proper, so y(t_k) needs only u before t_k and the controller can
close the loop sample by sample). S is the inverse Laplace transform of G(s)/s by the fixed
Talbot contour (Abate & Valkó 2004, M = 20 nodes), in double precision; G has no pole on the
principal sheet (its roots λ have |arg λ| = 138.6° > απ = 108°), so the contour wraps only the
branch cut of s^α. ``test_closed_loop_generator.py`` checks S against the mpmath oracle
(:func:`tests.reference.mpml.step_response`, ≤ 1e-11 measured 2e-13) and the loop against
a direct O(N²) recomputation.

The noise is added to the measured output (the controller sees it): white, or white through
0.5/(s + 0.5) (coloured: its exact discretisation, an AR(1) with pole e^{−0.5 dt}, started
stationary), scaled to ``snr_db`` on the noise-free output's variance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

NUM, DEN, ALPHA = (2.0,), (1.0, 1.5, 1.0), 0.6
#: θ = [a1, a2, b1] of the plant (fid's names, the monic denominator's leading 1 left out)
TRUTH = np.array([1.5, 1.0, 2.0])
DT, KP, KI = 0.01, 0.8, 0.5
TALBOT_NODES = 20


def step_talbot(t, num=NUM, den=DEN, alpha=ALPHA, nodes: int = TALBOT_NODES) -> np.ndarray:
    """The step response of N(s^α)/D(s^α) at the times t > 0 (0 at t = 0), fixed Talbot."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.zeros(t.size)
    pos = t > 0
    tt = t[pos][:, None]
    th = np.arange(1, nodes) * math.pi / nodes
    cot = 1 / np.tan(th)
    r = 2 * nodes / (5 * tt)
    s = r * th * (cot + 1j)
    sigma = th + (th * cot - 1) * cot

    def F(s):  # G(s)/s
        lam = s**alpha
        return np.polyval(num, lam) / (np.polyval(den, lam) * s)

    first = 0.5 * (F(r + 0j) * np.exp(r * tt)).real[:, 0]
    rest = np.sum((np.exp(tt * s) * F(s) * (1 + 1j * sigma)).real, axis=1)
    out[pos] = r[:, 0] / nodes * (first + rest)
    return out


@lru_cache(maxsize=8)
def step_table(n: int, dt: float = DT) -> np.ndarray:
    """S(k·dt), k = 0 … n − 1 (read-only)."""
    s = step_talbot(np.arange(n) * dt)
    s.setflags(write=False)
    return s


def multisine(n: int, dt: float = DT, *, seed: int = 0, band=(0.05, 5.0), sines: int = 24):
    """A unit-rms multisine over ``band`` rad/s (log-spaced lines, random phases)."""
    rng = np.random.default_rng(10_000 + seed)
    w = np.geomspace(*band, sines)
    t = np.arange(n) * dt
    x = np.sin(np.outer(t, w) + rng.uniform(0, 2 * np.pi, sines)).sum(axis=1)
    return x / np.sqrt(np.mean(x**2))


def coloured(n: int, rng: np.random.Generator, dt: float = DT, pole: float = 0.5):
    """Unit-variance white noise through pole/(s + pole), exactly discretised, stationary."""
    from scipy.signal import lfilter

    a = math.exp(-pole * dt)
    w = rng.standard_normal(n)
    v0 = rng.standard_normal() * (1 - a) / math.sqrt(1 - a * a)  # the stationary start
    v, _ = lfilter([1 - a], [1, -a], w, zi=[a * v0])
    return v / ((1 - a) / math.sqrt(1 - a * a))


def _simulate(r, v, loop: bool, kp=KP, ki=KI, dt=DT):
    """(u, y): the plant's exact output y at the samples, in closed loop u = PI(r − (y + v))."""
    n = r.size
    S = step_table(n, dt)
    u, y, du = np.zeros(n), np.zeros(n), np.zeros(n)
    integral, prev = 0.0, 0.0
    for k in range(n):
        if k:  # y_k = Σ_{j<k} Δu_j S(t_k − t_j)
            y[k] = float(np.dot(du[:k], S[k:0:-1]))
        if loop:
            e = r[k] - (y[k] + v[k])
            integral += dt * e
            u[k] = kp * e + ki * integral
        else:
            u[k] = r[k]
        du[k] = u[k] - prev
        prev = u[k]
    return u, y


def held_response(u, dt: float = DT) -> np.ndarray:
    """The plant's exact output at the samples for u held between them, from rest:
    y_k = Σ_{j<k} (u_j − u_{j−1}) S(t_k − t_j), by one FFT convolution (the open loop's
    :func:`_simulate`, O(N log N), to round-off the same)."""
    from scipy.signal import fftconvolve

    u = np.asarray(u, dtype=float)
    du = np.diff(np.concatenate([[0.0], u]))
    return fftconvolve(du, step_table(u.size, dt))[: u.size]


@dataclass(frozen=True)
class Case:
    """One generated log: the samples, the noise-free output and what made them."""

    t: np.ndarray
    r: np.ndarray
    u: np.ndarray
    y: np.ndarray  # measured: the plant's output plus the noise
    y_clean: np.ndarray
    noise: np.ndarray
    loop: bool
    kind: str


def case(n: int = 10_000, seed: int = 0, *, noise: str = "white", loop: bool = True,
         snr_db: float = 25.0, dt: float = DT) -> Case:  # fmt: skip
    """A log of ``n`` samples: ``noise`` "white" or "coloured", closed ``loop`` or open (u = r).

    The noise level is set on the noise-free log (the same r, no noise) so that
    var(y_clean)/var(v) = 10^{snr_db/10}; the seed draws the noise only (r is fixed by the
    seed too, through :func:`multisine`, so that each seed is a new experiment).
    """
    r = multisine(n, dt, seed=seed)
    _, clean = _simulate(r, np.zeros(n), loop, dt=dt)
    rng = np.random.default_rng(seed)
    v = rng.standard_normal(n) if noise == "white" else coloured(n, rng, dt)
    v = v * (np.std(clean) / np.std(v)) / 10 ** (snr_db / 20)
    u, y = _simulate(r, v, loop, dt=dt)
    return Case(np.arange(n) * dt, r, u, y + v, y, v, loop, noise)
