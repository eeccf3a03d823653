"""Noise-free recovery of biproper models (m = n + 1, a direct term) by every estimator.

srivc and oe simulate the model exactly (srivc's fixed point has zero equation error at the
samples whatever y does between them), so on noise-free data they recover θ to the simulator's
round-off amplified by the problem's conditioning: measured ≤ 2e-11 relative, asserted 1e-8.
ls, nc-ls and rls filter y taken linear between samples: with a held input a biproper y jumps
at every sample, so they are biased there (measured 0.8 % and 5 %: srivc, which starts from ls,
removes it); with a smooth input linear between samples y is smooth and their error is the
O(dt²) interpolation of y, as for strictly proper models (tests/reference/test_identification.py).
"""

import numpy as np
import pytest

from fid.errors import IdentifiabilityError
from fid.estimate import (
    least_squares,
    noise_compensated_ls,
    output_error,
    recursive_ls,
    srivc,
)
from fid.fractional import CommensurateTF, FilterBank, simulate
from fid.prefilter import make_grid, prefilter
from fid.types import FilterSpec, Grid, ModelStructure, Signals, Source

ALPHA = 0.7
# a first-order lead-lag (zero at −2, pole at −0.5: G(0) = 2, G(∞) = 0.5) and a second-order
# model with complex poles. (The example (0.5 s^0.7 + 1)/(s^0.7 + 2) is 0.5 exactly: its
# zero cancels its pole, and no data determine a1.)
MODELS = {
    "n1": CommensurateTF([0.5, 1.0], [1.0, 0.5], ALPHA),
    "n2": CommensurateTF([0.5, 1.5, 1.0], [1.0, 1.5, 0.8], ALPHA),
}
DT, N = 0.01, 4001
t = DT * np.arange(N)
PRBS = np.repeat(np.random.default_rng(3).choice([-1.0, 1.0], N // 40 + 1), 40)[:N]


def smooth(tt):
    return np.sin(np.outer(tt, np.geomspace(0.3, 6.0, 6)) - np.pi * np.arange(6) ** 2 / 6).sum(1)


def rel_err(est, G):
    truth = np.concatenate([G.a, G.b])
    return float(np.max(np.abs(np.concatenate([est.a, est.b]) - truth) / np.abs(truth)))


def structure(G):
    return ModelStructure(ALPHA, G.n, G.m)


@pytest.mark.parametrize("name", MODELS)
def test_srivc_and_oe_recover_a_biproper_model_exactly(name):
    G = MODELS[name]
    g = Grid(DT, PRBS, simulate(G, PRBS, DT).y, "zoh")
    st = structure(G)
    ls = least_squares(prefilter(g, st, FilterSpec("svf", omega=1.0)))
    assert 1e-4 < rel_err(ls, G) < 0.1  # the held input's jumps in y: biased, but a start
    s = srivc(g, st, ls.a, ls.b)
    assert s.converged and rel_err(s, G) <= 1e-8
    o = output_error(g, st, s.a, s.b)
    assert rel_err(o, G) <= 1e-8
    assert np.all(np.isfinite(o.std_b)) and o.std_b.size == G.n + 1


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize(
    "flags", [dict(ic=True), dict(ic=True, y0=True), dict(y0=True, u0=True)], ids=str
)
def test_srivc_and_oe_recover_x0_and_the_rest_levels_with_a_direct_term(name, flags):
    G = MODELS[name]
    st = structure(G)
    x0 = np.array([0.3, -0.2])[: G.n] if flags.get("ic") else None
    y0 = 1.7 if flags.get("y0") else 0.0
    u0 = 0.4 if flags.get("u0") else 0.0
    u = PRBS + u0  # the plant at rest at (u0, y0) before t0
    y = y0 + simulate(G, u - u0, DT, x0=x0).y
    g = Grid(DT, u, y, "zoh")
    f = prefilter(g, st, FilterSpec("svf", omega=1.0), ic=True, offsets=True)
    ls = least_squares(f, **flags)
    s = srivc(g, st, ls.a, ls.b, x0_start=ls.x0, offsets_start=(ls.u0, ls.y0), **flags)
    o = output_error(g, st, s.a, s.b, x0_start=s.x0, offsets_start=(s.u0, s.y0), **flags)
    for e in (s, o):
        assert rel_err(e, G) <= 1e-8, e.method
        if x0 is not None:
            np.testing.assert_allclose(e.x0, x0, rtol=1e-8, atol=1e-9)
        if flags.get("y0"):
            assert e.y0 == pytest.approx(y0, rel=1e-9)
        if flags.get("u0"):
            assert e.u0 == pytest.approx(u0, rel=1e-8)


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("kind", ["svf", "gpmf"])
def test_the_regressions_recover_a_biproper_model_to_the_interpolation_of_y(name, kind):
    # measured (n1, n2): ls 1.8e-5, 1.6e-4 at dt = 0.01; nc-ls alike; rls ≤ 1.4e-3 (its prior
    # θ̂(t1) = 0.1, P = 1e4·I still shows); the bounds leave 3× room
    G = MODELS[name]
    tt = DT * np.arange(int(40 / DT) + 1)
    u = smooth(tt)
    g = Grid(DT, u, simulate(G, u, DT, intersample="foh").y, "foh")
    spec = FilterSpec(kind, omega=1.0, kappa=G.n if kind == "gpmf" else None)
    f = prefilter(g, structure(G), spec, intersample="foh")
    assert f.u_cols.shape[1] == G.n + 1  # p^{nα}u/F, the direct term's column
    assert rel_err(least_squares(f), G) <= 5e-4
    assert rel_err(noise_compensated_ls(f), G) <= 5e-4
    assert rel_err(recursive_ls(f).final, G) <= 5e-3


def test_ls_reads_both_rest_levels_off_a_biproper_regression():
    # y = y0 + G(p)(u − u0): with a direct term c_n = y0 − u0·b1 holds both levels, which are
    # read off every c_k together (measured errors 1.1e-4 and 1.0e-4 at dt = 0.01, 7.6e-6 at
    # 0.002: the O(dt²) interpolation of y again)
    G = MODELS["n2"]
    tt = DT * np.arange(int(40 / DT) + 1)
    u = 0.4 + smooth(tt)
    y = 1.7 + simulate(G, u - 0.4, DT, intersample="foh").y
    g = Grid(DT, u, y, "foh")
    f = prefilter(g, structure(G), FilterSpec("svf", omega=1.0), offsets=True, intersample="foh")
    e = least_squares(f, y0=True, u0=True)
    assert rel_err(e, G) <= 5e-4
    assert e.y0 == pytest.approx(1.7, abs=5e-4) and e.u0 == pytest.approx(0.4, abs=5e-4)


def test_a_step_at_t0_does_not_determine_y0_with_a_direct_term():
    G = MODELS["n1"]
    u = np.ones(N)
    g = Grid(DT, u, 1.0 + simulate(G, u, DT).y, "zoh")
    f = prefilter(g, structure(G), FilterSpec("svf", omega=1.0), offsets=True)
    with pytest.raises(IdentifiabilityError, match="does not determine y0 with a direct term"):
        least_squares(f, y0=True)


def test_oe_refines_a_sub_sample_dead_time_of_a_biproper_model():
    # u linear between samples: a direct term's output is differentiable in τ (D·u̇(t − τ))
    G = MODELS["n2"]
    u = smooth(t)
    tau = 0.237
    g = Grid(DT, u, simulate(G, u, DT, intersample="foh", delay=tau).y, "foh")
    st = structure(G)
    o = output_error(g.with_delay(0.2), st, G.a * 1.05, G.b * 0.95, delay_free=True)
    assert rel_err(o, G) <= 1e-7 and o.delay == pytest.approx(tau, abs=1e-8)


@pytest.mark.parametrize("tau", [0.0, 0.0237, 0.05])
def test_rate_of_a_biproper_bank_is_minus_the_delay_derivative(tau):
    # rate(x, foh, τ) = −∂/∂τ apply(x, foh, delay=τ), the direct term's D·ẋ(t − τ) included.
    # Off the grid central differences, h = 1e-6 s: error ~h² + round-off/h, 1e-6 of the scale;
    # on it (τ a multiple of dt, where ẋ jumps) the rate is one-sided (τ increasing), and so is
    # the difference: error ~h·ẍ, 1e-5 of the scale
    bank = FilterBank([[0.5, 1.5, 1.0], [1.0, 0.0, 0.0]], [1.0, 1.5, 0.8], ALPHA, DT, 1000)
    x = np.sin(1.3 * t[:1000]) + 0.2 * t[:1000]
    rate = bank.rate(x, "foh", delay=tau)
    h = 1e-6
    on_grid = abs(tau / DT - round(tau / DT)) < 1e-9
    if on_grid:
        fd = (bank.apply(x, "foh", delay=tau) - bank.apply(x, "foh", delay=tau + h)) / h
    else:
        fd = (bank.apply(x, "foh", delay=tau - h) - bank.apply(x, "foh", delay=tau + h)) / (2 * h)
    sl = slice(10, None)  # away from t0, where the impulse response is singular (dα < 1)
    tol = 1e-5 if on_grid else 1e-6
    assert np.max(np.abs(rate[sl] - fd[sl])) <= tol * np.max(np.abs(rate[sl]))


def test_srivc_recovers_a_biproper_model_from_a_non_uniform_log():
    # intervals of 8…12 ms on a 1 ms lattice, u held between the logged samples
    G = MODELS["n2"]
    rng = np.random.default_rng(5)
    k = np.concatenate([[0], np.cumsum(rng.integers(8, 13, size=2500))])
    tk = k * 1e-3
    u = np.sign(np.sin(0.9 * tk)) + 0.5 * np.sign(np.sin(3.1 * tk + 1))
    u_fine = u[np.searchsorted(k, np.arange(k[-1] + 1), side="right") - 1]
    y = simulate(G, u_fine, 1e-3).y[k]
    sig = Signals(t=tk, u=u, y=y, names={}, source=Source("mem", "", "csv"), dt=None)
    g = make_grid(sig, "zoh")
    st = structure(G)
    ls = least_squares(prefilter(g, st, FilterSpec("svf", omega=1.0)))
    s = srivc(g, st, ls.a, ls.b)
    o = output_error(g, st, s.a, s.b)
    assert rel_err(s, G) <= 1e-8 and rel_err(o, G) <= 1e-8


@pytest.mark.parametrize("name", MODELS)
def test_standard_errors_of_a_noisy_biproper_fit_cover_the_truth(name):
    # white output noise (SNR ~ 35 dB): srivc and oe within 4 reported standard errors of every
    # parameter (a false failure has probability ~1e-4 per parameter), and the direct term's
    # error at most 1 % of it (measured over 4 seeds: |error| ≤ 1.7σ, the direct term ≤ 0.09 %)
    G = MODELS[name]
    y = simulate(G, PRBS, DT).y + 0.01 * np.random.default_rng(11).standard_normal(N)
    g = Grid(DT, PRBS, y, "zoh")
    st = structure(G)
    ls = least_squares(prefilter(g, st, FilterSpec("svf", omega=1.0)))
    s = srivc(g, st, ls.a, ls.b)
    o = output_error(g, st, s.a, s.b)
    truth = np.concatenate([G.a, G.b])
    for e in (s, o):
        est, std = np.concatenate([e.a, e.b]), np.concatenate([e.std_a, e.std_b])
        assert np.all(np.abs(est - truth) < 4 * std), (e.method, est, std)
        assert abs(e.b[0] - G.direct) < 0.01 * G.direct


def test_delay_auto_with_a_direct_term_and_a_held_input():
    # y = b1·u(t − τ) + …: with u held, ŷ jumps as τ crosses a multiple of dt, so the τ
    # profile is continuous only between them; τ = 0.237 s lies inside (0.23, 0.24] s.
    # 46 dB of noise: τ's standard error is ~5e-4 s; 4 of them
    import fid
    from fid.types import Signals, Source

    G = fid.CommensurateTF([0.5, 1.0, 2.0], [1.0, 3.0, 2.5], 0.7)
    rng = np.random.default_rng(2)
    N, dt = 3000, 0.01
    u = np.repeat(rng.choice([-1.0, 1.0], N // 25 + 1), 25)[:N]
    y = fid.simulate(G, u, dt, delay=0.237).y + 0.005 * rng.standard_normal(N)
    s = Signals(t=dt * np.arange(N), u=u, y=y, names={"t": "t", "u": "u", "y": "y"},
                source=Source("x.csv", "0" * 64, "csv"), dt=dt)  # fmt: skip
    spec = fid.build_spec(alpha=0.7, n=2, m=3, delay="auto", methods="srivc,oe", u0=0, y0=0,
                          ic="off")  # fmt: skip
    rec = fid.fit_run(s, spec)
    d = rec.delay_search
    assert abs(d.delay - 0.237) < 4 * d.std and d.std < 1e-3
    for m in ("srivc", "oe"):
        assert abs(rec.results[m].estimate.delay - 0.237) < 4 * d.std, m
