"""A validated run chooses by validation: the start of the log (fid/pipeline/initial_state.py,
``_best``) and, among close structures, by the better of srivc's and oe's validation fit
(fid/search/alpha_order.py, ``_validation``, ``_choose``, ``_oe_decides_close``)."""

from types import SimpleNamespace

import numpy as np
import pytest

from fid.pipeline import initial_state
from fid.search import alpha_order as search


def _fit(n_params: int, x0: bool = False):
    names = tuple(f"p{i}" for i in range(n_params))
    return SimpleNamespace(theta_names=names, x0=np.zeros(2) if x0 else None)


def test_the_start_of_highest_validation_fit_wins_over_a_lower_bic():
    # the buck converter at n = 2, m = 1: x(0) wins BIC by 610, loses validation by 3 points
    fits = [_fit(6), _fit(7, x0=True)]
    bics = [-1737.7, -2347.9]
    assert initial_state._best(bics, fits) == 1  # not validated: BIC
    assert initial_state._best(bics, fits, [48.2, 45.2]) == 0
    # a validation tie (VAL_TIE) goes to BIC, then to fewer parameters
    assert initial_state._best(bics, fits, [48.2, 48.2 - initial_state.VAL_TIE / 2]) == 1
    # a candidate without a fit has no say; one without a validation fit neither, when
    # another has one
    assert initial_state._best([None, -5.0], fits, [None, 10.0]) == 1
    assert initial_state._best([-9.0, -5.0], fits, [None, 10.0]) == 1


def test_the_decision_names_every_candidates_validation_fit():
    cands = [SimpleNamespace(label="a", ic=False), SimpleNamespace(label="b", ic=True)]
    d = initial_state._decision("auto", cands, [-10.0, -20.0], 0, vals=[50.0, 40.0])
    assert "a: BIC -10.0, validation fit 50.0 %" in d.note
    assert "b -20.0, validation fit 40.0 %" in d.note
    doc = d.to_dict()
    assert [c["validation_fit_percent"] for c in doc["candidates"]] == [50.0, 40.0]
    plain = initial_state._decision("auto", cands, [-10.0, -20.0], 1).to_dict()
    assert all("validation_fit_percent" not in c for c in plain["candidates"])


def _row(n, m, val, oe=None, bic=-100.0):
    r = {"n": n, "m": m, "validation_fit_percent": val, "bic": bic, "stable": True,
         "converged": True, "note": ""}  # fmt: skip
    if oe is not None:
        r["oe_validation_fit_percent"] = oe
    return r


def test_a_structure_counts_with_the_better_of_srivcs_and_oes_validation_fit():
    rows = [_row(1, 1, 48.9, 48.9), _row(2, 2, 48.1, 53.9), _row(3, 1, 40.0)]
    best, rule, _ = search._choose(rows, rows)
    assert (best["n"], best["m"]) == (2, 2) and rule == search.ORDER_RULE_VALIDATED
    assert search._validation(_row(1, 1, 50.0, None)) == 50.0
    assert search._validation({**_row(1, 1, 50.0), "oe_validation_fit_percent": None}) == 50.0


def test_oe_refines_only_the_best_few_within_the_margin(monkeypatch):
    seen = []

    def fake_oe(grid, st, a, b, **kw):
        seen.append((st, kw["alpha_free"], kw["max_nfev"]))
        return SimpleNamespace(st=st)

    import fid.search.rescue as rescue

    monkeypatch.setattr(rescue, "oe_fit", fake_oe)
    vals = [48.9, 48.7, 48.1, 47.9, 45.0]
    rows = [_row(k, 1, v) for k, v in enumerate(vals, start=1)]
    est = {(r["n"], 1): SimpleNamespace(structure=r["n"], a=0, b_all=0, x0=None, u0s=(0.0,), y0=0)
           for r in rows}  # fmt: skip
    score = lambda fit: SimpleNamespace(validation_fit_percent=10.0 * fit.st)  # noqa: E731
    search._oe_decides_close(rows, est, None, ic=False, levels=(False, False), alpha="auto",
                             score=score)  # fmt: skip
    refined = [r["n"] for r in rows if "oe_validation_fit_percent" in r]
    assert refined == [1, 2, 3]  # OE_CLOSE_MAX of the 4 within OE_CLOSE (1.5 points)
    assert all(not free and nfev == search.OE_CLOSE_NFEV for _, free, nfev in seen)
    assert [rows[i]["oe_validation_fit_percent"] for i in range(3)] == [10.0, 20.0, 30.0]
    assert rows[1]["note"] == "oe from it validates at 20.0 %" and rows[3]["note"] == ""
    # one structure alone in the margin: nothing to decide
    lone = [_row(1, 1, 50.0), _row(2, 1, 40.0)]
    seen.clear()
    search._oe_decides_close(lone, {(1, 1): est[(1, 1)], (2, 1): est[(2, 1)]}, None, ic=False,
                             levels=(False, False), alpha=0.5, score=score)  # fmt: skip
    assert not seen and all("oe_validation_fit_percent" not in r for r in lone)


@pytest.mark.parametrize("where", ["oe", "score"])
def test_a_failed_oe_or_validation_leaves_srivcs_figure(monkeypatch, where):
    """oe raising (it ends stable or raises) or its validation simulation failing: the row
    keeps srivc's figure and says oe failed."""
    import fid.search.rescue as rescue
    from fid.errors import IdentifiabilityError

    def fake_oe(*a, **kw):
        if where == "oe":
            raise IdentifiabilityError("singular")
        return SimpleNamespace()

    def score(fit):
        raise IdentifiabilityError("validation simulation failed")

    monkeypatch.setattr(rescue, "oe_fit", fake_oe)
    rows = [_row(1, 1, 48.9), _row(2, 2, 48.1)]
    lv = dict(x0=None, u0s=(0.0,), y0=0)
    est = {(1, 1): SimpleNamespace(structure=1, a=0, b_all=0, **lv),
           (2, 2): SimpleNamespace(structure=2, a=0, b_all=0, **lv)}  # fmt: skip
    search._oe_decides_close(rows, est, None, ic=False, levels=(False, False), alpha="auto",
                             score=score)  # fmt: skip
    assert [r["oe_validation_fit_percent"] for r in rows] == [None, None]
    assert all(r["note"] == "oe from it failed" for r in rows)
    assert [search._validation(r) for r in rows] == [48.9, 48.1]
