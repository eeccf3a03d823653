"""The scorer's memo: a model scored twice is simulated once, and only the same model hits."""

from dataclasses import replace

import numpy as np

import fid
from fid.pipeline.plan import plan_run
from fid.pipeline.score import Scorer
from tests.conftest import ROOT


def _plan():
    s = fid.load(ROOT / "sample_data" / "paper_example.csv")
    return plan_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="ls"))


def _ls(plan):
    from fid.estimate import least_squares
    from fid.prefilter import prefilter_grid
    from fid.types import ModelStructure

    st = ModelStructure(alpha=0.6, n=2, m=2)
    pre = prefilter_grid(plan.estimation_grid, st, "auto", ic=True)
    return least_squares(pre.filtered), least_squares(pre.filtered, ic=True)


def test_the_same_model_is_simulated_once_and_other_models_are_not_confused(monkeypatch):
    plan = _plan()
    without, with_x0 = _ls(plan)
    scorer = Scorer(plan)
    calls = []
    real = scorer._score
    monkeypatch.setattr(scorer, "_score", lambda e: calls.append(e) or real(e))
    a = scorer(without)
    # the pipeline fills in the known levels: the same model, so the same score
    same = plan.operating_point.complete(without)
    assert scorer(same) is a and len(calls) == 1
    b = scorer(with_x0)  # x(0) differs: scored
    assert b is not a and len(calls) == 2
    assert not np.array_equal(a.y_hat, b.y_hat)
    # a numerator that differs in its last bit is another model
    g = without.model
    nudged = replace(without, model=type(g)(np.nextafter(g.num, np.inf), g.den, g.alpha))
    scorer(nudged)
    assert len(calls) == 3
    # the memo keeps the last two: `without` has gone, `with_x0` has not
    scorer(with_x0)
    assert len(calls) == 3
    scorer(without)
    assert len(calls) == 4
    # a fresh scorer's first score is the memo's, bit for bit
    np.testing.assert_array_equal(Scorer(plan)(without).y_hat, a.y_hat)


def test_a_rebound_scorer_shares_the_memo_only_for_the_same_data():
    plan = _plan()
    without, _ = _ls(plan)
    scorer = Scorer(plan)
    first = scorer(without)
    assert scorer.rebound(replace(plan, ic=True))(without) is first  # only ic changed
    other = replace(plan, grid=replace(plan.grid))  # other data: a copy is not the same grid
    assert scorer.rebound(other)(without) is not first


def test_the_ic_decisions_ls_fit_is_the_ls_rows(monkeypatch):
    # --ic auto with ls alone fits ls for every candidate start (with and without x(0), the
    # levels at zero or estimated) on one prefiltering; the ls row returns the kept one (no
    # further fit), and its score is the decision's (no further simulation)
    import fid.estimate
    import fid.pipeline.score
    from fid.pipeline import fit_run

    fits, sims = [], []
    real_ls, real_score = fid.estimate.least_squares, fid.pipeline.score.Scorer._score
    monkeypatch.setattr(
        fid.estimate, "least_squares", lambda *a, **k: fits.append(k) or real_ls(*a, **k)
    )
    monkeypatch.setattr(
        fid.pipeline.score.Scorer, "_score", lambda self, e: sims.append(e) or real_score(self, e)
    )
    s = fid.load(ROOT / "sample_data" / "paper_example.csv")
    rec = fit_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="ls"))
    assert rec.initial_state.estimated is False
    k = len(rec.initial_state.candidates)
    assert k == 5 and len(fits) == k and len(sims) == k
    off = fit_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="ls", ic="off"))
    np.testing.assert_array_equal(
        rec.results["ls"].estimate.theta, off.results["ls"].estimate.theta
    )
    np.testing.assert_array_equal(rec.results["ls"].y_hat, off.results["ls"].y_hat)
