"""``--y0 estimate`` with several inputs: y = y0 + N1/D (u1 − u0)(t − τ1) + N2/D u2(t − τ2).

y0 is one constant of the output, so it does not care how many inputs there are: ls and srivc
give it the level columns s^{kα−1}/F (the other inputs' numerators pass through unchanged), oe
has it as a parameter. The reference is the exact simulation of the deviations
(tests/reference/test_delay.py and test_simulate_exact.py check it); the log is u1 = u0 + the
excitation, y = 21.5 + the response (the level is ~20× the response: a level that leaked into
a numerator or was dropped is far outside the tolerances). Noise-free, srivc and oe recover θ
and y0 to ≤ 1e-6 (at their fixed point the output error is zero on exact data); ls's
regression on filtered data is biased by the filter's discretisation (1e-3 on θ, as in
test_input_delays_levels.py's setting), so its tolerance is 5e-3 on θ and 1e-3 on y0.
"""

import numpy as np
import pytest

from fid.pipeline import fit_run
from fid.spec import build_spec
from fid.types import Signals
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
Y0 = 21.5
TAUS = (0.234, 0.517)


def _signals(u0, taus):
    return two_input_log(taus, u0=u0, y0=Y0)


_theta = theta_all


@pytest.mark.parametrize("u0", [0.0, 0.4])
@pytest.mark.parametrize("taus", [(0.0, 0.0), TAUS], ids=["no-delay", "delays"])
def test_y0_estimated_with_two_inputs(u0, taus):
    delay = ",".join(map(str, taus)) if any(taus) else 0
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="ls,srivc,oe",
                      delay=delay, u0=f"{u0},0", y0="estimate")  # fmt: skip
    rec = fit_run(_signals(u0, taus), spec)
    y = np.asarray(rec.signals.y)
    for m, tol_theta, tol_y0 in (("ls", 5e-3, 1e-3), ("srivc", 1e-6, 1e-6), ("oe", 1e-6, 1e-6)):
        est = rec.results[m].estimate
        np.testing.assert_allclose(_theta(est), TRUE, rtol=0, atol=tol_theta, err_msg=m)
        assert est.y0 == pytest.approx(Y0, abs=tol_y0), m
        assert est.theta_names[-1] == "y0" and "u0" not in est.theta_names, m
        assert est.u0 == u0, m  # the known level, filled in
        se = float(np.sqrt(est.cov[-1, -1]))  # y0's standard error: finite, a parameter's
        assert np.isfinite(se) and se >= 0, m
        if m != "ls":
            assert np.max(np.abs(rec.results[m].y_hat - y)) < 1e-6 * np.max(np.abs(y)), m


def test_y0_estimated_with_two_inputs_and_x0():
    # --ic on: x(0) columns beside the level's (the plant starts at rest: x0 = 0)
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc,oe",
                      delay=",".join(map(str, TAUS)), u0="0.4,0", y0="estimate",
                      ic="on")  # fmt: skip
    rec = fit_run(_signals(0.4, TAUS), spec)
    for m in ("srivc", "oe"):
        est = rec.results[m].estimate
        np.testing.assert_allclose(_theta(est), TRUE, rtol=0, atol=1e-6, err_msg=m)
        np.testing.assert_allclose(est.x0, 0.0, rtol=0, atol=1e-6, err_msg=m)
        assert est.y0 == pytest.approx(Y0, abs=1e-6), m
        assert est.theta_names[-3:] == ("x0_1", "x0_2", "y0"), m


def test_y0_standard_error_covers_noise():
    # with output noise the standard error is that of a real parameter: y0's error is within
    # 4 σ̂ (a 6e-5 chance per method for a Gaussian) and σ̂ is of the noise's order / √N scale
    sig = _signals(0.4, TAUS)
    rng = np.random.default_rng(11)
    noisy = Signals(t=sig.t, y=np.asarray(sig.y) + 0.05 * rng.standard_normal(N),
                    names=sig.names, source=sig.source, dt=DT,
                    input_names=sig.input_names, inputs=sig.inputs)  # fmt: skip
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods="srivc,oe",
                      delay=",".join(map(str, TAUS)), u0="0.4,0", y0="estimate")  # fmt: skip
    rec = fit_run(noisy, spec)
    for m in ("srivc", "oe"):
        est = rec.results[m].estimate
        se = float(np.sqrt(est.cov[-1, -1]))
        assert 1e-4 < se < 0.5, m
        assert abs(est.y0 - Y0) < 4 * se, m
