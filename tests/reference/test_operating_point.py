"""Operating points, step tests from rest and the initial state by default (issue 10, items 1-2).

References: noise-free data from fid's exact simulator (the truth to round-off), and the
issue's accuracy items at small N with a fixed seed:

- a step test from rest with y0 ≠ 0 (α = 0.8, first order, 30 dB): a, b and y0 within 2σ;
- a log that starts far from rest (α = 0.5, first order, x(0) = 0.5, 35 dB) fitted with the
  default options: parameter error ≤ 1 % (13 % before ``--ic auto``).

The Monte Carlo rows (coverage over seeds) are in ``make bench-accuracy --only-offsets``.
"""

import numpy as np
import pytest

import fid
from fid.pipeline import fit_run
from fid.pipeline.simulate import simulate_run
from fid.types import Signals, Source


def _signals(cols, y):
    t = cols["t"]
    return Signals(
        t=t,
        u=cols["u"],
        y=y,
        names={"t": "t", "u": "u", "y": "y"},
        source=Source("mem", "", "csv"),
        dt=float(t[1] - t[0]),
    )


def _noisy(run, snr_db, seed):
    """y_clean + white noise of std = std(y_clean)/10^(snr/20) (the deviation's spread)."""
    c = run.columns
    sd = np.std(c["y_clean"]) / 10 ** (snr_db / 20)
    return c["y_clean"] + np.random.default_rng(seed).standard_normal(c["t"].size) * sd


def _step_test(noise_db=None, seed=0):
    run = simulate_run(num=[1.0], den=[1.0, 1.0], alpha=0.8, input="step", dt=0.01,
                       duration=10.0, y0=20.0)  # fmt: skip
    y = run.columns["y_clean"] if noise_db is None else _noisy(run, noise_db, seed)
    return _signals(run.columns, y)


def test_noise_free_step_test_with_an_ambient_offset_is_exact():
    # the zero-before-t0 convention makes u = 1 a step from rest at u0 = 0: exact filters, so
    # srivc and oe recover a, b, y0 to round-off (1e-8); ls's columns are exact too but its
    # equation-error solution of a near-collinear step regression keeps ~1e-5 (1e-4 stated)
    spec = fid.build_spec(alpha=0.8, n=1, m=1, y0="estimate", methods="ls,srivc,oe")
    rec = fit_run(_step_test(), spec)
    for name, tol in (("ls", 1e-4), ("srivc", 1e-8), ("oe", 1e-8)):
        e = rec.results[name].estimate
        assert abs(e.a[0] - 1) < tol and abs(e.b[0] - 1) < tol, (name, e.a, e.b)
        assert abs(e.y0 - 20) < 20 * tol, (name, e.y0)
        assert e.std_y0 is not None and "y0" in e.theta_names


def test_step_test_30db_estimates_within_two_sigma():
    # the accuracy item: α = 0.8, first order, 30 dB, y0 = 20 estimated
    rec = fit_run(_step_test(30, seed=0), fid.build_spec(alpha=0.8, n=1, m=1, y0="estimate"))
    assert rec.operating_point.y0.mode == "estimate"
    for name in ("srivc", "oe"):
        e = rec.results[name].estimate
        assert abs(e.a[0] - 1) <= 2 * e.std_a[0], (name, e.a, e.std_a)
        assert abs(e.b[0] - 1) <= 2 * e.std_b[0], (name, e.b, e.std_b)
        assert abs(e.y0 - 20) <= 2 * e.std_y0, (name, e.y0, e.std_y0)
    # the methods that cannot estimate a level were skipped, and said so
    assert any("nc-ls: skipped" in w for w in rec.warnings)


def test_known_and_first_rest_levels_are_subtracted():
    # y0 given or taken from the first sample (noise-free: exact) fits the same model
    s = _step_test()
    for y0 in (20.0, "first"):
        rec = fit_run(s, fid.build_spec(alpha=0.8, n=1, m=1, y0=y0, methods="srivc,oe"))
        e = rec.results["oe"].estimate
        assert e.y0 == 20.0 and e.std_y0 is None
        assert abs(e.a[0] - 1) < 1e-8 and abs(e.b[0] - 1) < 1e-8
        assert rec.results["oe"].fit_percent > 99.9999  # ŷ is the raw log's: y0 + G u


@pytest.mark.parametrize("levels", [dict(u0="estimate", y0=12.0), dict(u0=3.0, y0="estimate"),
                                    dict(u0="estimate", y0="estimate")])  # fmt: skip
def test_operating_point_levels_are_estimated_exactly(levels):
    # the paper's plant driven around u0 = 3 and resting at y0 = 12, noise-free: the level
    # columns are exact, so srivc and oe recover every parameter to round-off (1e-7 relative)
    run = simulate_run(num=[1.0, 2.0], den=[1.0, 5.0, 10.0], alpha=0.6, input="multisine",
                       dt=0.01, duration=40.0, u0=3.0, y0=12.0)  # fmt: skip
    # y(0) = y0 exactly in exact arithmetic (S(0) = 0); the FFT convolution leaves round-off,
    # ≤ 1e-13 of the response's scale (docs/method.md), here ~10: 1e-12
    assert abs(run.columns["u"].mean() - 3.0) < 0.5 and abs(run.columns["y_clean"][0] - 12) < 1e-12
    s = _signals(run.columns, run.columns["y_clean"])
    rec = fit_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="ls,srivc,oe", **levels))
    for name in ("srivc", "oe"):
        e = rec.results[name].estimate
        np.testing.assert_allclose(e.a, [5, 10], rtol=1e-7)
        np.testing.assert_allclose(e.b, [1, 2], rtol=1e-7)
        assert abs(e.u0 - 3) < 1e-7 and abs(e.y0 - 12) < 1e-7, (name, e.u0, e.y0)


