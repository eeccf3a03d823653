"""``fid fit --y0 estimate`` on a two-input log with dead times, and ``fid predict`` of the run.

The log is the exact noise-free simulation of tests/reference/test_multi_input_y0.py (y0 = 21.5,
u0 = 0.4 given): fit.json must carry y0 = 21.5 with its standard error and every input's known
u0, and predict must reproduce the log's y (≤ 1e-6 relative, oe's exact fixed point; a level
dropped in predict leaves an error of 21.5). ``--u0 estimate`` fits both inputs' levels where the
data tell them apart, and says in one line where they do not.
"""

import json

import numpy as np
import pandas as pd

import fid as fidlib
from tests.reference.logs import two_input_log
from tests.reference.test_multi_input_y0 import TAUS, Y0

STRUCT = ("--alpha", "0.7", "--n", "2", "--m", "2,1", "--intersample", "zoh,foh")
COLS = ("--u-col", "u1,u2", "--y-col", "y")


def _log(tmp_path, u0_2=0.0):
    """The exact two-input log at rest at (0.4, u0_2, Y0) as a CSV file, and its y."""
    s = two_input_log(TAUS, u0=0.4, y0=Y0, u0_2=u0_2)
    log = tmp_path / "log.csv"
    pd.DataFrame({"t": s.t, "u1": s.u, "u2": s.inputs[1], "y": s.y}).to_csv(log, index=False)
    return log, np.asarray(s.y)


def _fit_levels(fid, tmp_path, methods):
    """``fid fit --u0 estimate --y0 estimate`` of the log at rest at (0.4, −1.3, Y0) with its
    dead times: the log, its y and the run."""
    log, y = _log(tmp_path, u0_2=-1.3)
    run = tmp_path / "run"
    r = fid("fit", log, "-o", run, *STRUCT, *COLS, "--delay", ",".join(map(str, TAUS)),
            "--u0", "estimate", "--y0", "estimate", "--method", methods, "--quiet")  # fmt: skip
    assert r.rc == 0, r.err
    return log, y, run


def test_fit_and_predict_two_inputs_with_y0_estimated(fid, tmp_path):
    log, y = _log(tmp_path)
    run = tmp_path / "run"
    r = fid("fit", log, "-o", run, *STRUCT, *COLS, "--delay", ",".join(map(str, TAUS)),
            "--u0", "0.4,0", "--y0", "estimate", "--method", "srivc,oe", "--quiet")  # fmt: skip
    assert r.rc == 0, r.err
    doc = json.loads((run / "fit.json").read_text())
    assert doc["operating_point"]["y0"]["mode"] == "estimate"
    assert [d["u0"] for d in doc["model"]["inputs"]] == [0.4, 0.0]
    for m in ("srivc", "oe"):
        est = doc["estimates"][m]
        assert abs(est["y0"] - Y0) <= 1e-6, m
        assert est["std_y0"] is not None and np.isfinite(est["std_y0"]), m
    r = fid("predict", run, log, "-o", tmp_path / "p.csv", *COLS)
    assert r.rc == 0, r.err
    p = pd.read_csv(tmp_path / "p.csv")
    assert np.max(np.abs(p["y_hat"].to_numpy() - y)) < 1e-6 * np.max(np.abs(y))


