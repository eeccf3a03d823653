"""The operating point settings and helpers (fid.pipeline.offsets), the ``ic`` modes, and the
residual test's start-transient flag."""

import numpy as np
import pytest

from fid.errors import IdentifiabilityError, SpecError
from fid.pipeline.offsets import first_levels
from fid.pipeline.plan import plan_run
from fid.spec import build_spec
from fid.types import Signals, Source
from fid.validation import residual_test


def test_ic_modes_and_the_old_flag():
    assert build_spec(alpha=0.5, n=1, m=1).ic == "auto"  # the new default
    assert build_spec(alpha=0.5, n=1, m=1, ic=True).ic == "on"  # TOML `ic = true`, API ic=True
    assert build_spec(alpha=0.5, n=1, m=1, ic=False).ic == "off"
    with pytest.raises(SpecError, match="ic must be one of auto, on, off, got 'yes'"):
        build_spec(alpha=0.5, n=1, m=1, ic="yes")


def test_levels_are_numbers_first_or_estimate():
    s = build_spec(alpha=0.5, n=1, m=1, u0="3.5", y0="estimate")
    assert s.u0 == 3.5 and s.y0 == "estimate"
    assert build_spec(alpha=0.5, n=1, m=1, y0=2).y0 == 2.0
    assert build_spec(alpha=0.5, n=1, m=1).u0 == "auto"  # decided from the log (rest.py)
    for bad, msg in (("warm", "must be a number, auto, first or estimate"),
                     (True, "must be a number, auto, first or estimate"),
                     (float("inf"), "must be a finite number")):  # fmt: skip
        with pytest.raises(SpecError, match=msg):
            build_spec(alpha=0.5, n=1, m=1, y0=bad)


def test_first_levels_average_y_before_u_moves():
    u = np.array([2.0, 2.0, 2.0, 5.0, 5.0])
    y = np.array([1.0, 3.0, 2.0, 9.0, 9.0])
    assert first_levels(u, y) == (2.0, 2.0, 3)
    # u changes at once, or never (a step test): the first sample alone
    assert first_levels(np.array([1.0, 2.0]), np.array([4.0, 7.0])) == (1.0, 4.0, 1)
    assert first_levels(np.ones(4), np.arange(4.0)) == (1.0, 0.0, 1)


def test_a_decaying_start_transient_is_named():
    # white noise: no transient; the same noise plus 5·e^{-t/τ} over the first ~5 %: flagged,
    # and the advice names the initial state instead of the order
    rng = np.random.default_rng(0)
    N = 4000
    e, u = rng.standard_normal(N), rng.standard_normal(N)
    white = residual_test(e, u)
    assert not white.start_transient and 0.7 < white.start_ratio < 1.3
    tr = residual_test(e + 5 * np.exp(-np.arange(N) / 60.0), u)
    assert tr.start_transient and tr.start_ratio > 2
    assert not tr.passed and "initial state" in tr.summary() and "n/m" in tr.summary()
    # a transient at the end is not one at the start
    late = residual_test(e + 5 * np.exp(-np.arange(N)[::-1] / 60.0), u)
    assert not late.start_transient


def test_x0_with_both_levels_is_refused_and_auto_leaves_it_out():
    # with x(0) free only y0·a_n − u0·b_m is new: the two levels cannot both be estimated
    from fid.pipeline.simulate import simulate_run

    c = simulate_run(num=[1.0], den=[1.0, 1.0], alpha=0.5, input="prbs", duration=10.0,
                     u0=1.0, y0=2.0).columns  # fmt: skip
    s = Signals(t=c["t"], u=c["u"], y=c["y_clean"], names={"u": "u"},
                source=Source("mem", "", "csv"), dt=0.01)  # fmt: skip
    both = dict(alpha=0.5, n=1, m=1, u0="estimate", y0="estimate")
    with pytest.raises(IdentifiabilityError, match="not determined together"):
        plan_run(s, build_spec(ic="on", **both))
    from fid.pipeline import fit_run

    rec = fit_run(s, build_spec(methods="srivc", **both))
    assert rec.initial_state.estimated is False
    assert "both rest levels" in rec.initial_state.note
