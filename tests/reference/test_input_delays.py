"""One dead time per input (MISO with delays): y = N1/D u1(t − τ1) + N2/D u2(t − τ2).

The reference is the exact simulation (tests/reference/test_delay.py checks the delayed
filters against a ten times finer undelayed grid, tests/reference/test_simulate_exact.py the
undelayed ones against mpmath and scipy). Noise-free, with the delays given, srivc and oe must
recover θ to ≤ 1e-6 (the issue's bound): at their fixed point the output error is zero on exact
data. The delays are τ1 = 0.23 s and τ2 = 0.51 s (whole samples at dt = 0.01 s: an index
shift) and 0.234 s, 0.517 s (between samples: every filter's kernels on the shifted grid).
"""

import numpy as np
import pytest

from fid.pipeline import fit_run
from fid.spec import build_spec
from tests.reference.logs import (
    TWO_INPUT_ALPHA,
    TWO_INPUT_DEN,
    TWO_INPUT_NUMS,
    TWO_INPUT_TRUTH,
    nonuniform_two_input_log,
    theta_all,
    two_input_log,
)

ALPHA, DEN, (NUM1, NUM2) = TWO_INPUT_ALPHA, TWO_INPUT_DEN, TWO_INPUT_NUMS
TRUE = TWO_INPUT_TRUTH  # a1 a2 b1 b2 b1_u2
DT, N = 0.01, 3001


def _signals(taus, hows=("zoh", "foh")):
    return two_input_log(taus, hows)


_theta = theta_all


@pytest.fixture(scope="module", params=[(0.23, 0.51), (0.234, 0.517)], ids=["grid", "subsample"])
def fitted(request):
    taus = request.param
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="ls,srivc,oe",
                      delay=",".join(map(str, taus)))  # fmt: skip
    return taus, fit_run(_signals(taus), spec)


@pytest.mark.parametrize("method", ["srivc", "oe"])
def test_noise_free_two_delayed_inputs_exact(fitted, method):
    taus, rec = fitted
    est = rec.results[method].estimate
    np.testing.assert_allclose(_theta(est), TRUE, rtol=0, atol=1e-6)
    assert est.delays == taus and est.delay == taus[0]
    # ŷ from the estimate (score/predict's code) is y to the accuracy of θ
    r = rec.results[method]
    assert np.max(np.abs(r.y_hat - rec.signals.y)) < 1e-6 * np.max(np.abs(rec.signals.y))
    np.testing.assert_allclose(sum(r.contributions), r.y_hat, rtol=0, atol=1e-12)


def test_ls_honours_the_delays(fitted):
    # ls is biased without noise (y taken linear between samples): its bound is 1e-3
    # relative, as in test_several_inputs.py; with the delays dropped it is far off
    taus, rec = fitted
    np.testing.assert_allclose(_theta(rec.results["ls"].estimate), TRUE, rtol=1e-3)
    assert rec.results["ls"].estimate.delays == taus


def test_the_delays_matter():
    # the same log fitted with the first input's delay only: the second input's τ2 unmodelled,
    # srivc is far from θ (so the test above cannot pass by ignoring τ2)
    taus = (0.23, 0.51)
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc",
                      delay="0.23,0")  # fmt: skip
    est = fit_run(_signals(taus), spec).results["srivc"].estimate
    assert np.max(np.abs(_theta(est) - TRUE)) > 1e-2


def test_wrong_count_of_delays_is_refused():
    from fid.errors import SpecError

    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc",
                      delay="0.1,0.2,0.3")  # fmt: skip
    with pytest.raises(SpecError, match=r"delay must be one value or one per input \(2 inputs\), "
                                        r"got 3: 0.1,0.2,0.3"):  # fmt: skip
        fit_run(_signals((0.0, 0.0)), spec)


def test_each_inputs_frequency_response_has_its_own_delay(fitted):
    # closed form: N_i(jω)/D(jω)·e^{−jωτ_i} of the true plant; the noise-free estimate's is
    # that to the accuracy of θ (1e-6), and its phase is the undelayed one minus ωτ_i
    from fid.frequency import input_response, model_response

    taus, rec = fitted
    est = rec.results["oe"].estimate
    w = np.logspace(-1, 1.5, 40)
    z = (1j * w) ** ALPHA
    for i, num in enumerate((NUM1, NUM2)):
        true = np.polyval(num, z) / np.polyval(DEN, z) * np.exp(-1j * w * taus[i])
        r = input_response(est, w, i)
        np.testing.assert_allclose(r.response, true, rtol=1e-5, atol=0)
        assert r.std_db is not None and r.std_deg is not None
        undelayed = model_response(est.models[i], w)
        np.testing.assert_allclose(
            np.deg2rad(r.phase_deg - undelayed.phase_deg), -w * taus[i], rtol=0, atol=1e-9
        )


def test_non_uniform_two_delayed_inputs_exact():
    # as test_several_inputs.py's non-uniform case, with τ1 = 0.2345 s and τ2 = 0.4567 s (not
    # multiples of the 1 ms grid): u1 held and u2 linear between the kept samples, simulated
    # exactly on that grid with the delays, y read at the samples; srivc recovers θ to 1e-6
    taus = (0.2345, 0.4567)
    sig = nonuniform_two_input_log(taus)
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc",
                      delay="0.2345,0.4567")  # fmt: skip
    rec = fit_run(sig, spec)
    assert "non-uniform" in rec.grid_note
    est = rec.results["srivc"].estimate
    assert est.delays == taus
    err = np.max(np.abs(_theta(est) / TRUE - 1))
    assert err < 1e-6, err


def test_one_delay_applies_to_every_input():
    from fid.inputs import per_input_delays

    assert per_input_delays("0.2", 3) == (0.2, 0.2, 0.2)
    assert per_input_delays([0.1, 0.2], 2) == (0.1, 0.2)
    assert per_input_delays(0.0, 2) == (0.0, 0.0)
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc",
                      delay="0.3")  # fmt: skip
    est = fit_run(_signals((0.3, 0.3)), spec).results["srivc"].estimate
    assert est.delays == (0.3, 0.3)
    np.testing.assert_allclose(_theta(est), TRUE, rtol=0, atol=1e-6)


@pytest.mark.parametrize("taus", [(0.234, 0.517), (0.517, 0.0)], ids=["both", "one-zero"])
def test_delay_auto_recovers_every_inputs_delay(taus):
    # noise-free: every τ_i to 1e-6 s and θ to 1e-6 — the exact data's output error is zero
    # only at the truth, and oe's joint refinement reaches it from the lag scan's start
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc,oe",
                      delay="auto", max_delay=1.0)  # fmt: skip
    rec = fit_run(_signals(taus), spec)
    assert rec.delay_search is not None and rec.delay_search.delays == pytest.approx(taus, abs=1e-6)
    for m in ("srivc", "oe"):
        est = rec.results[m].estimate
        np.testing.assert_allclose(est.delays, taus, rtol=0, atol=1e-6)
        np.testing.assert_allclose(_theta(est), TRUE, rtol=0, atol=1e-6)
    oe = rec.results["oe"].estimate
    assert oe.theta_names[-2:] == ("delay", "delay_u2")
    assert all(s is not None for s in oe.std_delays)
