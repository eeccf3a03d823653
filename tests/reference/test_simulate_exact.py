"""Exact simulation against closed forms, mpmath oracles and scipy (α = 1).

Required accuracy (issue 2): at dt = 0.01 on [0, 20], step input, max abs error ≤ 1e-8 of the
steady-state value for α ∈ {0.3, 0.5, 0.6, 0.9, 1.0}. The simulator is exact at the samples, so
the only error is that of the Mittag-Leffler evaluations and of FFT round-off (~1e-14); 1e-8 is
the issue's bound and we assert it as stated.
"""

import numpy as np
import pytest
from scipy import signal
from scipy.linalg import expm
from scipy.special import erfcx

from fid.fractional import CommensurateTF, gl_simulate, observable_canonical, simulate
from tests.reference import mpml

DT, T = 0.01, 20.0
N = int(round(T / DT)) + 1
t = DT * np.arange(N)


def test_half_order_lag_step_is_one_minus_erfcx():
    # 1/(s^0.5 + 1): step response 1 - E_{1/2}(-√t) = 1 - erfcx(√t); steady state 1.
    r = simulate(CommensurateTF([1], [1, 1], 0.5), np.ones(N), DT)
    assert np.max(np.abs(r.y - (1 - erfcx(np.sqrt(t))))) <= 1e-8 * 1.0


# The paper's plant and a second-order lag; distinct roots. Oracle on 21 samples (denser near
# t = 0, where the response is steepest): Talbot inversion of G(s)/s in mpmath when no pole lies
# on the principal sheet (independent of partial fractions), else the high-precision series.
SAMPLES = np.unique(np.concatenate([[1, 3, 10, 30], np.linspace(0, N - 1, 17).astype(int)]))


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.6, 0.9, 1.0])
@pytest.mark.parametrize("num,den", [([1, 2], [1, 5, 10]), ([3], [1, 1.5, 2])])
def test_step_response_against_mpmath(alpha, num, den):
    G = CommensurateTF(num, den, alpha)
    y = simulate(G, np.ones(N), DT).y
    ref = np.array([mpml.step_oracle(num, den, alpha, float(t[k])) for k in SAMPLES])
    steady = abs(G.dcgain())
    assert np.max(np.abs(y[SAMPLES] - ref)) <= 1e-8 * steady


def test_double_root_step_against_prabhakar_oracle():
    # 1/(s^α + 2)^2: step response t^{2α} E^2_{α,2α+1}(-2 t^α) — exercises the repeated-root path.
    alpha = 0.6
    y = simulate(CommensurateTF([1], [1, 4, 4], alpha), np.ones(N), DT).y
    ref = [
        mpml.ml(-2 * t[k] ** alpha, alpha, 2 * alpha + 1, 2).real * t[k] ** (2 * alpha)
        for k in SAMPLES
    ]
    assert np.max(np.abs(y[SAMPLES] - ref)) <= 1e-8 * 0.25


def test_alpha_one_equals_scipy_zoh_discretisation():
    num, den = [1, 2], [1, 5, 10]
    u = np.sin(0.7 * t) + np.sign(np.sin(2.3 * t))  # smooth plus switching
    y = simulate(CommensurateTF(num, den, 1.0), u, DT).y
    _, yd = signal.dlsim(signal.cont2discrete((num, den), DT, method="zoh"), u)
    assert np.max(np.abs(y - yd[:, 0])) <= 1e-11


def test_alpha_one_linear_interpolation_equals_scipy_lsim():
    num, den = [1, 2], [1, 5, 10]
    u = np.sin(0.7 * t) + np.cos(3.1 * t)
    y = simulate(CommensurateTF(num, den, 1.0), u, DT, intersample="foh").y
    _, yl, _ = signal.lsim((num, den), u, t, interp=True)
    assert np.max(np.abs(y - yl)) <= 1e-11


def test_free_response_alpha_one_is_matrix_exponential():
    G = CommensurateTF([1, 2], [1, 5, 10], 1.0)
    A = observable_canonical(G).A
    x0 = np.array([0.01, 0.01])
    r = simulate(G, np.zeros(N), DT, x0=x0)
    ref = np.array([expm(A * tk) @ x0 for tk in t[::50]])
    assert np.max(np.abs(r.x[::50] - ref)) <= 1e-14


