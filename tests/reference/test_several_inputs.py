"""Several inputs (MISO): y = N1/D u1 + N2/D u2 with a common denominator.

The reference is the exact simulation itself (each N_i/D u_i simulated by
:func:`fid.fractional.simulate`, which tests/reference/test_simulate_exact.py checks against
mpmath and scipy): on noise-free data srivc and oe must recover θ to ≤ 1e-6 (the issue's bound;
they reach ~1e-12 — their fixed point is the exact output error, zero on exact data). ls is
biased even without noise (y is taken linear between samples, and it is not), so its bound is
the looser relative 1e-3 it meets here.
"""

import numpy as np
import pytest

from fid.fractional import CommensurateTF, simulate
from fid.pipeline import fit_run
from fid.search.alpha_order import XATOL
from fid.spec import build_spec
from tests.reference.logs import (
    TWO_INPUT_ALPHA,
    TWO_INPUT_DEN,
    TWO_INPUT_NUMS,
    TWO_INPUT_TRUTH,
    nonuniform_two_input_log,
    theta_all,
    two_input_log,
)

ALPHA, DEN, (NUM1, NUM2) = TWO_INPUT_ALPHA, TWO_INPUT_DEN, TWO_INPUT_NUMS
TRUE = TWO_INPUT_TRUTH  # a1 a2 b1 b2 b1_u2
DT, N = 0.01, 3001


def _inputs():
    s = two_input_log()
    return s.t, s.u, s.inputs[1]


def _signals(y_noise=0.0, seed=0, hows=("zoh", "foh")):
    return two_input_log(hows=hows, noise=y_noise, seed=seed)


_theta = theta_all


@pytest.fixture(scope="module")
def noise_free():
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="ls,srivc,oe")
    return fit_run(_signals(), spec)


@pytest.mark.parametrize("method", ["srivc", "oe"])
def test_noise_free_two_inputs_exact(noise_free, method):
    est = noise_free.results[method].estimate
    assert est.theta_names[:5] == ("a1", "a2", "b1", "b2", "b1_u2")
    np.testing.assert_allclose(_theta(est), TRUE, rtol=0, atol=1e-6)


def test_noise_free_ls_close(noise_free):
    np.testing.assert_allclose(_theta(noise_free.results["ls"].estimate), TRUE, rtol=1e-3)


def test_contributions_add_up_to_y_hat(noise_free):
    r = noise_free.results["oe"]
    assert len(r.contributions) == 2
    # from rest, no x(0): ŷ is exactly the sum of the two shares (same simulations)
    np.testing.assert_allclose(sum(r.contributions), r.y_hat, rtol=0, atol=1e-12)
    # and each share is the true N_i/D u_i to the accuracy of θ (1e-6 relative)
    t, u1, u2 = _inputs()
    true2 = simulate(CommensurateTF(NUM2, DEN, ALPHA), u2, DT, intersample="foh").y
    assert np.max(np.abs(r.contributions[1] - true2)) < 1e-6 * np.max(np.abs(true2))


def test_single_input_methods_skipped_with_a_warning(noise_free):
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh")
    rec = fit_run(_signals(), spec)
    assert "rls" not in rec.results and "nc-ls" not in rec.results
    assert any(w.startswith("rls: skipped") for w in rec.warnings)
    assert rec.observer is None and rec.observer_fixed is None


def test_one_m_applies_to_every_input_and_alpha_search():
    # m = 2 for both inputs: the second input's b1_u2 is then 0 (its true numerator has one
    # coefficient), α searched jointly; noise-free, so α is within the search's step XATOL
    # and θ within what that α error moves it (1e-3)
    spec = build_spec(alpha="auto", n=2, m=2, intersample="zoh,foh", methods="srivc")
    est = fit_run(_signals(), spec).results["srivc"].estimate
    assert est.structure.ms[1:] == (2,)
    assert abs(est.structure.alpha - ALPHA) < XATOL
    np.testing.assert_allclose(est.numerators[1], [0.0, 0.5], atol=1e-3)


def test_noisy_two_inputs_within_their_standard_errors():
    # 30 dB on one record: each parameter within 4 σ (a 1-in-15 000 chance per parameter
    # for a correct σ); the Monte Carlo coverage is in benchmarks/accuracy.py
    clean = _signals()
    sd = np.std(clean.y) / 10 ** (30 / 20)
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc,oe")
    rec = fit_run(_signals(sd, seed=11), spec)
    for m in ("srivc", "oe"):
        est = rec.results[m].estimate
        std = np.concatenate([est.std_a, *est.std_numerators])
        assert np.all(np.abs(_theta(est) - TRUE) < 4 * std), (m, _theta(est), std)


def test_non_uniform_two_inputs_exact():
    # a non-uniform log consistent with the assumptions: u1 held and u2 linear between the
    # kept samples, simulated exactly on the 1 ms grid they lie on, y read at the samples.
    # fid's grid (median interval / 10 = 1 ms here) holds each input as stated, so srivc
    # recovers θ to the 1e-6 (measured 5e-13 relative: at convergence its equation
    # error is the output error, zero here, whatever y does between samples)
    sig = nonuniform_two_input_log()
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc")
    rec = fit_run(sig, spec)
    assert "non-uniform" in rec.grid_note
    err = np.max(np.abs(_theta(rec.results["srivc"].estimate) / TRUE - 1))
    assert err < 1e-6, err


def test_residuals_are_tested_against_every_input():
    # n = 1 cannot follow the second-order plant: the residuals follow u2 (42 of 51 lags
    # outside the 99 % bounds, measured); the right structure gives no such warning
    noisy = _signals(np.std(_signals().y) / 10 ** (30 / 20), seed=2)
    wrong = fit_run(noisy, build_spec(alpha=ALPHA, n=1, m="1,1", intersample="zoh,foh",
                                      methods="srivc"))  # fmt: skip
    assert any("correlate with input 'u2'" in w for w in wrong.warnings)
    right = fit_run(noisy, build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh",
                                      methods="srivc"))  # fmt: skip
    assert not any("correlate with input" in w for w in right.warnings)
