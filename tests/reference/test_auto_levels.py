"""``--u0/--y0 auto`` and ``--ic auto`` read the log's start (issue 19, items 5 and 7): a step
test from rest gets the data's gain and rest level with no x(0); a PRBS that never visits 0 and
a log whose plant rested away from zero get their levels estimated; known truth throughout."""

import numpy as np
import pytest

import fid
from fid.fractional import CommensurateTF
from fid.types import Signals, Source

ALPHA = 0.7
GAIN, TAU = 0.85, 40.0  # G = K / (τ s^α + 1): °C per % of heater power
G = CommensurateTF([GAIN / TAU], [1.0, 1.0 / TAU], ALPHA)


def _signals(t, u, y) -> Signals:
    return Signals(
        t=t,
        u=u,
        y=y,
        names={"t": "t", "u": "Q1", "y": "T1"},
        source=Source("synthetic.csv", "0" * 64, "csv"),
        dt=float(t[1] - t[0]),
    )


def _from_rest(dev, *, u0, y0, dt=1.0, noise=0.0, seed=0):
    """y = y0 + G(u − u0) from rest at (u0, y0), u − u0 = ``dev`` (plus white noise)."""
    y = y0 + fid.simulate(G, dev, dt).y
    if noise:
        y = y + noise * np.random.default_rng(seed).standard_normal(y.size)
    return _signals(dt * np.arange(dev.size), u0 + dev, y)


def _step_from_rest(noise=0.05, N=800, pre=60):
    dev = np.where(np.arange(N) >= pre, 50.0, 0.0)  # the heater off for a minute, then 50 %
    return _from_rest(dev, u0=0.0, y0=22.5, noise=noise)


def test_a_step_test_from_rest_has_the_datas_gain_and_level():
    rec = fid.fit_run(_step_from_rest(), fid.build_spec(alpha=ALPHA, n=1, m=1, methods="srivc,oe"))
    op = rec.operating_point
    assert op.u0.auto == "rest" and op.y0.auto == "rest" and op.start.at_rest
    # y0 is the mean of the 60 steady samples: its error ~0.05/√60 = 0.006 °C; 4σ
    assert abs(op.y0.value - 22.5) < 4 * 0.05 / np.sqrt(60)
    assert op.u0.value == 0.0
    assert rec.initial_state.estimated is False and "starts at rest" in rec.initial_state.note
    est = rec.results[rec.selected].estimate
    assert est.x0 is None
    # the static gain b1/a1 to 1 % (30 dB of a 42 °C response: its standard error ≈ 0.1 %)
    assert est.b[0] / est.a[0] == pytest.approx(GAIN, rel=0.01)


def test_a_step_at_t0_is_a_response_from_rest():
    # the TCLab log's shape: the heater at 50 % from the first sample, y at 22.5 °C before;
    # no window shows the rest, but u0 = 0 before t0 (assumed, said) makes the log a step at
    # t0 and its response one from rest: x(0) = 0 (it must not stand in for the step's
    # response), y0 estimated with it (the step response is 0 at t0, so y0 and the gain part)
    rec = fid.fit_run(
        _step_from_rest(pre=0), fid.build_spec(alpha=ALPHA, n=1, m=1, methods="srivc,oe")
    )
    op = rec.operating_point
    assert op.u0.auto == "assumed" and op.u0.value == 0.0
    assert op.start.step_at_t0 and not op.start.at_rest
    assert op.y0.auto == "estimate"
    assert rec.initial_state.estimated is False and "a step at t0" in rec.initial_state.note
    assert any("0 is assumed" in w for w in rec.warnings)
    est = rec.results["oe"].estimate
    assert est.x0 is None
    # σ 0.05 on a 42 °C rise over 800 samples: y0's standard error ≈ 0.01 °C, the gain's 0.1 %
    assert est.y0 == pytest.approx(22.5, abs=0.05)
    assert est.b[-1] / est.a[-1] == pytest.approx(GAIN, rel=0.01)


def test_a_step_test_from_rest_with_alpha_searched():
    rec = fid.fit_run(_step_from_rest(), fid.build_spec(alpha="auto", n=1, m=1, methods="srivc,oe"))
    est = rec.results[rec.selected].estimate
    assert rec.initial_state.estimated is False
    assert est.structure.alpha == pytest.approx(ALPHA, abs=0.03)  # α's std here ≈ 0.005
    assert est.b[0] / est.a[0] == pytest.approx(GAIN, rel=0.02)


