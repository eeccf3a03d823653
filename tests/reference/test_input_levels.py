"""``--u0 estimate`` with several inputs: y = y0 + Σ N_i/D e^{−τ_i p}(u_i − u0_i).

The log is the exact two-input simulation of tests/reference/logs.py (n 2, m (2, 1), α 0.7),
at rest at u1 = 0.4, u2 = −1.3, y = 21.5 before t0 (each level is several times the input's
excitation: a level dropped or swapped is far outside the tolerances). With no dead time the
two levels' steps at t0 pass through N1/D and N2/D, different shapes because m = (2, 1), so
the data determine both (:func:`fid.estimate._levels.check_levels`); with dead times each has
its own delayed step.

Tolerances: noise-free, srivc and oe reach their fixed point, where the output error is zero on
exact data: θ and the levels to 1e-9 (measured ≤ 2e-12; the rest is the simulator's round-off).
ls's regression on filtered data is biased by the filter's discretisation (about 1e-3 on θ,
as in test_multi_input_y0.py), and the levels it reads off that θ by about as much: 5e-3 on θ,
2e-3 on the levels.
"""

import numpy as np
import pytest

from fid.errors import IdentifiabilityError
from fid.estimate import check_levels
from fid.pipeline import fit_run
from fid.spec import build_spec
from fid.types import ModelStructure, Signals
from tests.reference.logs import TWO_INPUT_ALPHA, TWO_INPUT_TRUTH, theta_all, two_input_log

U0, U0_2, Y0 = 0.4, -1.3, 21.5
TAUS = (0.234, 0.517)
TOL = {"ls": (5e-3, 2e-3), "srivc": (1e-9, 1e-9), "oe": (1e-9, 1e-9)}  # (θ, levels)


def _spec(taus, **kw):
    delay = ",".join(map(str, taus)) if any(taus) else 0
    base = dict(alpha=TWO_INPUT_ALPHA, n=2, m="2,1", intersample="zoh,foh",
                methods="ls,srivc,oe", delay=delay)  # fmt: skip
    return build_spec(**{**base, **kw})


@pytest.mark.parametrize("y0", ["estimate", Y0], ids=["y0-estimated", "y0-known"])
@pytest.mark.parametrize("taus", [(0.0, 0.0), TAUS], ids=["no-delay", "delays"])
def test_both_inputs_levels_estimated_exactly(taus, y0):
    sig = two_input_log(taus, u0=U0, y0=Y0, u0_2=U0_2)
    rec = fit_run(sig, _spec(taus, u0="estimate", y0=y0))
    for m, (tol_theta, tol_level) in TOL.items():
        est = rec.results[m].estimate
        np.testing.assert_allclose(theta_all(est), TWO_INPUT_TRUTH, rtol=0, atol=tol_theta,
                                   err_msg=m)  # fmt: skip
        np.testing.assert_allclose(est.u0s, (U0, U0_2), rtol=0, atol=tol_level, err_msg=m)
        assert est.u0 == est.u0s[0], m
        assert est.y0 == pytest.approx(Y0, abs=tol_level), m
        assert est.theta_names[-2:] == ("u0", "u0_u2"), m
        assert all(s is not None and np.isfinite(s) for s in est.std_u0s), m


@pytest.mark.parametrize("which", ["first", "second"])
def test_one_of_two_levels_estimated(which):
    # the other input's level is given: it is subtracted, and stays exactly as given
    sig = two_input_log((0.0, 0.0), u0=U0, y0=Y0, u0_2=U0_2)
    u0 = f"estimate,{U0_2}" if which == "first" else f"{U0},estimate"
    rec = fit_run(sig, _spec((0.0, 0.0), u0=u0, y0="estimate"))
    for m, (tol_theta, tol_level) in TOL.items():
        est = rec.results[m].estimate
        np.testing.assert_allclose(theta_all(est), TWO_INPUT_TRUTH, rtol=0, atol=tol_theta,
                                   err_msg=m)  # fmt: skip
        fitted = 0 if which == "first" else 1
        assert est.u0s[fitted] == pytest.approx((U0, U0_2)[fitted], abs=tol_level), m
        assert est.u0s[1 - fitted] == (U0, U0_2)[1 - fitted], m  # the given level, exactly
        assert est.theta_names[-1] == ("u0" if which == "first" else "u0_u2"), m
        assert est.std_u0s[1 - fitted] is None, m


