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