def _prbs(N=1500, hold=25, seed=3):
    rng = np.random.default_rng(seed)
    return np.repeat(rng.choice([-1.5, 1.5], N // hold + 1), hold)[:N]


@pytest.mark.parametrize("noise", [0.0, 0.02])
def test_a_prbs_that_never_visits_zero_gets_its_levels_estimated(noise):
    # between 3.41 and 6.41 V, the plant at rest at the PRBS mean 4.91 before t0. For n = 1
    # "u0, y0" and "y0 with x(0), u0 at the mean" are one family of responses: noise-free
    # both fits are exact, their BICs count as equal (EXACT_FIT) and the tie rule (no x(0))
    # decides; with noise they agree to the optimisers' tolerance
    s = _from_rest(_prbs(), u0=4.91, y0=12.0, noise=noise)
    rec = fid.fit_run(s, fid.build_spec(alpha=ALPHA, n=1, m=1, methods="srivc,oe"))
    op = rec.operating_point
    assert not op.start.at_rest and not op.start.near_zero
    assert op.u0.auto == "estimate" and op.y0.auto == "estimate"
    est = rec.results["oe"].estimate
    if noise == 0:
        # exact to the simulator's accuracy (its kernels to ~1e-12; 1e-6 allows the
        # optimisers' stopping rules)
        assert est.u0 == pytest.approx(4.91, rel=1e-6)
        assert est.y0 == pytest.approx(12.0, rel=1e-6)
        assert est.b[0] / est.a[0] == pytest.approx(GAIN, rel=1e-6)
    else:
        # within 4 of oe's standard errors (the Gauss–Newton covariance at σ 0.02: 0.004 and
        # 0.003 here), the gain to 2 %
        sd = dict(zip(est.theta_names, np.sqrt(np.diag(est.cov)), strict=True))
        assert abs(est.u0 - 4.91) < 4 * sd["u0"] and abs(est.y0 - 12.0) < 4 * sd["y0"]
        assert est.b[0] / est.a[0] == pytest.approx(GAIN, rel=0.02)


@pytest.mark.parametrize("n", [1, 2])
def test_a_log_that_starts_moving_gets_the_steady_state_it_left(n):
    # rest at (2, 129.3) before t0; at t0 the input steps to 7 and holds 40 s, then a PRBS
    # around it: the first 40 samples are not steady (y rises), so the levels are estimated
    # (with noise: a BIC between exact fits of noise-free data compares round-off). For n = 1
    # "u0, y0" and "y0 with x(0)" are the same responses; the tie goes to the one without x(0)
    global G
    # n = 2: roots of λ² + 0.55λ + 0.025 at −0.05 and −0.5 (72 s and 2.7 s), the same gain
    G2 = fid.CommensurateTF([0.1, GAIN * 0.025], [1.0, 0.55, 0.025], ALPHA)
    plant, G = G, (G if n == 1 else G2)
    try:
        dev = np.r_[np.full(40, 5.0), 5.0 + _prbs(N=1200)]
        s = _from_rest(dev, u0=2.0, y0=129.3, noise=0.02)
    finally:
        G = plant
    rec = fid.fit_run(s, fid.build_spec(alpha=ALPHA, n=n, m=n, methods="srivc,oe"))
    op = rec.operating_point
    assert op.start.window_samples == 40 and not op.start.at_rest
    est = rec.results["oe"].estimate
    # whichever reading of the start is kept, the operating line is the plant's: y = y0 +
    # G(0)(u − u0) at u = 7 is 129.3 + 0.85·5 (to 0.1 %: the noise is 0.5 % of the response)
    g0 = est.b[-1] / est.a[-1]
    assert est.y0 + g0 * (7.0 - est.u0) == pytest.approx(129.3 + GAIN * 5.0, rel=1e-3)
    assert g0 == pytest.approx(GAIN, rel=0.01)
    if n == 1:  # the tie goes to the levels: the steady state the log left, within 4 s.e.
        assert est.x0 is None, rec.initial_state.note
        names = list(est.theta_names)
        se = np.sqrt(np.diag(est.cov))
        assert abs(est.u0 - 2.0) < 4 * se[names.index("u0")]
        assert abs(est.y0 - 129.3) < 4 * se[names.index("y0")]


def test_a_log_at_zero_keeps_the_convention():
    # the paper's case: starts at zero (x(0) = 0 here), levels 0 with nothing estimated
    s = _from_rest(_prbs(), u0=0.0, y0=0.0)
    rec = fid.fit_run(s, fid.build_spec(alpha=ALPHA, n=1, m=1, methods="ls,srivc"))
    op = rec.operating_point
    assert op.start.near_zero and op.u0.auto == "zero" and op.y0.auto == "zero"
    assert op.u0.value == 0.0 and op.y0.value == 0.0
    assert "levels zero, x(0) zero" in rec.initial_state.note
    est = rec.results["srivc"].estimate
    assert est.u0 == 0.0 and est.y0 == 0.0  # known, not estimated
    assert est.b[0] / est.a[0] == pytest.approx(GAIN, rel=1e-6)


def test_first_warns_when_y_moves_in_its_window():
    dev = np.r_[np.full(40, 5.0), 5.0 + _prbs(N=600)]
    s = _from_rest(dev, u0=2.0, y0=129.3)
    rec = fid.fit_run(s, fid.build_spec(alpha=ALPHA, n=1, m=1, methods="srivc", u0=2.0, y0="first"))
    assert any(w.startswith("y0 first:") and "moves" in w for w in rec.warnings)
