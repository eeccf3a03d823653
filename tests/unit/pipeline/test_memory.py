"""What a run keeps: the filtered columns go once no method left reads them, and the rls
trajectory in the record holds what the reports read (issue 14's memory target)."""

from __future__ import annotations

import numpy as np
import pytest

from fid.estimate import recursive_ls
from fid.pipeline import fit_run, simulate_run
from fid.pipeline.estimators import _reads_filtered
from fid.prefilter import make_grid, prefilter
from fid.spec import build_spec
from fid.types import FilterSpec, ModelStructure, Signals, Source

DONE = {"ls": object(), "srivc": object()}  # only the keys are read


@pytest.mark.parametrize(
    ("rest", "done", "reads"),
    [
        ((), {}, False),
        (("rls",), DONE, True),  # rls filters v̂ with the prefilter's kernels
        (("srivc",), {}, True),  # it would fit its start, ls, first
        (("srivc", "oe"), {"ls": DONE["ls"]}, False),
        (("oe",), {}, True),  # oe ← srivc ← ls
        # srivc done, ls not: oe may still start again from ls (when srivc's start leads
        # nowhere stable), which reads them
        (("oe",), {"srivc": DONE["srivc"]}, True),
        (("oe",), DONE, False),
    ],
)
def test_which_methods_still_read_the_filtered_columns(rest, done, reads):
    assert _reads_filtered(rest, done) is reads


def _signals(N=3000):
    c = simulate_run(
        num=[1, 2], den=[1, 5, 10], alpha=0.6, duration=(N - 1) * 0.01, noise_std=0.01, seed=1
    ).columns
    return Signals(
        c["t"], c["u"], c["y"], {"t": "t", "u": "u", "y": "y"}, Source("m", "", "csv"), 0.01
    )


def test_the_run_record_keeps_the_rls_trajectory_the_reports_read():
    sig = _signals()
    rec = fit_run(sig, build_spec(None, alpha=0.6, n=2, m=2, methods="ls,rls", prefilter="svf:4,4"))
    kept = rec.results["rls"].recursive
    st = ModelStructure(0.6, 2, 2)
    full = recursive_ls(
        prefilter(make_grid(sig, "zoh"), st, FilterSpec("svf", coefficients=(4.0, 4.0)))
    )
    assert kept.trajectory is None and kept.p_diag is None and kept.noise_cols is None
    np.testing.assert_array_equal(kept.trajectory_ab, full.trajectory_ab)
    np.testing.assert_array_equal(kept.trajectory_c, full.trajectory_c)
    np.testing.assert_array_equal(kept.v_hat, full.v_hat)
    np.testing.assert_array_equal(kept.final.theta, full.final.theta)
    assert kept.trajectory_c.base is None  # its own array, not a view of the dropped θ̂(t_k)
    assert full.for_report().trajectory_c.base is None
