"""Logs with known truth shared by the reference tests and the command-line tests."""

import numpy as np

TRUTH = (5.0, 10.0, 1.0, 2.0)  # a1, a2, b1, b2 of G = (s^α + 2)/(s^2α + 5s^α + 10), α = 0.6


def nonuniform_log(n_intervals: int, *, seed: int = 5, noise: float = 0.01, delay: float = 0.0):
    """A non-uniform log of the paper's plant: intervals of 8…12 ms (on a 1 ms lattice), u held
    between the logged samples — as a logger that records every command change sees it — and
    y exact on the 1 ms grid (read at the sample times) plus white noise of std ``noise``;
    ``delay`` s of dead time on u (any τ: exact off the lattice too).

    Returns (k, t, u, y): k the sample indices on the 1 ms lattice, t = k·1 ms.
    """
    from fid.fractional import CommensurateTF, simulate

    rng = np.random.default_rng(seed)
    k = np.concatenate([[0], np.cumsum(rng.integers(8, 13, size=n_intervals))])
    tk = k * 1e-3
    u = np.sin(0.9 * tk) + 0.6 * np.sin(3.1 * tk + 1) + 0.3 * np.sin(7.3 * tk)
    u_fine = u[np.searchsorted(k, np.arange(k[-1] + 1), side="right") - 1]
    y = simulate(CommensurateTF([1, 2], [1, 5, 10], 0.6), u_fine, 1e-3, delay=delay).y[k]
    y = y + noise * rng.standard_normal(y.size)
    return k, tk, u, y


# Two inputs through a common second-order denominator (issue 10's several-input case):
# y = N1/D u1(t − τ1) + N2/D u2(t − τ2), u1 held (a PRBS), u2 linear between samples (a sum of
# sines); TWO_INPUT_TRUTH = a1 a2 b1 b2 b1_u2
TWO_INPUT_ALPHA, TWO_INPUT_DEN = 0.7, [1.0, 3.0, 2.5]
TWO_INPUT_NUMS = ([1.0, 2.0], [0.5])
TWO_INPUT_TRUTH = np.array([3.0, 2.5, 1.0, 2.0, 0.5])


def _two_input_response(u1, u2, dt, hows, taus):
    from fid.fractional import CommensurateTF, simulate

    y = np.zeros(u1.size)
    for num, u, how, tau in zip(TWO_INPUT_NUMS, (u1, u2), hows, taus, strict=True):
        G = CommensurateTF(num, TWO_INPUT_DEN, TWO_INPUT_ALPHA)
        y = y + simulate(G, u, dt, intersample=how, delay=tau).y
    return y


def two_input_log(
    taus=(0.0, 0.0), hows=("zoh", "foh"), *, u0=0.0, y0=0.0, noise=0.0, seed=0, u0_2=0.0
):
    """The two-input log at dt = 0.01 s, N = 3001, exact from fid's simulator: u1 = u0 + a
    PRBS, u2 = u0_2 + sines (the plant at rest at (u0, u0_2, y0)), y = y0 + the response (+
    white noise of std ``noise``)."""
    from fid.types import Signals, Source

    dt, N = 0.01, 3001
    t = dt * np.arange(N)
    rng = np.random.default_rng(3)
    e1 = np.repeat(rng.choice([-1.0, 1.0], N // 40 + 1), 40)[:N]  # the deviation u1 − u0
    u2 = np.sin(0.9 * t) + 0.6 * np.sin(2.7 * t + 0.4) + 0.3 * np.sin(6.1 * t)
    y = y0 + _two_input_response(e1, u2, dt, hows, taus)
    if noise:
        y = y + noise * np.random.default_rng(seed).standard_normal(N)
    return Signals(
        t=t, u=(u0 + e1, u0_2 + u2), y=y, names={"t": "t", "u": "u1", "y": "y"},
        source=Source("mem", "0", "csv"), dt=dt, input_names=("u1", "u2"),
    )  # fmt: skip


def nonuniform_two_input_log(taus=(0.0, 0.0)):
    """The two-input plant on a non-uniform log: intervals of 7 … 13 ms on a 1 ms lattice, u1
    held and u2 linear between the kept samples, simulated exactly on the lattice (with the
    delays), y read at the samples."""
    from fid.types import Signals, Source

    h, n_fine = 0.001, 20001
    rng = np.random.default_rng(5)
    steps = rng.integers(7, 14, size=n_fine // 7)
    rows = np.concatenate([[0], np.cumsum(steps)])
    rows = rows[rows < n_fine]
    g = np.arange(rows[-1] + 1)
    t = h * g
    u1_s = np.repeat(rng.choice([-1.0, 1.0], rows.size // 30 + 1), 30)[: rows.size]
    u2_s = np.sin(0.9 * t[rows]) + 0.5 * np.sin(2.3 * t[rows] + 0.3)
    u1_g = u1_s[np.searchsorted(rows, g, side="right") - 1]
    u2_g = np.interp(g, rows, u2_s)
    y_g = _two_input_response(u1_g, u2_g, h, ("zoh", "foh"), taus)
    return Signals(
        t=t[rows], u=(u1_s, u2_s), y=y_g[rows], names={"t": "t", "u": "u1", "y": "y"},
        source=Source("mem", "0", "csv"), dt=None, input_names=("u1", "u2"),
    )  # fmt: skip


def theta_all(est):
    """a, b and every other input's numerator of an estimate, in TWO_INPUT_TRUTH's order."""
    return np.concatenate([est.a, *est.numerators])
