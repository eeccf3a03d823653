"""The paper's estimators and observer on the paper's plant with known truth.

Tolerances are the issue's accuracy targets; the measured values are quoted beside each.
"""

import numpy as np
import pandas as pd
import pytest
from scipy import signal

from fid.estimate import filter_noise, least_squares, noise_compensated_ls, recursive_ls
from fid.fractional import CommensurateTF, simulate
from fid.io import load
from fid.observe import run_observer
from fid.prefilter import prefilter
from fid.types import FilterSpec, ModelStructure, Signals, Source
from tests.conftest import ROOT

TRUTH = np.array([5.0, 10.0, 1.0, 2.0])
PAPER = CommensurateTF([1, 2], [1, 5, 10], 0.6)
ST = ModelStructure(0.6, 2, 2)
F1 = FilterSpec("svf", coefficients=(4.0, 4.0))  # paper example 1
F2 = FilterSpec("gpmf", omega=2.0, kappa=2)  # paper example 2


def rel_err(est):
    return np.max(np.abs(np.concatenate([est.a, est.b]) - TRUTH) / TRUTH)


def smooth_multisine(t):
    # 8 tones over 0.5…8 rad/s (≥ 78 samples per period at dt = 0.01), Schroeder phases
    w = np.geomspace(0.5, 8.0, 8)
    k = np.arange(1, 9)
    return np.sin(np.outer(t, w) - np.pi * k * (k - 1) / 8).sum(axis=1)


def noise_free(dt, T=100.0):
    t = dt * np.arange(int(round(T / dt)) + 1)
    u = smooth_multisine(t)
    y = simulate(PAPER, u, dt, intersample="foh").y
    return Signals(t=t, u=u, y=y, names={}, source=Source("sim", "", ""), dt=dt)


@pytest.mark.parametrize("dt,tol", [(0.01, 3e-3), (0.002, 2e-4)])
@pytest.mark.parametrize("spec", [F1, F2], ids=["svf", "gpmf"])
def test_noise_free_ls_accuracy(dt, tol, spec):
    # issue targets: ≤ 0.3 % at dt = 0.01, ≤ 0.02 % at dt = 0.002 (measured 0.14 %, 0.006 %);
    # the residual error is the linear interpolation of y between samples, O(dt²).
    f = prefilter(noise_free(dt), ST, spec, intersample="foh")
    assert rel_err(least_squares(f)) <= tol


def test_every_estimator_recovers_theta_on_noise_free_data():
    # dt = 0.002: nc-ls 0.006 %, rls 0.2 % (its prior θ̂(t1) = 0.1, P = 1e4·I still shows)
    f = prefilter(noise_free(0.002), ST, F1, intersample="foh")
    assert rel_err(least_squares(f)) <= 2e-4
    assert rel_err(noise_compensated_ls(f)) <= 2e-4
    assert rel_err(recursive_ls(f).final) <= 5e-3


@pytest.fixture(scope="module")
def sample():
    return load(ROOT / "sample_data" / "paper_example.csv"), pd.read_csv(
        ROOT / "sample_data" / "paper_example.csv"
    )