def _far_from_rest(seed=1):
    run = simulate_run(num=[1.0], den=[1.0, 1.0], alpha=0.5, x0=[0.5], input="prbs", dt=0.01,
                       duration=20.0, seed=seed)  # fmt: skip
    return _signals(run.columns, _noisy(run, 35, seed + 2))


def test_default_fit_of_a_log_far_from_rest_is_unbiased():
    # the case: α = 0.5, x(0) = 0.5, 35 dB, default options. --ic auto keeps x(0)
    # (BIC) and every x(0)-capable method is within 1 %; with --ic off the same fit is biased
    s = _far_from_rest()
    rec = fit_run(s, fid.build_spec(alpha=0.5, n=1, m=1))
    assert rec.initial_state.mode == "auto" and rec.initial_state.estimated is True
    assert rec.initial_state.bic_with_x0 < rec.initial_state.bic_without_x0
    for name in ("ls", "srivc", "oe"):
        e = rec.results[name].estimate
        err = max(abs(e.a[0] - 1), abs(e.b[0] - 1))
        assert err <= 0.01, (name, e.a, e.b)
        assert abs(e.x0[0] - 0.5) < 0.01
    sel = rec.results[rec.selected].estimate
    assert max(abs(sel.a[0] - 1), abs(sel.b[0] - 1)) <= 0.01
    # (levels at zero as given: with --u0/--y0 auto the estimated levels would take up the
    # start instead, test_auto_levels.py)
    off = fit_run(s, fid.build_spec(alpha=0.5, n=1, m=1, ic="off", u0=0, y0=0, methods="srivc,oe"))
    e = off.results["oe"].estimate
    assert abs(e.a[0] - 1) > 0.1  # the bias --ic auto removes
    # and the residual test then names the initial state, not the order
    rt = off.results["oe"].residual_test
    assert rt is not None and rt.start_transient and "initial state" in rt.summary()


def test_logs_at_rest_keep_x0_off():
    # the shipped sample data and the paper's plant start at rest (x(0) = [0.01, 0.01] is
    # below the noise): auto chooses "off", so their fits are today's
    from fid.io import load
    from tests.conftest import ROOT

    s = load(ROOT / "sample_data" / "paper_example.csv")
    for kw in (dict(alpha=0.6, n=2, m=2, methods="ls,srivc"),
               dict(pipeline=str(ROOT / "pipelines" / "paper-example-1.toml"))):  # fmt: skip
        auto = fit_run(s, fid.build_spec(**kw))
        assert auto.initial_state.estimated is False, auto.initial_state
        off = fit_run(s, fid.build_spec(ic="off", **kw))
        for m, r in auto.results.items():
            np.testing.assert_array_equal(r.estimate.theta, off.results[m].estimate.theta)


@pytest.mark.parametrize("levels", [dict(u0=0.0, y0="estimate"), dict(u0="estimate", y0=12.0)])
def test_x0_and_a_rest_level_together_are_exact(levels):
    # a log that starts away from rest AND away from zero: with x(0) estimated only the step
    # column is new, one level is read off it and x(0) corrected (srivc, oe: round-off, 1e-8)
    run = simulate_run(num=[1.0, 2.0], den=[1.0, 5.0, 10.0], alpha=0.6, x0=[0.3, -0.2],
                       input="multisine", dt=0.01, duration=30.0, y0=12.0)  # fmt: skip
    s = _signals(run.columns, run.columns["y_clean"])
    rec = fit_run(s, fid.build_spec(alpha=0.6, n=2, m=2, ic="on", methods="ls,srivc,oe",
                                    **levels))  # fmt: skip
    for name in ("srivc", "oe"):
        e = rec.results[name].estimate
        np.testing.assert_allclose(np.r_[e.a, e.b, e.x0], [5, 10, 1, 2, 0.3, -0.2], atol=1e-8)
        assert abs(e.y0 - 12) < 1e-8 and abs(e.u0) < 1e-8
    # ls (equation error with the exact level columns) is within 3 % here: the start srivc
    # refines from
    e = rec.results["ls"].estimate
    np.testing.assert_allclose(np.r_[e.a, e.b], [5, 10, 1, 2], rtol=0.03)
    assert abs(e.x0[0] - 0.3) < 0.01
    # and --ic auto keeps x(0) on this log (BIC)
    auto = fit_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="srivc", y0="estimate"))
    assert auto.initial_state.estimated is True


def test_the_ls_decision_scores_its_fits_with_the_known_dead_time():
    # --ic auto with ls alone (no srivc) decides on ls's output-error BIC; with a known dead
    # time the two ls fits must be simulated with it (they were scored without it before:
    # σ̂²_oe ~2000× the noise's, BIC −15904 instead of −91741 on this log). The criterion
    # equals the ls row's own σ̂²_oe, whose fit is the decision's (handed on, not refitted)
    import math

    run = simulate_run(num=[1.0, 2.0], den=[1.0, 5.0, 10.0], alpha=0.6, input="prbs",
                       dt=0.01, duration=60.0, delay=0.3, seed=4)  # fmt: skip
    s = _signals(run.columns, _noisy(run, 30, 5))
    rec = fit_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="ls", delay=0.3))
    st = rec.initial_state
    assert st.estimated is False
    r = rec.results["ls"]
    N = s.n_samples
    s2 = float(np.mean((np.asarray(s.y) - r.y_hat) ** 2))
    # the same σ̂² from the same simulation: equal to the last digit of the criterion
    assert st.bic_without_x0 == pytest.approx(N * math.log(s2) + 4 * math.log(N), rel=1e-12)
    sd = np.std(run.columns["y_clean"]) / 10**1.5
    assert s2 < 2 * sd**2  # the delayed model reproduces y to the noise