def test_levels_matter():
    # the same log with the second input's level taken as 0 and x(0) off: srivc is far from
    # θ (the tests above cannot pass by ignoring u0_2). With x(0) estimated it would fit
    # exactly: the free response and y0 span a known input's step response (c_0 = y0·a_n −
    # u0·b_m), the reason several levels and x(0) are not estimated together
    sig = two_input_log((0.0, 0.0), u0=U0, y0=Y0, u0_2=U0_2)
    spec = _spec((0.0, 0.0), u0=f"{U0},0", y0="estimate", methods="srivc", ic="off")
    est = fit_run(sig, spec).results["srivc"].estimate
    assert np.max(np.abs(theta_all(est) - TWO_INPUT_TRUTH)) > 1e-1


def test_standard_errors_cover_noise():
    # white output noise: each level's error is within 4 of its standard errors (a 6e-5
    # chance per level and method for a Gaussian), and the errors are of the noise's scale
    sig = two_input_log(TAUS, u0=U0, y0=Y0, u0_2=U0_2)
    rng = np.random.default_rng(17)
    noisy = Signals(t=sig.t, y=np.asarray(sig.y) + 0.05 * rng.standard_normal(sig.t.size),
                    names=sig.names, source=sig.source, dt=sig.dt,
                    input_names=sig.input_names, inputs=sig.inputs)  # fmt: skip
    rec = fit_run(noisy, _spec(TAUS, u0="estimate", y0="estimate", methods="srivc,oe"))
    for m in ("srivc", "oe"):
        est = rec.results[m].estimate
        for got, true, se in zip(est.u0s, (U0, U0_2), est.std_u0s, strict=True):
            assert se is not None and 1e-5 < se < 0.5, m
            assert abs(got - true) < 4 * se, (m, got, true, se)


def test_levels_not_determined_apart_is_one_line():
    # m = (1, 1), no dead time: both levels' steps are b_i·(1/D)[H], one shape: only
    # b1·u0_1 + b2·u0_2 is determined; said before anything is fitted, naming the inputs
    sig = two_input_log((0.0, 0.0), u0=U0, y0=Y0, u0_2=U0_2)
    with pytest.raises(IdentifiabilityError, match=r"inputs 'u1', 'u2' are not determined apart"):
        fit_run(sig, _spec((0.0, 0.0), m="1,1", u0="estimate", y0="estimate"))


def test_order_search_with_levels_estimated():
    # --n auto --m auto (α given): the structures that cannot tell the levels apart (m = 1
    # with two inputs, n = 1 with y0 and two levels) fail alone with the reason in their row,
    # before any fit; the search keeps the exact n 2, m (2, 2) (b2_u2 ≈ 0)
    sig = two_input_log((0.0, 0.0), u0=U0, y0=Y0, u0_2=U0_2)
    spec = _spec((0.0, 0.0), n="auto", m="auto", u0="estimate", y0="estimate",
                 methods="srivc,oe")  # fmt: skip
    rec = fit_run(sig, spec)
    rows = {(r["n"], r["m"]): r for r in rec.order_search.rows}
    for key in ((1, 1), (1, 2), (2, 1), (3, 1)):
        assert "not determined apart" in rows[key]["note"], key
        assert rows[key]["fit_percent"] is None, key
    est = rec.results[rec.selected].estimate
    assert (est.structure.n, est.structure.ms) == (2, (2, 2))
    np.testing.assert_allclose(est.u0s, (U0, U0_2), rtol=0, atol=1e-9)
    assert est.y0 == pytest.approx(Y0, abs=1e-9)


def test_several_levels_with_x0_refused():
    sig = two_input_log((0.0, 0.0), u0=U0, y0=Y0, u0_2=U0_2)
    with pytest.raises(IdentifiabilityError, match="only the first input's rest level"):
        fit_run(sig, _spec((0.0, 0.0), u0="estimate", y0=Y0, ic="on", methods="srivc"))


@pytest.mark.parametrize(
    ("ms", "delays", "y0", "ok"),
    [
        ((1, 1), (0.0, 0.0), False, False),  # one shared column
        ((2, 1), (0.0, 0.0), False, True),  # N1 has two coefficients: two columns
        ((1, 1), (0.0, 0.3), False, True),  # each its own delayed step
        ((1, 1), (0.3, 0.3), False, False),  # the same delayed step
        ((2, 2, 1), (0.0, 0.0, 0.0), False, False),  # three levels, two columns
        ((3, 2, 1), (0.0, 0.0, 0.0), True, True),  # n = 3: y0 takes λ^3's column
        ((1, 1, 1), (0.0, 0.0, 0.2), True, False),  # inputs 1 and 2 share, the delay aside
    ],
)
def test_check_levels_rule(ms, delays, y0, ok):
    st = ModelStructure(0.5, 3, ms)
    flags = (True,) * len(ms)
    if ok:
        check_levels(st, flags, delays, ic=False, y0=y0)
    else:
        with pytest.raises(IdentifiabilityError, match="not determined apart"):
            check_levels(st, flags, delays, ic=False, y0=y0)