def test_fit_predict_report_with_both_levels_estimated(fid, tmp_path):
    # --u0 estimate on a two-input log at rest at (0.4, −1.3, 21.5): fit.json carries each
    # input's estimated level with its standard error, predict uses both (≤ 1e-6 relative:
    # oe's exact fixed point; a dropped level leaves an error of |b·u0|, order 1) and the
    # report has a column for the second input's level
    log, y, run = _fit_levels(fid, tmp_path, "srivc,oe")
    doc = json.loads((run / "fit.json").read_text())
    assert [d["mode"] for d in doc["operating_point"]["u0_inputs"]] == ["estimate"] * 2
    assert [d["value"] for d in doc["operating_point"]["u0_inputs"]] == [None, None]
    for m in ("srivc", "oe"):
        ins = doc["estimates"][m]["inputs"]
        np.testing.assert_allclose([i["u0"] for i in ins], [0.4, -1.3], rtol=0, atol=1e-9)
        assert all(np.isfinite(i["std_u0"]) for i in ins), m
    np.testing.assert_allclose([d["u0"] for d in doc["model"]["inputs"]], [0.4, -1.3], atol=1e-9)
    r = fid("predict", run, log, "-o", tmp_path / "p.csv", *COLS)
    assert r.rc == 0, r.err
    p = pd.read_csv(tmp_path / "p.csv")
    assert np.max(np.abs(p["y_hat"].to_numpy() - y)) < 1e-6 * np.max(np.abs(y))
    r = fid("report", run)
    assert r.rc == 0, r.err
    page = (run / "report.html").read_text()
    assert "u0_u2" in page  # the second input's level has its column in the estimates table
    assert "rest levels u0 = (0.4, -1.3)" in page


def test_export_of_two_inputs(fid, tmp_path):
    # fid export of a two-input run: every input's N_i/D with its dead time, rest level and
    # its own rational approximation, each within its stated error of fid's exact N_i/D(jω)
    # (checked at 30 points of the band); the MATLAB script builds G1, G2, H1, H2 with delays
    _, _, run = _fit_levels(fid, tmp_path, "srivc")
    out, mfile = tmp_path / "model.json", tmp_path / "model.m"
    r = fid("export", run, "-o", out, "--band", "0.01,100", "--matlab", mfile)
    assert r.rc == 0, r.err
    doc = json.loads(out.read_text())
    ins = doc["model"]["inputs"]
    assert [i["name"] for i in ins] == ["u1", "u2"]
    assert [i["intersample"] for i in ins] == ["zoh", "foh"]
    np.testing.assert_allclose([i["delay"] for i in ins], TAUS, atol=1e-12)
    np.testing.assert_allclose([i["u0"] for i in ins], [0.4, -1.3], atol=1e-9)
    np.testing.assert_allclose(doc["operating_point"]["u0_inputs"], [0.4, -1.3], atol=1e-9)
    assert ins[0]["rational"] == doc["rational"]  # the first input's, as for one input
    w = np.logspace(-2, 2, 30)
    loaded = fidlib.load_run(run)
    models = loaded.estimate().models
    for k, (i, true_num) in enumerate(zip(ins, ([1.0, 2.0], [0.5]), strict=True)):
        np.testing.assert_allclose(i["num"], true_num, atol=1e-9)
        H = loaded.rational((0.01, 100), 6, input=k)  # what the document holds, input k's
        assert i["rational"] == H.to_dict()
        db = np.abs(20 * np.log10(np.abs(H(1j * w)) / np.abs(models[k](1j * w))))
        assert np.max(db) <= i["rational"]["max_magnitude_error_db"] * 1.001 + 1e-9
    text = mfile.read_text()
    for k, tau in ((1, TAUS[0]), (2, TAUS[1])):
        assert f"G{k} = fotf(" in text and f"{tau!r});" in text
        assert f"H{k} = zpk(" in text and f"'InputDelay', {tau!r});" in text


def test_levels_not_determined_apart_is_one_line(fid, tmp_path):
    # m = 1 for both inputs and no dead time: only b1·u0_1 + b2·u0_2 is determined
    log, _ = _log(tmp_path)
    out = tmp_path / "x"
    r = fid("fit", log, "-o", out, "--alpha", "0.7", "--n", "2", "--m", "1", *COLS,
            "--u0", "estimate", "--method", "srivc")  # fmt: skip
    r.assert_clean_error(6, "the rest levels of inputs 'u1', 'u2' are not determined apart")
    assert not out.exists()
