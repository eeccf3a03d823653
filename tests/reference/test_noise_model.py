"""A noise model (issue 22): RIVC and Box–Jenkins oe, and closed-loop instruments from r.

Held-out cases from the exact generator (tests/reference/closed_loop.py): G(s) = 2/(s^1.2 +
1.5 s^0.6 + 1), N = 10000, 25 dB, noise white through 0.5/(s + 0.5). The yardstick is the
Cramér–Rao bound of the true Box–Jenkins model (benchmarks/accuracy_noise.py computes it per
seed): on these cases 4.55/2.34/2.50 % of a1/a2/b1 in open loop and 4.11/2.10/2.20 % closed. The
20-seed Monte Carlo of every method is ``make bench-accuracy``; these are fixed-seed cut-downs.
"""

import numpy as np
import pytest

from fid.errors import SpecError
from fid.estimate import least_squares, noise_orders, noise_text, output_error, srivc
from fid.prefilter import make_grid, prefilter, reference_projection
from fid.types import FilterSpec, ModelStructure, Signals, Source
from tests.reference.closed_loop import TRUTH, case

ST = ModelStructure(0.6, 2, 1)
F = FilterSpec("svf", coefficients=(2.0, 1.0))
#: the Cramér–Rao bound's standard deviation of a1, a2, b1 in % (measured, see above)
CRB_OPEN, CRB_CLOSED = np.array([4.55, 2.34, 2.50]), np.array([4.11, 2.10, 2.20])


def grid_of(c, reference=False):
    s = Signals(c.t, c.u, c.y, {"u": "u", "r": "r"}, Source("sim", "", "csv"), 0.01,
                reference=c.r if reference else None)  # fmt: skip
    return make_grid(s, "zoh")


def start(g):
    return least_squares(prefilter(g, ST, F))


def summary(ests):
    th = np.array([e.theta[:3] for e in ests])
    se = np.array([np.sqrt(np.diag(e.cov))[:3] for e in ests])
    rms = np.sqrt(np.mean(((th - TRUTH) / TRUTH * 100) ** 2, axis=0))
    cover = np.mean(np.abs(th - TRUTH) <= 1.96 * se, axis=0)
    return rms, cover


@pytest.fixture(scope="module")
def open_loop():
    return [grid_of(case(10_000, s, noise="coloured", loop=False)) for s in range(12)]


def test_rivc_and_box_jenkins_reach_the_cramer_rao_bound(open_loop):
    # 12 seeds: rms within 1.5× the CRB (the rms of 12 draws is itself ±20 %; measured
    # 0.92–1.05× it over 20 seeds, srivc without a noise model 1.3–1.5×), coverage ≥ 10 of 12
    # (an exact 95 % interval: P ≥ 0.98); the fitted noise model is the true AR(1)
    rivc = [srivc(g, ST, *(lambda e: (e.a, e.b))(start(g)), noise="auto") for g in open_loop]
    assert all(e.covariance == "noise model AR(1)" for e in rivc)
    assert all(abs(e.noise.d[1] + np.exp(-0.005)) < 0.01 for e in rivc)
    rms, cover = summary(rivc)
    assert np.all(rms < 1.5 * CRB_OPEN) and np.all(cover >= 10 / 12), (rms, cover)
    bj = [
        output_error(g, ST, e.a, e.b, noise="auto")
        for g, e in zip(open_loop[:6], rivc[:6], strict=True)
    ]
    assert all(e.covariance == "noise model AR(1)" for e in bj)
    for e, r in zip(bj, rivc[:6], strict=True):  # one minimum: BJ and RIVC agree within 0.2 SE
        assert np.all(np.abs(e.theta[:3] - r.theta[:3]) < 0.2 * np.sqrt(np.diag(r.cov))[:3])


