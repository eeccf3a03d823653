"""A candidate that fails ends that candidate, not the search (issue 19, items 1–3): its reason
is in the search's table and the search goes on; a run without a stable model is written and
exits 7."""

import json

import numpy as np
import pytest

import fid
import fid.search.alpha_order as search
from fid.errors import IdentifiabilityError, failure_reason
from fid.search.rescue import pad
from fid.types import Signals, Source

G = fid.CommensurateTF([1.0, 2.0], [1.0, 5.0, 10.0], 0.6)


@pytest.fixture(scope="module")
def grid():
    rng = np.random.default_rng(0)
    N = 1500
    u = np.repeat(rng.choice([-1.0, 1.0], N // 15 + 1), 15)[:N]
    y = fid.simulate(G, u, 0.02).y + 0.002 * rng.standard_normal(N)
    s = Signals(t=0.02 * np.arange(N), u=u, y=y, names={"t": "t", "u": "u", "y": "y"},
                source=Source("x.csv", "0" * 64, "csv"), dt=0.02)  # fmt: skip
    return fid.make_grid(s, "zoh")


def _failing_at(alphas, exc):
    """srivc_at raising ``exc`` at the given α (the others as usual)."""
    real = search.srivc_at

    def fake(grid, st, **kw):
        if round(st.alpha, 6) in alphas:
            raise exc
        return real(grid, st, **kw)

    return fake


def test_numerical_failures_at_some_alphas_do_not_stop_the_search(grid, monkeypatch):
    plain = search.search_alpha(grid, 2, 2)
    monkeypatch.setattr(search, "srivc_at", _failing_at({0.4, 1.0}, np.linalg.LinAlgError("SVD")))
    s = search.search_alpha(grid, 2, 2)
    # the same minimum, reached another way: within twice the refinement's tolerance
    assert s.alpha == pytest.approx(plain.alpha, abs=2 * search.XATOL)
    profile = dict(s.profile)
    assert profile[0.4] == float("inf") and profile[1.0] == float("inf")


def test_a_search_where_every_point_fails_raises_a_fid_error(grid, monkeypatch):
    every = {0.1, 0.2, 0.4, 0.6, 0.8, 1.0}
    monkeypatch.setattr(search, "srivc_at", _failing_at(every, ValueError("min() arg")))
    with pytest.raises(IdentifiabilityError, match="numerical failure .ValueError: min"):
        search.search_alpha(grid, 2, 2)


def test_a_failing_structure_is_a_row_with_its_reason_and_the_search_goes_on(grid, monkeypatch):
    real = search.srivc_at

    def fake(g, st, **kw):
        if st.n == 2 and st.m == 1:
            raise FloatingPointError("overflow in the kernels")
        return real(g, st, **kw)

    monkeypatch.setattr(search, "srivc_at", fake)
    monkeypatch.setattr(search, "_rescue_starts", lambda *a, **k: [])  # nothing to rescue with
    scored = []

    def score(est):
        scored.append(est)
        y = fid.simulate(est.tf(), grid.u, grid.dt).y
        from fid.types import Score
        from fid.validation import fit_percent

        return Score(fit_percent(grid.y, y), None, float(np.mean((grid.y - y) ** 2)), y, None)

    order = search.search_order(grid, alpha=0.6, n_values=[1, 2], m_values=[1, 2], ic=False,
                                prefilter="auto", score=score)  # fmt: skip
    rows = {(r["n"], r["m"]): r for r in order.rows}
    assert "FloatingPointError: overflow in the kernels" in rows[(2, 1)]["note"]
    assert rows[(2, 1)]["bic"] is None and order.chosen == (2, 2)


def test_failure_reasons_name_numpys_errors_and_keep_fids():
    assert failure_reason(IdentifiabilityError("singular")) == "singular"
    assert failure_reason(ValueError("a\nb")) == "numerical failure (ValueError: a b)"


def test_pad_keeps_the_lower_models_response():
    # (1,1) → (2,2): a cancelling pole–zero pair at λ = −c, the same transfer function
    low = fid.srivc(_grid1(), fid.ModelStructure(0.6, 1, 1), np.array([2.0]), np.array([1.0]))
    s = pad(low, fid.ModelStructure(0.6, 2, 2))
    assert s is not None and s.a.size == 2 and s.b.size == 2
    w = np.array([0.1, 1.0, 10.0])
    padded = fid.CommensurateTF(s.b, np.r_[1.0, s.a], 0.6)
    np.testing.assert_allclose(padded.freqresp(w), low.tf().freqresp(w),
                               rtol=1e-12)  # fmt: skip
    # (1,1) → (2,1): no room in the numerator: the same static gain, a pole 10× faster
    s1 = pad(low, fid.ModelStructure(0.6, 2, 1))
    g1 = fid.CommensurateTF(s1.b, np.r_[1.0, s1.a], 0.6)
    assert g1.freqresp([1e-9])[0] == pytest.approx(low.tf().freqresp([1e-9])[0])


def _grid1():
    u = np.sin(0.3 * np.arange(600) * 0.05)
    G1 = fid.CommensurateTF([1.0], [1.0, 2.0], 0.6)
    y = fid.simulate(G1, u, 0.05).y
    s = Signals(t=0.05 * np.arange(600), u=u, y=y, names={"t": "t", "u": "u", "y": "y"},
                source=Source("x.csv", "0" * 64, "csv"), dt=0.05)  # fmt: skip
    return fid.make_grid(s, "zoh")


def test_a_run_without_a_stable_model_is_written_and_exits_7(fid, tmp_path, monkeypatch):
    import fid.pipeline.fit as fit_mod
    from fid.pipeline.selection import Selection

    nothing = Selection(None, "no method gave a stable model", ("nothing is selected",))
    monkeypatch.setattr(fit_mod, "select", lambda results, validated: nothing)
    out = tmp_path / "run"
    r = fid("fit", "sample_data/paper_example.parquet", "-o", out, "--alpha", "0.6", "--n", "2",
            "--m", "2", "--method", "ls", "--quiet")  # fmt: skip
    line = r.assert_clean_error(7, "no method gave a stable model", "fit.json was written")
    doc = json.loads((out / "fit.json").read_text())
    assert doc["selected"] is None and "ls" in doc["estimates"]
    assert str(out) in line


def test_oe_can_start_again_from_ls_when_ls_was_not_asked_for():
    # --method srivc,oe on issue 23's three logs concatenated and re-stamped (what a user does
    # without a joint fit): oe's start from srivc leads nowhere stable and oe starts again from
    # ls, which only the prefiltered regression gives. It was let go once srivc was done
    # (AttributeError: 'NoneType' object has no attribute 'structure'); it is kept while a
    # method left may still fall back to ls
    import fid
    from fid.types import Signals, Source
    from tests.reference.test_joint import three_arrays

    arrays = three_arrays(0, noise_db=30.0)
    u = np.concatenate([a[1] for a in arrays])
    y = np.concatenate([a[2] for a in arrays])
    s = Signals(0.02 * np.arange(u.size), u, y, {"t": "t", "u": "u", "y": "y"},
                Source("abc.csv", "0" * 64, "csv"), 0.02)  # fmt: skip
    rec = fid.fit_run(s, fid.build_spec(alpha=0.6, n=2, m=1, methods="srivc,oe"))
    assert "oe" in rec.results and rec.selected is not None
