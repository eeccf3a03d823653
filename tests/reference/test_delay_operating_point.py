"""Dead time and rest levels together (the DELAY and operating-point work, merged).

Reference: noise-free logs from fid's exact simulator, y = y0 + G(p)e^{-τp}[u − u0] with a
sub-sample τ (exact for any τ), so a fit with the right structure recovers the truth to the
estimators' round-off and stopping rules.
"""

import numpy as np
import pytest

import fid
from fid.errors import SpecError
from fid.pipeline import fit_run
from fid.pipeline.simulate import simulate_run
from fid.types import Signals, Source

TAU, Y0 = 0.437, 20.0  # τ between samples (dt = 0.01 s)


def _log(input="step"):
    # the step test from rest (G = 1/(s^0.8 + 1), ambient 20), u delayed by τ
    c = simulate_run(num=[1.0], den=[1.0, 1.0], alpha=0.8, input=input, dt=0.01,
                     duration=10.0, y0=Y0, delay=TAU, seed=1).columns  # fmt: skip
    return Signals(c["t"], c["u"], c["y_clean"], {"t": "t", "u": "u", "y": "y"},
                   Source("mem", "", "csv"), 0.01)  # fmt: skip


def test_a_delayed_step_test_with_a_rest_level_is_fitted_exactly():
    # τ given, y0 estimated: srivc's level columns are not delayed (y0 is), u's are; oe has
    # y0 as a parameter next to the delayed simulation. Noise-free: the truth to 1e-7
    # (round-off of the long convolutions and the solvers' tolerances)
    spec = fid.build_spec(alpha=0.8, n=1, m=1, y0="estimate", delay=TAU, methods="srivc,oe")
    rec = fit_run(_log(), spec)
    for name in ("srivc", "oe"):
        e = rec.results[name].estimate
        np.testing.assert_allclose([e.a[0], e.b[0], e.y0], [1.0, 1.0, Y0], rtol=1e-7)
        assert e.delay == TAU and "y0" in e.theta_names and e.std_y0 is not None
        assert rec.results[name].fit_percent > 99.999


def test_delay_auto_with_a_rest_level_finds_tau_and_y0():
    # τ searched (lag scan with a constant column, srivc's τ profile with y0 a parameter),
    # then oe refines θ, y0 and τ jointly: noise-free, τ to 1e-6 s and θ, y0 to 1e-6
    spec = fid.build_spec(alpha=0.8, n=1, m=1, y0="estimate", delay="auto", methods="srivc,oe")
    rec = fit_run(_log(), spec)
    assert rec.delay_search is not None
    e = rec.results["oe"].estimate
    names = e.theta_names
    # one ordering everywhere: θ = [a; b; (x0); (y0); (u0); (α); (τ)]
    assert names.index("y0") < names.index("delay") == len(names) - 1
    assert abs(e.delay - TAU) < 1e-6, e.delay
    np.testing.assert_allclose([e.a[0], e.b[0], e.y0], [1.0, 1.0, Y0], rtol=1e-6)
    assert e.std_delay is not None and e.std_y0 is not None


def _away_from_zero(u0=2.5):
    # a multisine about u0 = 2.5 from rest at (2.5, 20): u − u0 delayed by τ drives the plant
    s = _log("multisine")
    return Signals(s.t, s.u + u0, s.y, s.names, s.source, s.dt)


def test_u0_and_y0_with_a_delay_are_estimated_exactly():
    # u0's level moves with the delayed input (its columns a unit step at t0 + τ), y0's does
    # not. Noise-free: srivc and oe to 1e-7 (the convolutions' round-off, the stopping rules);
    # ls to 1e-3 (it filters y interpolated linearly between samples: not exact for any y)
    spec = fid.build_spec(alpha=0.8, n=1, m=1, u0="estimate", y0="estimate", delay=TAU,
                          methods="ls,srivc,oe")  # fmt: skip
    rec = fit_run(_away_from_zero(), spec)
    for name, tol in (("ls", 1e-3), ("srivc", 1e-7), ("oe", 1e-7)):
        e = rec.results[name].estimate
        np.testing.assert_allclose([e.a[0], e.b[0], e.y0, e.u0], [1.0, 1.0, Y0, 2.5], rtol=tol,
                                   err_msg=name)  # fmt: skip
        assert e.std_u0 is not None and "u0" in e.theta_names