def test_free_response_half_order_is_erfcx():
    # D^{1/2} x = -x, x(0) = 1: x(t) = E_{1/2}(-√t) = erfcx(√t).
    r = simulate(CommensurateTF([1], [1, 1], 0.5), np.zeros(N), DT, x0=[1.0])
    assert np.max(np.abs(r.y - erfcx(np.sqrt(t)))) <= 1e-13


def test_free_response_paper_plant_against_mpmath():
    # x(t) = E_α(A t^α) x0 through eigen-decomposition in mpmath (A has distinct eigenvalues).
    alpha, x0 = 0.6, np.array([0.01, 0.01])
    G = CommensurateTF([1, 2], [1, 5, 10], alpha)
    A = observable_canonical(G).A
    r = simulate(G, np.zeros(N), DT, x0=x0)
    w, V = np.linalg.eig(A)
    c = np.linalg.solve(V, x0)
    for k in SAMPLES[::3]:
        e = np.array([mpml.ml(lam * t[k] ** alpha, alpha, 1.0) for lam in w])
        ref = (V @ (e * c)).real
        assert np.max(np.abs(r.x[k] - ref)) <= 1e-12


def test_grunwald_letnikov_converges_to_exact_at_first_order():
    # GL is first order: halving dt should roughly halve its error against the exact result.
    G = CommensurateTF([1, 2], [1, 5, 10], 0.6)
    errs = []
    for dt in (0.02, 0.01, 0.005):
        tt = dt * np.arange(int(10 / dt) + 1)
        u = np.sin(1.3 * tt) ** 2  # smooth, u(0) = 0
        errs.append(np.max(np.abs(gl_simulate(G, u, dt) - simulate(G, u, dt, intersample="foh").y)))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 1.5) & (ratios < 2.6)), (errs, ratios)


@pytest.mark.parametrize("mag", [0.3, 0.5, 1.0, 2.0, 6.0])
@pytest.mark.parametrize("k", [2, 3, 4])
def test_repeated_real_pole_step_response_closed_form(mag, k):
    # 1/(s+λ)^k at α = 1: step response 1/λ^k·(1 - e^{-λt} Σ_{j<k} (λt)^j/j!). np.roots returns
    # a k-fold root spread by ~eps^{1/k}|λ|; it must be one root of multiplicity k (a triple root
    # at λ = 1 used to split into three "distinct" roots, two of them equal: error 1e10).
    # Tolerance 1e-10 of the steady state: the Prabhakar kernels' round-off (measured ≤ 2e-14).
    from math import factorial

    from fid.fractional import poles_of

    den = np.real(np.poly([-mag] * k))
    assert poles_of(den).mult == (k,)
    G = CommensurateTF([1.0], den, 1.0)
    t = 0.01 * np.arange(3000)
    y = simulate(G, np.ones_like(t), 0.01).y
    lt = mag * t
    exact = (1 - np.exp(-lt) * sum(lt**j / factorial(j) for j in range(k))) / mag**k
    assert np.max(np.abs(y - exact)) <= 1e-10 / mag**k


@pytest.mark.parametrize("alpha", [0.6, 1.0])
def test_repeated_complex_pair_against_its_split_neighbour(alpha):
    # a double complex pair (plus a real root) must agree with the same model whose double
    # roots are split by δ = 1e-6: merging is exact, the split model is off by O(δ) ≈ 1e-6
    z = 1.5 * np.exp(2.3j)
    roots = [z, z, z.conjugate(), z.conjugate(), -1.0]
    from fid.fractional import poles_of

    den = np.real(np.poly(roots))
    assert sorted(poles_of(den).mult) == [1, 2]
    split = np.real(np.poly([z, z * (1 + 1e-6), z.conjugate(), (z * (1 + 1e-6)).conjugate(), -1]))
    t = 0.01 * np.arange(2000)
    u = np.sin(0.7 * t) + (t > 3)
    y = simulate(CommensurateTF([1.0, 0.5], den, alpha), u, 0.01).y
    ys = simulate(CommensurateTF([1.0, 0.5], split, alpha), u, 0.01).y
    assert np.max(np.abs(y - ys)) <= 1e-5 * max(1.0, np.max(np.abs(y)))
