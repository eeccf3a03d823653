"""The same log in other units gives the exactly transformed model and the same decisions
(issue 19, item 8): every threshold of fid is relative to the problem's own scale.

With t' = c·t, u' = k_u·u, y' = k_y·y the model y = y0 + N(s^α)/D(s^α) (u − u0) becomes, in
s' = s/c, a_i' = a_i·c^{−iα} and b_j' = (k_y/k_u)·b_j·c^{(m−j)α − nα} (D and N divided by
c^{nα}), u0' = k_u·u0, y0' = k_y·y0, x(0)' scaled like y; α, the structure, the x(0) and level
decisions and the warnings (their wording and every relative figure) are the same.
"""

import numpy as np
import pytest

import fid
from fid.types import Signals, Source

C, KU, KY = 3600.0, 1e3, 1e-2  # hours → seconds; u in mV; y in hundredths


def _log(t_scale=1.0, u_scale=1.0, y_scale=1.0):
    G = fid.CommensurateTF([1.0, 2.0], [1.0, 5.0, 10.0], 0.6)
    rng = np.random.default_rng(11)
    N, dt = 3000, 0.02
    e = np.repeat(rng.choice([-1.0, 1.0], N // 5 + 1), 5)[:N]
    y = 7.0 + fid.simulate(G, e, dt).y + 0.002 * rng.standard_normal(N)  # at rest at (3, 7)
    u = 3.0 + e
    t = dt * np.arange(N)
    return Signals(
        t=t * t_scale, u=u * u_scale, y=y * y_scale, names={"t": "t", "u": "u", "y": "y"},
        source=Source("x.csv", "0" * 64, "csv"), dt=dt * t_scale,
    )  # fmt: skip


def _scaled(est, n, m, alpha):
    a = np.array([est.a[i] * C ** (-(i + 1) * alpha) for i in range(n)])
    b = np.array([est.b[j] * KY / KU * C ** ((m - 1 - j) * alpha - n * alpha) for j in range(m)])
    return a, b


@pytest.fixture(scope="module")
def fits():
    spec = fid.build_spec(alpha="auto", n="auto", max_order=2, methods="srivc,oe")
    return fid.fit_run(_log(), spec), fid.fit_run(_log(C, KU, KY), spec)


def test_the_same_decisions(fits):
    a, b = fits
    assert (a.structure.n, a.structure.m) == (b.structure.n, b.structure.m)
    assert a.selected == b.selected
    assert a.initial_state.estimated == b.initial_state.estimated
    for k in ("u0", "y0"):
        assert getattr(a.operating_point, k).auto == getattr(b.operating_point, k).auto
        assert getattr(a.operating_point, k).mode == getattr(b.operating_point, k).mode
    assert a.operating_point.start.at_rest == b.operating_point.start.at_rest
    assert [w.split(":")[0] for w in a.warnings] == [w.split(":")[0] for w in b.warnings]
    ra = [(r["n"], r["m"], r["stable"], r["converged"]) for r in a.order_search.rows]
    rb = [(r["n"], r["m"], r["stable"], r["converged"]) for r in b.order_search.rows]
    assert ra == rb


def test_the_transformed_model(fits):
    # oe's joint optimum (θ, α) does not depend on the search's path: 1e-6 on α and 1e-5
    # relative on θ (its stopping rule, scipy's ftol 1e-8 of the cost). srivc's α is the α
    # search's, refined to XATOL: its path (round-off in other units) may end anywhere inside
    # that tolerance, and θ follows α (corr ≈ 0.99; ∂b/∂α·XATOL is ~0.4 % here): 2·XATOL on α,
    # 1e-2 relative on θ — a unit slipping into a threshold moves them by orders more
    from fid.search.alpha_order import XATOL

    a, b = fits
    for m, tol_alpha, tol_theta in (("oe", 1e-6, 1e-5), ("srivc", 2 * XATOL, 1e-2)):
        ea, eb = a.results[m].estimate, b.results[m].estimate
        alpha = ea.structure.alpha
        assert eb.structure.alpha == pytest.approx(alpha, abs=tol_alpha), m
        sa, sb = _scaled(ea, ea.structure.n, ea.structure.m, alpha)
        np.testing.assert_allclose(eb.a, sa, rtol=tol_theta, err_msg=m)
        np.testing.assert_allclose(eb.b, sb, rtol=tol_theta, err_msg=m)
        for lvl, k in (("u0", KU), ("y0", KY)):
            va, vb = getattr(ea, lvl), getattr(eb, lvl)
            if va is not None:
                assert vb == pytest.approx(va * k, rel=tol_theta), (m, lvl)
        assert a.results[m].fit_percent == pytest.approx(b.results[m].fit_percent, abs=1e-3)