def test_delay_auto_with_u0_estimated_finds_tau_and_the_levels():
    spec = fid.build_spec(alpha=0.8, n=1, m=1, u0="estimate", y0="estimate", delay="auto",
                          methods="srivc,oe")  # fmt: skip
    rec = fit_run(_away_from_zero(), spec)
    e = rec.results["oe"].estimate
    assert abs(e.delay - TAU) < 1e-6, e.delay
    np.testing.assert_allclose([e.a[0], e.b[0], e.y0, e.u0], [1.0, 1.0, Y0, 2.5], rtol=1e-6)


def test_u0_estimate_with_a_delay_and_x0_is_refused_with_one_line():
    # u0 and x(0) together with a dead time: not determined apart here, said plainly (exit 3)
    spec = fid.build_spec(alpha=0.8, n=1, m=1, u0="estimate", y0=0.0, delay=TAU, ic="on",
                          methods="oe")  # fmt: skip
    with pytest.raises(SpecError, match="u0 estimate with --delay and --ic on"):
        fit_run(_log("multisine"), spec)


def test_delay_auto_with_x0_and_a_rest_level_reruns_the_search_with_x0():
    # a log that does not start at rest (x(0) = 0.5) with a rest level and a dead time, all
    # unknown: --ic auto keeps x(0) (BIC), the τ search runs again with it, and oe refines
    # θ, x(0), y0 and τ jointly; noise-free: the truth to 1e-6
    c = simulate_run(num=[1.0], den=[1.0, 1.0], alpha=0.8, input="multisine", dt=0.01,
                     duration=10.0, y0=Y0, delay=TAU, x0=[0.5], seed=1).columns  # fmt: skip
    sig = Signals(c["t"], c["u"], c["y_clean"], {"t": "t", "u": "u", "y": "y"},
                  Source("mem", "", "csv"), 0.01)  # fmt: skip
    spec = fid.build_spec(alpha=0.8, n=1, m=1, y0="estimate", delay="auto", methods="srivc,oe")
    rec = fit_run(sig, spec)
    assert rec.initial_state.estimated is True
    e = rec.results["oe"].estimate
    assert e.theta_names == ("a1", "b1", "x0_1", "y0", "delay")
    np.testing.assert_allclose([*e.a, *e.b, *e.x0, e.y0, e.delay], [1, 1, 0.5, Y0, TAU], rtol=1e-6)
    # every method ran at the τ̂ of the search made with x(0)
    assert rec.results["srivc"].estimate.delay == rec.delay_search.delay


@pytest.mark.parametrize("tau", [0.05, 0.437, 2.0])
def test_a_second_order_delayed_step_from_rest_has_srivc_exact(tau):
    # a step at t0 with n = 2: y0's correction in srivc is one column (the unit step, exact at
    # the fixed point D = Â); its n + 1 free level columns s^{kα−1}/Â would nearly span the
    # delayed step's columns (srivc singular, condition 1e8–1e14 for τ of 5 to 200 samples)
    c = simulate_run(num=[0.5], den=[1.0, 1.5, 0.5], alpha=0.8, input="step", dt=0.01,
                     duration=20.0, y0=Y0, delay=tau, seed=1).columns  # fmt: skip
    s = Signals(c["t"], c["u"], c["y_clean"], {"t": "t", "u": "u", "y": "y"},
                Source("mem", "", "csv"), 0.01)  # fmt: skip
    spec = fid.build_spec(alpha=0.8, n=2, m=1, u0=0.0, y0="estimate", delay=tau, ic="off",
                          methods="srivc")  # fmt: skip
    e = fit_run(s, spec).results["srivc"].estimate
    assert e.converged
    # noise-free: the truth to 1e-7 (the long convolutions' round-off, the stopping rule)
    np.testing.assert_allclose([*e.a, e.b[0], e.y0], [1.5, 0.5, 0.5, Y0], rtol=1e-7)