def test_sample_data_accuracy_and_observer(sample):
    # targets: ls and nc-ls within 5 %, rls within 8 %, adaptive observer x̂1 error RMS over the
    # second half ≤ 3e-3. Measured (method 1, F = (p^0.6+2)²): ls 4.4 %, nc-ls 4.6 %,
    # rls 6.7 %, x̂1 1.1e-3.
    sig, df = sample
    f = prefilter(sig, ST, F1, intersample="zoh")
    assert rel_err(least_squares(f)) <= 0.05
    assert rel_err(noise_compensated_ls(f)) <= 0.05
    r = recursive_ls(f, theta0=0.1, p0=1e4, v0=0.01)
    assert rel_err(r.final) <= 0.08
    obs = run_observer(
        sig.t,
        sig.u,
        sig.y,
        alpha=0.6,
        ao=np.array([6.0, 8.0]),
        a_traj=r.trajectory_ab[:, :2],
        b_traj=r.trajectory_ab[:, 2:],
    )
    half = slice(sig.n_samples // 2, None)
    err = obs.x_hat[half, 0] - df["x1"].to_numpy()[half]
    assert np.sqrt(np.mean(err**2)) <= 3e-3


def test_method_two_on_sample_data(sample):
    # method 2 (1/H = (p^0.6+2)^-2): ls equals method 1's ls exactly (same filter poles: the two
    # regressions are linear reparameterisations of each other); its rls ends at 8.2 %.
    sig, _ = sample
    f1 = prefilter(sig, ST, F1, intersample="zoh")
    f2 = prefilter(sig, ST, F2, intersample="zoh")
    np.testing.assert_allclose(least_squares(f2).a, least_squares(f1).a, rtol=1e-9)
    assert rel_err(least_squares(f2)) <= 0.05
    assert rel_err(recursive_ls(f2, v0=0.01).final) <= 0.09


def test_rls_without_noise_columns_equals_batch_ls(sample):
    # Invariant: λ = 1, no noise columns, large P(t1) ⇒ RLS is batch LS (regularised by
    # P(t1)^-1 = 1e-10, negligible); 1e-6 relative is the bound.
    sig, _ = sample
    f = prefilter(sig, ST, F1)
    r = recursive_ls(f, p0=1e10, theta0=0.0, noise=False)
    ls = least_squares(f)
    np.testing.assert_allclose(r.final.theta, ls.theta, rtol=1e-6)


def test_online_noise_filtering_equals_offline(sample):
    # the v̂ columns the recursion used, against filtering the final v̂ offline: 1e-9 relative
    # (issue bound); measured 7e-16 — both are the same exact filter, summed in different order.
    sig, _ = sample
    for spec in (F1, F2):
        f = prefilter(sig, ST, spec)
        r = recursive_ls(f, v0=0.01)
        off = filter_noise(f, r.v_hat)
        assert np.max(np.abs(off - r.noise_cols)) <= 1e-9 * np.max(np.abs(off))


def test_online_filtering_crosses_many_tree_levels():
    # a record long enough for 7 levels of the block tree (leaf 256, N = 40 000)
    dt = 0.005
    t = dt * np.arange(40_000)
    rng = np.random.default_rng(5)
    u = np.repeat(rng.standard_normal(400), 100)
    y = simulate(PAPER, u, dt).y + 0.01 * rng.standard_normal(t.size)
    f = prefilter(Signals(t=t, u=u, y=y, names={}, source=Source("s", "", ""), dt=dt), ST, F1)
    r = recursive_ls(f)
    off = filter_noise(f, r.v_hat)
    assert np.max(np.abs(off - r.noise_cols)) <= 1e-9 * np.max(np.abs(off))


def test_observer_with_zero_gain_is_the_plant_simulation():
    # a_o = a_p and exact parameters: L = 0, so x̂ is the simulation of the plant from u — the
    # step and tooth kernels must reproduce it to round-off.
    dt, t = 0.01, 0.01 * np.arange(3000)
    u = smooth_multisine(t)
    sim = simulate(PAPER, u, dt, intersample="foh")
    obs = run_observer(
        t,
        u,
        sim.y,
        alpha=0.6,
        ao=np.array([5.0, 10.0]),
        a_traj=np.array([5.0, 10.0]),
        b_traj=np.array([1.0, 2.0]),
        intersample="foh",
    )
    assert np.max(np.abs(obs.x_hat - sim.x)) <= 1e-12


def test_observer_alpha_one_against_scipy():
    # α = 1, fixed gains: the observer is an ordinary LTI system with inputs u and y, both
    # linear between samples — scipy's lsim(interp=True) is exact for that.
    t = 0.01 * np.arange(2000)
    u = smooth_multisine(t)
    y = np.sin(0.9 * t) + 0.3 * np.cos(4.1 * t)
    ao, a, b = np.array([6.0, 8.0]), np.array([5.0, 10.0]), np.array([1.0, 2.0])
    obs = run_observer(t, u, y, alpha=1.0, ao=ao, a_traj=a, b_traj=b, intersample="foh")
    Ao = np.array([[-6.0, 1.0], [-8.0, 0.0]])
    Bin = np.column_stack([b, ao - a])  # inputs [u, y]
    sysc = signal.StateSpace(Ao, Bin, np.eye(2), np.zeros((2, 2)))
    _, _, x = signal.lsim(sysc, np.column_stack([u, y]), t, interp=True)
    assert np.max(np.abs(obs.x_hat - x)) <= 1e-10


def test_observer_with_jumping_gains_alpha_one_against_piecewise_scipy():
    # θ̂ held between samples and changing at every sample: the input jumps at the samples.
    # Reference: integrate the α = 1 observer interval by interval with the matrix exponential.
    from scipy.linalg import expm

    dt, N = 0.02, 300
    t = dt * np.arange(N)
    u = np.sin(1.3 * t)
    y = np.cos(0.7 * t)
    rng = np.random.default_rng(0)
    a_tr = np.array([5.0, 10.0]) + 0.5 * rng.standard_normal((N, 2))
    b_tr = np.array([1.0, 2.0]) + 0.2 * rng.standard_normal((N, 2))
    ao = np.array([6.0, 8.0])
    obs = run_observer(t, u, y, alpha=1.0, ao=ao, a_traj=a_tr, b_traj=b_tr, intersample="zoh")
    Ao = np.array([[-6.0, 1.0], [-8.0, 0.0]])
    # augmented system for x' = Ao x + g0 + g1 τ on one interval
    x = np.zeros(2)
    ref = [x]
    for k in range(N - 1):
        L = ao - a_tr[k]
        g0 = b_tr[k] * u[k] + L * y[k]
        g1 = L * (y[k + 1] - y[k]) / dt
        M = np.zeros((4, 4))
        # z = [x, 1, τ]: x' = Ao x + g0·1 + g1·τ, 1' = 0, τ' = 1
        M[:2, :2], M[:2, 2], M[:2, 3], M[3, 2] = Ao, g0, g1, 1.0
        z = expm(M * dt) @ np.concatenate([x, [1.0, 0.0]])
        x = z[:2]
        ref.append(x)
    assert np.max(np.abs(obs.x_hat - np.array(ref))) <= 1e-10
