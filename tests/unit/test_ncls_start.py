"""nc-ls started from the run's ls fit is the nc-ls that fits ls itself, bit for bit."""

import numpy as np

import fid
from fid.estimate import least_squares, noise_compensated_ls
from fid.pipeline.plan import plan_run
from fid.prefilter import prefilter_grid
from fid.types import ModelStructure
from tests.conftest import ROOT


def test_a_start_from_ls_changes_nothing_and_a_foreign_one_is_ignored(monkeypatch):
    s = fid.load(ROOT / "sample_data" / "paper_example.csv")
    plan = plan_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="ls,nc-ls"))
    st = ModelStructure(alpha=0.6, n=2, m=2)
    f = prefilter_grid(plan.estimation_grid, st, "auto", ic=True).filtered
    import fid.estimate._batch as batch

    solves = []
    real = batch.solve_ls
    monkeypatch.setattr(batch, "solve_ls", lambda *a: solves.append(a[2]) or real(*a))
    alone = noise_compensated_ls(f)
    assert len(solves) == 2  # its own start and the final solve
    ls = least_squares(f)
    solves.clear()
    started = noise_compensated_ls(f, start=ls)
    assert len(solves) == 1  # the start is used: only the final solve
    np.testing.assert_array_equal(started.theta, alone.theta)
    np.testing.assert_array_equal(started.cov, alone.cov)
    assert started.n_iter == alone.n_iter
    # ls with x(0) solved another regression: not a start
    foreign = least_squares(f, ic=True)
    solves.clear()
    other = noise_compensated_ls(f, start=foreign)
    assert len(solves) == 2  # ignored: nc-ls solves its own start
    np.testing.assert_array_equal(other.theta, alone.theta)
    # and in a run, the nc-ls row (ls ran first) equals nc-ls run alone
    both = fid.pipeline.fit_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="ls,nc-ls"))
    only = fid.pipeline.fit_run(s, fid.build_spec(alpha=0.6, n=2, m=2, methods="nc-ls"))
    np.testing.assert_array_equal(
        both.results["nc-ls"].estimate.theta, only.results["nc-ls"].estimate.theta
    )
