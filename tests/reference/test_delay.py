"""Dead time G(s)e^{-τs}: the delayed filters and simulation are exact at the samples for any τ
(not only multiples of dt), ∂ŷ/∂τ is exact, and the estimators recover τ (docs/delay.md).

References: a held (or linear) input delayed by τ is still held (linear) with its switch times
shifted, so simulating it on a grid fine enough to hold those switch times is an independent
exact oracle; a delay of whole samples is a shift of the output.
"""

import numpy as np
import pytest

from fid.estimate import output_error, srivc
from fid.fractional import CommensurateTF, FilterBank, powers, simulate, split_delay
from fid.pipeline import fit_run, simulate_run
from fid.search.delay import best_lag, lag_scan, search_delay
from fid.spec import build_spec
from fid.types import Grid, ModelStructure, Signals, Source

G = CommensurateTF([1.0, 2.0], [1.0, 5.0, 10.0], 0.6)  # the paper's plant
DT = 0.01


def _input(n, seed=0):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.standard_normal(n)) * 0.1 + 1.0


@pytest.mark.parametrize("intersample", ["zoh", "foh"])
@pytest.mark.parametrize("tau", [0.001, 0.009, 0.053, 0.437])
def test_delayed_simulation_equals_a_fine_grid_simulation_shifted(intersample, tau):
    # the oracle: the same input on a grid 10× finer (held: repeated; linear: interpolated),
    # simulated undelayed, read at t_i − τ (τ a whole number of fine steps). Both are exact
    # (Mittag-Leffler kernels, FFT convolution): agreement to round-off, 1e-12 relative
    # (measured 1e-14 held, 7e-13 linear: the hat kernels difference the ramp response)
    n, k = 400, 10
    u = _input(n)
    y = simulate(G, u, DT, intersample=intersample, delay=tau).y
    h = DT / k
    uf = (
        np.repeat(u, k)
        if intersample == "zoh"
        else np.interp(h * np.arange(n * k), DT * np.arange(n), u)
    )
    yf = simulate(G, uf, h, intersample=intersample).y
    s = int(round(tau / h))
    idx = k * np.arange(n) - s
    ref = np.where(idx >= 0, yf[np.maximum(idx, 0)], 0.0)
    np.testing.assert_allclose(y, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_a_delay_of_whole_samples_shifts_the_output():
    u = _input(300)
    y0 = simulate(G, u, DT).y
    y = simulate(G, u, DT, delay=0.37).y  # 37 samples (0.37/0.01 is 36.99999999999999)
    assert split_delay(0.37, DT) == (37, 0.0)
    np.testing.assert_array_equal(y[:37], 0.0)
    np.testing.assert_allclose(y[37:], y0[:-37], rtol=0, atol=1e-15)


def test_split_delay_takes_the_remainder_in_the_last_sample():
    q, r = split_delay(0.437, DT)
    assert q == 43 and r == pytest.approx(0.007, abs=1e-15)
    assert split_delay(0.0, DT) == (0, 0.0)


@pytest.mark.parametrize("intersample", ["zoh", "foh"])
def test_rate_is_minus_the_tau_derivative(intersample):
    # FilterBank.rate (the response to du/dt, delayed) against a central difference of
    # apply(delay=τ) in τ: step 1e-7 s, truncation ~h²·ŷ''' and round-off ~1e-16/h, both
    # below 1e-5 of the largest rate (measured 4e-9 held, 3e-7 linear)
    n = 500
    u = _input(n, 1)
    bank = FilterBank(powers(1, 2), [1.0, 5.0, 10.0], 0.6, DT, n)
    tau, h = 0.4337, 1e-7
    d = (bank.apply(u, intersample, delay=tau + h) - bank.apply(u, intersample, delay=tau - h)) / (
        2 * h
    )
    rate = bank.rate(u, intersample, delay=tau)
    np.testing.assert_allclose(-d, rate, rtol=0, atol=1e-5 * np.max(np.abs(rate)))


def test_simulate_refuses_a_delay_not_shorter_than_the_record():
    from fid.errors import SpecError

    with pytest.raises(SpecError, match="delay must be shorter than the record"):
        simulate(G, _input(100), DT, delay=1.0)


def _delayed_grid(n, tau, sigma, seed=0, intersample="zoh"):
    c = simulate_run(
        num=[1, 2], den=[1, 5, 10], alpha=0.6, duration=(n - 1) * DT, noise_std=sigma,
        seed=seed, delay=tau, intersample=intersample,
    ).columns  # fmt: skip
    return c, Grid(DT, c["u"], c["y"], intersample)


@pytest.mark.parametrize("intersample", ["zoh", "foh"])
def test_oe_recovers_a_sub_sample_delay_exactly_from_noise_free_data(intersample):
    # noise-free: oe with τ free from a start half a sample off converges to the truth; the
    # limit is the simulation's round-off and the solver's tolerance (1e-6 relative)
    _, g = _delayed_grid(2000, 0.437, 0.0, intersample=intersample)
    st = ModelStructure(0.6, 2, 2)
    e = output_error(g.with_delay(0.432), st, [5.1, 10.2], [1.02, 2.02], delay_free=True)
    np.testing.assert_allclose([*e.a, *e.b, e.delay], [5, 10, 1, 2, 0.437], rtol=1e-6)
    assert e.theta_names[-1] == "delay" and e.std_delay is not None


def test_srivc_with_the_delay_known_is_exact_on_noise_free_data():
    _, g = _delayed_grid(2000, 0.437, 0.0)
    e = srivc(g.with_delay(0.437), ModelStructure(0.6, 2, 2), [4, 9], [1.2, 1.8])
    np.testing.assert_allclose([*e.a, *e.b], [5, 10, 1, 2], rtol=1e-6)
    assert e.delay == 0.437


def test_lag_scan_is_the_direct_regression_at_every_lag():
    # the FFT normal equations against the same fixed-pole output error formed directly at a
    # few lags (round-off: 1e-9 relative)
    from fid.prefilter import parse_filter, resolve_filter

    _, g = _delayed_grid(1500, 0.2, 0.01)
    st = ModelStructure(0.6, 2, 2)
    cost = lag_scan(g, st, prefilter="svf:4,4", ic=False, max_lag=40)
    spec, _ = resolve_filter(parse_filter("svf:4,4"), g, st)
    bank = FilterBank(powers(1, 2), spec.denominator(2), 0.6, DT, g.n_grid)
    U = bank.apply(g.u, "zoh")
    y = np.asarray(g.y)
    for q in (0, 7, 20, 40):
        Uq = np.zeros_like(U)
        Uq[q:] = U[: U.shape[0] - q]
        b, *_ = np.linalg.lstsq(Uq, y, rcond=None)
        r = y - Uq @ b
        assert cost[q] == pytest.approx(r @ r / (y @ y), rel=1e-9)
    assert abs(int(np.argmin(cost)) - 20) <= 1


def test_delay_search_at_small_n_is_within_its_standard_error():
    # the paper's plant, τ = 0.437 s (between samples), 31 dB, N = 2000: τ̂ and θ̂ within 4 of
    # their reported standard errors (a false failure has probability ~1e-4 per parameter);
    # the Monte Carlo study is benchmarks/accuracy_delay.py
    _, g = _delayed_grid(2000, 0.437, 0.01, seed=3)
    st = ModelStructure(0.6, 2, 2)
    lag = best_lag(g, [st], prefilter="auto", ic=False, max_delay=5.0)
    s = search_delay(g, 2, 2, 0.6, lag=lag, max_delay=5.0)
    assert abs(s.delay - 0.437) < 4 * s.std, (s.delay, s.std)
    e = s.estimate
    for v, sd, true in zip([*e.a, *e.b], [*e.std_a, *e.std_b], [5, 10, 1, 2], strict=True):
        assert abs(v - true) < 4 * sd, (v, sd, true)
    assert e.theta_names[-1] == "delay"
    # the profile: its points sorted, the estimate among them, the lowest cost there
    taus = [p[0] for p in s.profile]
    assert taus == sorted(taus) and s.delay in taus
    assert min(c for _, c in s.profile) == dict(s.profile)[s.delay]


def _signals(c):
    return Signals(
        c["t"], c["u"], c["y"], {"t": "t", "u": "u", "y": "y"}, Source("t", "", "csv"), DT
    )


def test_fit_run_with_alpha_and_delay_unknown_converges():
    # α and τ together (they trade off): within 4 reported standard errors of the truth, oe
    # and srivc alike, at N = 3000 (31 dB)
    c, _ = _delayed_grid(3000, 0.437, 0.01, seed=1)
    spec = build_spec(None, alpha="auto", n=2, m=2, methods="srivc,oe", delay="auto")
    rec = fit_run(_signals(c), spec)
    assert rec.delay_search is not None and rec.alpha_search is not None
    for m in ("srivc", "oe"):
        e = rec.results[m].estimate
        assert {"alpha", "delay"} <= set(e.theta_names)
        assert abs(e.structure.alpha - 0.6) < 4 * e.std_alpha, (m, e.structure.alpha)
        assert abs(e.delay - 0.437) < 4 * e.std_delay, (m, e.delay, e.std_delay)


def test_fit_run_with_a_known_delay_delays_every_method():
    c, _ = _delayed_grid(2000, 0.437, 0.01, seed=2)
    rec = fit_run(_signals(c), build_spec(None, alpha=0.6, n=2, m=2, delay=0.437))
    assert set(rec.results) == {"ls", "nc-ls", "rls", "srivc", "oe"}
    for r in rec.results.values():
        assert r.estimate.delay == 0.437
        assert r.fit_percent > 90  # without the delay the fit is ~80 % (docs/delay.md)
    assert rec.observer is None and rec.observer_fixed is None  # no observer models a delay
    assert "do not model a dead time" in rec.observer_note


def test_a_non_uniform_log_with_a_sub_lattice_delay_fits_exactly():
    # u held between the logged samples, y exact on the 1 ms lattice with τ = 0.4373 s (not a
    # multiple of the lattice either): noise-free, srivc with the delay known is exact (1e-6)
    from tests.reference.logs import nonuniform_log

    _, t, u, y = nonuniform_log(1500, noise=0.0, delay=0.4373)
    sig = Signals(t, u, y, {"t": "t", "u": "u", "y": "y"}, Source("nu", "", "csv"), None)
    rec = fit_run(sig, build_spec(None, alpha=0.6, n=2, m=2, methods="srivc", delay=0.4373))
    e = rec.results["srivc"].estimate
    np.testing.assert_allclose([*e.a, *e.b], [5, 10, 1, 2], rtol=1e-6)
