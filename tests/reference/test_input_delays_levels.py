"""Per-input dead times together with known rest levels (the two merged features):
y = y0 + N1/D (u1 − u0)(t − τ1) + N2/D u2(t − τ2), the plant at rest at (u0, y0) before t0.

The rest level is the first input's (with several inputs u0 is given, not estimated; y0 may be
estimated: test_multi_input_y0.py). The reference is the exact simulation of the deviations
(tests/reference/test_delay.py and test_simulate_exact.py check it); the log is u1 = u0 + the
excitation, y = y0 + the response. Noise-free, srivc and oe must recover θ to ≤ 1e-6 (as
test_input_delays.py: at their fixed point the output error is zero on exact data), and ŷ
(score's code, with the levels) must be the log's y: a level dropped or applied to the wrong
input, or a delay applied to the level, leaves an error of the level's size (u0 = 0.4,
y0 = −1.2 against y of order 1).
"""

import numpy as np
import pytest

from fid.pipeline import fit_run
from fid.report._json import model_inputs
from fid.spec import build_spec
from tests.reference.logs import (
    TWO_INPUT_ALPHA,
    TWO_INPUT_DEN,
    TWO_INPUT_NUMS,
    TWO_INPUT_TRUTH,
    theta_all,
    two_input_log,
)

ALPHA, DEN, (NUM1, NUM2) = TWO_INPUT_ALPHA, TWO_INPUT_DEN, TWO_INPUT_NUMS
TRUE = TWO_INPUT_TRUTH  # a1 a2 b1 b2 b1_u2
DT, N = 0.01, 3001
U0, Y0 = 0.4, -1.2
TAUS = (0.234, 0.517)


def _signals(taus=TAUS):
    return two_input_log(taus, u0=U0, y0=Y0)


_theta = theta_all


def _check(rec, methods):
    y = np.asarray(rec.signals.y)
    for m in methods:
        r = rec.results[m]
        np.testing.assert_allclose(_theta(r.estimate), TRUE, rtol=0, atol=1e-6)
        np.testing.assert_allclose(r.estimate.delays, TAUS, rtol=0, atol=1e-6)
        assert np.max(np.abs(r.y_hat - y)) < 1e-6 * np.max(np.abs(y))
    ins = model_inputs(rec, rec.results[methods[-1]].estimate)
    assert [d["u0"] for d in ins] == [U0, 0.0]  # the first input's level; the other's 0
    np.testing.assert_allclose([d["delay"] for d in ins], TAUS, rtol=0, atol=1e-6)


def test_given_delays_with_known_levels_exact():
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc,oe",
                      delay=",".join(map(str, TAUS)), u0=f"{U0},0", y0=Y0)  # fmt: skip
    _check(fit_run(_signals(), spec), ("srivc", "oe"))


def test_delay_auto_with_known_levels_exact():
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc,oe",
                      delay="auto", max_delay=1.0, u0=f"{U0},0", y0=Y0)  # fmt: skip
    rec = fit_run(_signals(), spec)
    assert rec.delay_search is not None
    assert rec.delay_search.delays == pytest.approx(TAUS, abs=1e-6)
    _check(rec, ("srivc", "oe"))
    oe = rec.results["oe"].estimate
    assert oe.theta_names[-2:] == ("delay", "delay_u2")


def test_the_levels_matter():
    # the same log fitted without its levels: srivc is far from θ (the tests above cannot
    # pass by ignoring u0 and y0)
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc",
                      delay=",".join(map(str, TAUS)), u0=0, y0=0)  # fmt: skip
    est = fit_run(_signals(), spec).results["srivc"].estimate
    assert np.max(np.abs(_theta(est) - TRUE)) > 1e-2
