"""Mittag-Leffler functions against closed forms and the mpmath series oracle.

Tolerances: pymittagleffler is accurate to ~1e-15; we allow 1e-13 relative on closed forms
(argument scaling and the identity itself cost a few ulps) and 1e-12 on max(1, |E|) against the
oracle for the derived functions (derivatives combine up to four E_{α,β-j} and divide by (αz)^k).
"""

import numpy as np
import pytest
from scipy.special import erfcx

from fid.fractional import mittag_leffler, ml_derivative, prabhakar
from tests.reference import mpml


def test_e11_is_exp_real_and_complex():
    z = np.concatenate([np.linspace(-30, 5, 301), [0.0], -np.geomspace(25, 700, 40)])
    np.testing.assert_allclose(mittag_leffler(z, 1.0, 1.0), np.exp(z), rtol=1e-13, atol=1e-300)
    zc = np.linspace(-5, 2, 50) + 1j * np.linspace(-3, 3, 50)
    np.testing.assert_allclose(mittag_leffler(zc, 1.0, 1.0), np.exp(zc), rtol=1e-13)


def test_e21_of_minus_z_squared_is_cos():
    z = np.linspace(0, 10, 201)
    np.testing.assert_allclose(mittag_leffler(-(z**2), 2.0, 1.0), np.cos(z), atol=1e-13)


def test_e_half_of_minus_z_is_erfcx():
    z = np.concatenate([np.linspace(0, 2, 101), np.geomspace(2, 1e4, 100)])
    np.testing.assert_allclose(mittag_leffler(-z, 0.5, 1.0), erfcx(z), rtol=1e-13)


def test_real_in_real_out_and_shape():
    z = np.linspace(-3, 0, 12).reshape(3, 4)
    out = mittag_leffler(z, 0.6, 1.6)
    assert out.shape == (3, 4) and out.dtype == np.float64
    assert np.iscomplexobj(mittag_leffler(z + 0j, 0.6, 1.6))


def test_near_zero_is_accurate_where_the_compiled_special_case_is_not():
    # pymittagleffler's α=1, β=2 path is (e^z-1)/z: NaN at 0 and 8e-8 off at 1e-10.
    z = np.array([0.0, 1e-300, 1e-20, 1e-10, -1e-8, 0.5])
    np.testing.assert_allclose(
        mittag_leffler(z, 1.0, 2.0), np.expm1(z) / np.where(z, z, 1) + (z == 0), rtol=1e-15
    )


def test_nonpositive_beta_via_shift_identity():
    z = np.array([-3.0, -0.5, 0.0, 0.7])
    for beta in (0.0, -0.4):
        ref = [mpml.ml(v, 0.6, beta).real for v in z]
        np.testing.assert_allclose(mittag_leffler(z, 0.6, beta), ref, rtol=1e-13, atol=1e-15)


CASES = [
    (alpha, z)
    for alpha in (0.3, 0.5, 0.6, 0.9, 1.0)
    for z in (-0.3, -0.99, -1.01, -3.0, -10.0, -20.0, -2.5 + 1.936j, 0.5, 3j, -6 - 2j)
    if abs(z) ** (1 / alpha) <= 1500  # keeps the oracle's precision below ~700 digits
]


@pytest.mark.parametrize(
    "alpha,z",
    [
        # the oracle's cost grows with |z|^(1/α): the two largest take 1-10 s each
        pytest.param(a, z, marks=pytest.mark.slow) if abs(z) ** (1 / a) > 300 else (a, z)
        for a, z in CASES
    ],
)
@pytest.mark.parametrize("gamma", [1, 2, 3])
def test_prabhakar_against_mpmath_series(alpha, z, gamma):
    for beta in (alpha * gamma + 1, alpha * gamma + 2, alpha * gamma, 1.0):
        ref = mpml.ml(z, alpha, beta, gamma)
        val = prabhakar(np.array([z]), alpha, beta, gamma)[0]
        assert abs(val - ref) <= 1e-12 * max(1.0, abs(ref)), (alpha, beta, gamma, z, val, ref)


def test_derivative_is_continuous_across_the_series_boundary():
    # The derivative switches from series (|z| ≤ 1) to the closed form (|z| > 1): it must be
    # continuous there to the oracle's accuracy.
    z = np.array([-1.0 + 1e-12, -1.0 - 1e-12])
    d = ml_derivative(z, 0.6, 1.6, 1)
    assert abs(d[0] - d[1]) < 1e-12


def test_invalid_arguments_are_rejected():
    with pytest.raises(ValueError, match="alpha"):
        mittag_leffler([1.0], 0.0)
    with pytest.raises(ValueError, match="gamma"):
        prabhakar([1.0], 0.5, 1.0, 0)


# Large |z|: fid sums the asymptotic expansion (accepting a point only when two consecutive terms
# are below 1e-17 of the sum). Oracle: Talbot inversion of the Laplace transform in mpmath at 40
# digits, independent of both the series and Garrappa's algorithm. Tolerance 1e-13 relative: the
# expansion itself is good to ~1e-16; the rest is the float argument.
# E_{1,1} = e^z has no algebraic tail and underflows the oracle: it is checked in closed form.
LARGE = sorted(
    {(a, b) for a in (0.3, 0.5, 0.6, 0.9, 1.0) for b in (a, a + 1, a + 2, 1.0, 2 * a + 1)}
    - {(1.0, 1.0)}
)


@pytest.mark.parametrize("alpha,beta", LARGE)
def test_asymptotic_region_against_talbot(alpha, beta):
    for x in (25.0, 30.0, 80.0, 700.0, 5000.0):
        ref = mpml.ml_laplace(-x, alpha, beta)
        val = mittag_leffler(np.array([-x]), alpha, beta)[0]
        assert abs(val - ref) <= 1e-13 * abs(ref), (alpha, beta, x, val, ref)


def test_asymptotic_region_complex_against_garrappa():
    # off the real axis (the arguments λ t^α of complex roots), including the sector
    # απ/2 < |arg z| < απ where the exponential term matters; pymittagleffler agrees to 1e-10
    # there (it is the less accurate of the two for tiny values, see the real-axis test).
    from pymittagleffler import mittag_leffler as garrappa

    for alpha in (0.5, 0.6, 0.9):
        for beta in (alpha, alpha + 1, 1.0):
            for ang in (2.48, 2.0, 0.55 * alpha * np.pi + 0.4):
                z = np.geomspace(25, 3000, 50) * np.exp(1j * ang)
                ref = np.asarray(garrappa(z, alpha, beta))
                val = mittag_leffler(z, alpha, beta)
                assert np.max(np.abs(val - ref) / np.abs(ref)) <= 1e-10


def test_terms_at_poles_of_gamma_do_not_stop_the_sum_early():
    # β - αk = 0.6 - 0.6·6 rounds to -3.0000000000000004: a tiny, non-zero term that once made
    # the sum stop at k = 5 (6e-7 relative error at z = -30).
    ref = mpml.ml_laplace(-30.0, 0.6, 0.6)
    assert abs(mittag_leffler(np.array([-30.0]), 0.6, 0.6)[0] - ref) <= 1e-13 * abs(ref)
