"""The exact open/closed-loop generator (tests/reference/closed_loop.py) against its oracles."""

import numpy as np
import pytest

from tests.reference import mpml
from tests.reference.closed_loop import ALPHA, DEN, DT, KI, KP, NUM, case, step_talbot


@pytest.mark.parametrize("t", [0.01, 0.1, 1.0, 5.0, 20.0, 60.0, 100.0])
def test_talbot_step_response_matches_the_mpmath_oracle(t):
    # fixed Talbot, 20 nodes in double precision: measured ≤ 2e-13 against the 20-digit
    # mpmath series Σ r_i t^α E_{α,α+1}(λ_i t^α); 1e-11 leaves round-off room on other CPUs
    ref = mpml.step_response(list(NUM), list(DEN), ALPHA, t)
    assert abs(step_talbot([t])[0] - ref) < 1e-11


def test_the_plant_has_no_pole_on_the_principal_sheet():
    # what lets the Talbot contour wrap only the branch cut
    assert not mpml.has_principal_sheet_poles(list(DEN), ALPHA)


@pytest.mark.parametrize("loop", [True, False])
def test_the_log_is_the_step_response_sum_and_the_controller_law(loop):
    # an O(N²) recomputation by a Toeplitz matrix of S: y_k = Σ_{j<k} Δu_j S(t_k − t_j), and
    # u_k = kp e_k + ki dt Σ_{j≤k} e_j with e = r − y_measured; both to round-off (1e-12 on
    # outputs of order 1: sums of ≤ 400 terms of order 1)
    c = case(400, seed=3, noise="coloured", loop=loop)
    S = step_talbot(np.arange(400) * DT)
    du = np.diff(np.concatenate([[0.0], c.u]))
    k = np.arange(400)
    T = np.where(k[:, None] > k[None, :], S[np.abs(k[:, None] - k[None, :])], 0.0)
    assert np.max(np.abs(T @ du - c.y_clean)) < 1e-12
    assert np.allclose(c.y, c.y_clean + c.noise, rtol=0, atol=1e-15)
    if loop:
        e = c.r - c.y
        assert np.max(np.abs(c.u - (KP * e + KI * DT * np.cumsum(e)))) < 1e-12
    else:
        assert np.array_equal(c.u, c.r)


def test_noise_level_and_colour():
    # 25 dB on the noise-free output's variance (by construction, to round-off); the coloured
    # noise is an AR(1) with pole e^{-0.5 dt}: its lag-1 autocorrelation is 0.995 (± 0.005 at
    # N = 10000 for a pole this close to 1)
    c = case(10_000, seed=1, noise="coloured", loop=False)
    assert np.var(c.y_clean) / np.var(c.noise) == pytest.approx(10**2.5, rel=1e-9)
    v = c.noise - c.noise.mean()
    rho1 = float(v[1:] @ v[:-1] / (v @ v))
    assert rho1 == pytest.approx(np.exp(-0.5 * DT), abs=5e-3)


def test_the_fft_response_is_the_step_response_sum():
    # held_response (one FFT convolution) against the sample-by-sample sum of the open loop:
    # the same to round-off (1e-12 on outputs of order 1)
    from tests.reference.closed_loop import held_response

    c = case(2000, seed=1, noise="white", loop=False)
    assert np.max(np.abs(held_response(c.u) - c.y_clean)) < 1e-12
