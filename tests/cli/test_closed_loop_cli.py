"""fid fit on closed-loop logs (issue 22): the residual test names feedback, not the order.

The logs come from the exact generator (tests/reference/closed_loop.py): a PI controller on
the measured output of G(s) = 2/(s^1.2 + 1.5 s^0.6 + 1), white noise at 25 dB. Open-loop logs
never get the advice: tests/conftest.py fails any test of the suite where it fires unmarked.
"""

import json

import numpy as np
import pytest

from tests.reference.closed_loop import case

FIXED = ("--alpha", "0.6", "--n", "2", "--m", "1", "--quiet", "--validate", "0.3")


def write(c, path):
    np.savetxt(path, np.column_stack([c.t, c.r, c.u, c.y]), delimiter=",",
               header="t,r,u,y", comments="", fmt="%.17g")  # fmt: skip


@pytest.mark.closed_loop
def test_the_residual_test_says_closed_loop_on_a_closed_loop_log(fid, tmp_path):
    write(case(6000, seed=2, noise="white", loop=True), tmp_path / "cl.csv")
    r = fid("fit", tmp_path / "cl.csv", "-o", tmp_path / "run", "--method", "srivc,oe", *FIXED)
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "run" / "fit.json").read_text())
    for m in ("srivc", "oe"):
        t = doc["estimates"][m]["residual_test"]
        assert t["feedback"] is True and t["feedback_lag"] == 0  # a PI loop, white noise
        assert "looks closed-loop" in t["summary"] and "higher n/m" not in t["summary"]


def test_an_open_loop_log_of_the_same_plant_gets_no_such_advice(fid, tmp_path):
    write(case(6000, seed=2, noise="white", loop=False), tmp_path / "ol.csv")
    r = fid("fit", tmp_path / "ol.csv", "-o", tmp_path / "run", "--method", "srivc,oe", *FIXED)
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "run" / "fit.json").read_text())
    for m in ("srivc", "oe"):
        t = doc["estimates"][m]["residual_test"]
        assert t["feedback"] is False and "closed-loop" not in t["summary"]
