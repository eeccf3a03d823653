"""Standard errors on coloured residuals: the AR-sandwich covariance of srivc and oe.

Held-out cases from the exact generator (tests/reference/closed_loop.py): G(s) = 2/(s^1.2 +
1.5 s^0.6 + 1), N = 10000, 25 dB, noise white or white through 0.5/(s + 0.5). The Monte Carlo
with every method, open and closed loop, is ``make bench-accuracy`` (benchmarks/accuracy_noise.py);
these are its fixed-seed cut-downs.
"""

import numpy as np
import pytest
from scipy.linalg import toeplitz
from scipy.signal import lfilter

from fid.estimate import least_squares, output_error, srivc
from fid.estimate._noise import WHITE, colour_of, fit_arma, sandwich, select_arma
from fid.prefilter import make_grid, prefilter
from fid.types import FilterSpec, ModelStructure, NoiseModel, Signals, Source
from tests.reference.closed_loop import TRUTH, case

ST = ModelStructure(0.6, 2, 1)
F = FilterSpec("svf", coefficients=(2.0, 1.0))
SEEDS = range(20)


def grid_of(c):
    s = Signals(c.t, c.u, c.y, {"u": "u"}, Source("sim", "", "parquet"), 0.01)
    return make_grid(s, "zoh")


def fit_srivc(c):
    g = grid_of(c)
    ls = least_squares(prefilter(g, ST, F))
    return g, srivc(g, ST, ls.a, ls.b)


def coverage(ests):
    hits = [np.abs(e.theta[:3] - TRUTH) <= 1.96 * np.sqrt(np.diag(e.cov))[:3] for e in ests]
    return np.mean(hits, axis=0)


@pytest.fixture(scope="module")
def coloured_open_loop():
    return [fit_srivc(case(10_000, s, noise="coloured", loop=False)) for s in SEEDS]


def test_srivc_and_oe_intervals_cover_on_coloured_noise(coloured_open_loop):
    # Issue 22's "done when": ≥ 85 % coverage of the 95 % intervals on coloured residuals
    # (white-noise standard errors covered 10–40 % here). Measured over these 20 seeds:
    # srivc 95/100/95 % for a1/a2/b1, oe 100 % on the first 10; an exact 95 % interval
    # reaches 17 of 20 (85 %) with probability 0.98
    ests = [e for _, e in coloured_open_loop]
    assert all(e.covariance == "coloured AR(1)" for e in ests)
    assert np.all(coverage(ests) >= 0.85)
    oe = [output_error(g, ST, e.a, e.b, alpha_free=False) for g, e in coloured_open_loop[:10]]
    assert all(e.covariance.startswith("coloured") for e in oe)
    assert np.all(coverage(oe) >= 0.8)  # 10 seeds: 8 of 10 at least (measured 10 of 10)


def test_coloured_standard_errors_match_the_spread(coloured_open_loop):
    # the stated standard error against the seeds' spread of a1, a2, b1: measured ratios
    # 1.10/1.23/1.24 (the sd of 20 seeds is itself ±16 %); white-noise ones were ~0.1
    ests = [e for _, e in coloured_open_loop]
    theta = np.array([e.theta[:3] for e in ests])
    se = np.mean([np.sqrt(np.diag(e.cov))[:3] for e in ests], axis=0)
    ratio = se / theta.std(axis=0, ddof=1)
    assert np.all((ratio > 0.7) & (ratio < 2.0)), ratio


def test_white_noise_keeps_the_white_covariance():
    # white residuals pass the whiteness test and keep σ̂²(ZᵀZ)⁻¹ unchanged (the test's
    # false-alarm rate is ~1 %: none among 20 seeds, coverage 95 % each)
    for s in range(5):
        _, e = fit_srivc(case(10_000, s, noise="white", loop=False))
        assert e.covariance == "white" and e.noise is None
        assert not any("not white" in n for n in e.notes)


def test_the_note_says_which_covariance(coloured_open_loop):
    e = coloured_open_loop[0][1]
    assert any("coloured-noise (sandwich)" in n and "AR(1)" in n for n in e.notes)
    assert e.noise is not None and e.noise.order == (1, 0)
    assert e.noise.d[1] == pytest.approx(-np.exp(-0.005), abs=5e-3)


def test_sandwich_against_the_explicit_matrices():
    # σ²(ZᵀΦ)⁻¹ZᵀHHᵀZ(ZᵀΦ)⁻ᵀ with H the explicit lower-triangular Toeplitz of C/D's impulse
    # response (N = 300): equal to round-off (1e-12 relative)
    rng = np.random.default_rng(0)
    N = 300
    Phi, Z = rng.standard_normal((N, 3)), rng.standard_normal((N, 3))
    Z = Z + Phi
    noise = NoiseModel(d=np.array([1, -0.8, 0.15]), c=np.array([1, 0.4]), sigma2=2.0)
    h = lfilter(noise.c, noise.d, np.eye(N)[0])
    H = np.tril(toeplitz(h))
    M = np.linalg.inv(Z.T @ Phi)
    ref = 2.0 * M @ Z.T @ H @ H.T @ Z @ M.T
    assert np.allclose(sandwich(Phi, Z, noise), ref, rtol=1e-12, atol=0)
    # white: Gauss–Newton's σ²(JᵀJ)⁻¹ itself
    J = Phi
    assert np.allclose(sandwich(J, J, WHITE), np.linalg.inv(J.T @ J), rtol=1e-12, atol=0)


def test_burg_and_arma_recover_known_models():
    # AR(2) and ARMA(1,1) of 20000 samples: coefficients within 0.03 (their standard errors
    # are ~0.005–0.01), BIC picks the true orders
    rng = np.random.default_rng(4)
    e = rng.standard_normal(20_000)
    ar2 = lfilter([1], [1, -1.2, 0.5], e)
    m = colour_of(ar2)
    assert m.order == (2, 0)
    assert np.allclose(m.d, [1, -1.2, 0.5], atol=0.03)
    assert m.sigma2 == pytest.approx(1.0, rel=0.05)
    arma = lfilter([1, 0.5], [1, -0.7], e)
    f = fit_arma(arma, 1, 1)
    assert np.allclose(f.d, [1, -0.7], atol=0.03) and np.allclose(f.c, [1, 0.5], atol=0.03)
    assert select_arma(arma).order == (1, 1)
    assert colour_of(e).order == (0, 0)