@pytest.mark.closed_loop
def test_closed_loop_with_the_reference_and_a_noise_model():
    # closed loop, coloured: srivc with instruments from r and RIVC's noise model. 12 seeds,
    # rms within 1.5× the CRB and coverage ≥ 10 of 12 (measured over 20 seeds: rms
    # 4.30/1.94/2.35 %, the CRB 4.11/2.10/2.20; coverage 95–100 %)
    ests = []
    for s in range(12):
        g = grid_of(case(10_000, s, noise="coloured", loop=True), reference=True)
        ests.append(srivc(g, ST, *(lambda e: (e.a, e.b))(start(g)), noise="auto"))
    rms, cover = summary(ests)
    assert np.all(rms < 1.5 * CRB_CLOSED) and np.all(cover >= 10 / 12), (rms, cover)
    assert any("instruments from r" in n for n in ests[0].notes)


@pytest.mark.closed_loop
def test_the_share_of_u_from_r_is_close_to_the_noise_free_input():
    # û against the loop's input without noise (the same r at 400 dB): within 5 % rms of u
    # (measured 2.0 % white, 3.0 % coloured: the Laguerre projection also fits some of the
    # slow noise u carries), explaining ≥ 99 % of u's variance
    for noise in ("white", "coloured"):
        c = case(10_000, 0, noise=noise, loop=True)
        clean = case(10_000, 0, noise=noise, loop=True, snr_db=400).u
        f = reference_projection(c.u, c.r)
        assert np.std(f.u_hat - clean) < 0.05 * np.std(clean)
        assert f.explained > 0.99 and f.terms >= 1 and 0 <= f.pole < 1


def test_a_white_noise_model_is_srivc_itself():
    # --noise auto on white noise: BIC keeps order (0, 0), whitening is the identity and RIVC
    # is SRIVC to the last bits (one code path; 1e-12 relative)
    g = grid_of(case(10_000, 1, noise="white", loop=False))
    ls = start(g)
    plain, auto = srivc(g, ST, ls.a, ls.b), srivc(g, ST, ls.a, ls.b, noise="auto")
    assert auto.covariance == "white" and auto.noise is not None and auto.noise.order == (0, 0)
    assert np.allclose(auto.theta, plain.theta, rtol=1e-12, atol=0)
    assert np.allclose(auto.cov, plain.cov, rtol=1e-12, atol=0)


def test_given_orders_are_fitted_as_given(open_loop):
    g = open_loop[0]
    ls = start(g)
    e = srivc(g, ST, ls.a, ls.b, noise="arma:2,1")
    assert e.noise.order == (2, 1) and e.noise.chosen == "given"
    assert e.covariance == "noise model ARMA(2,1)"


@pytest.mark.parametrize(
    ("text", "orders"),
    [("white", "white"), ("auto", "auto"), ("arma:2,1", (2, 1)),
     ("ar:3", (3, 0)), ("ma:1", (0, 1)), ("arma:0,0", "white"), ((1, 2), (1, 2))],
)  # fmt: skip
def test_noise_setting_grammar(text, orders):
    assert noise_orders(text) == orders
    assert noise_text(text) == (
        orders if isinstance(orders, str) else f"arma:{orders[0]},{orders[1]}"
    )


@pytest.mark.parametrize(
    "bad", ["pink", "AUTO", " auto", "arma:1", "arma:a,b", "ar:11", "arma:-1,0", "ar:1,2", 3]
)
def test_noise_setting_refuses_what_it_cannot_read(bad):
    # the grammar and the pipeline schema's pattern agree (a file checked in an editor passes
    # fid's check and the other way round)
    from fid.io._schema import first_violation
    from fid.settings import SETTING

    with pytest.raises(SpecError, match="noise must be white, auto, arma:P,Q"):
        noise_orders(bad)
    assert first_violation(bad, dict(SETTING["noise"].rule.schema)) is not None
    for good in ("white", "auto", "arma:10,0", "ar:3", "ma:1"):
        assert first_violation(good, dict(SETTING["noise"].rule.schema)) is None
