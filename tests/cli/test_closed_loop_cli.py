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


@pytest.mark.parametrize(
    "loop", [pytest.param(True, marks=pytest.mark.closed_loop, id="closed"),
             pytest.param(False, id="open")],
)  # fmt: skip
def test_the_residual_test_says_closed_loop_on_a_closed_loop_log_only(fid, tmp_path, loop):
    # the same plant and noise, the loop closed by a PI controller or open (u = r): the advice
    # names feedback on the first (at lag 0: a PI loop, white noise), never on the second
    write(case(6000, seed=2, noise="white", loop=loop), tmp_path / "log.csv")
    r = fid("fit", tmp_path / "log.csv", "-o", tmp_path / "run", "--method", "srivc,oe", *FIXED)
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "run" / "fit.json").read_text())
    for m in ("srivc", "oe"):
        t = doc["estimates"][m]["residual_test"]
        assert t["feedback"] is loop and ("looks closed-loop" in t["summary"]) is loop
        if loop:
            assert t["feedback_lag"] == 0 and "higher n/m" not in t["summary"]


@pytest.mark.closed_loop
def test_fit_with_the_reference_and_a_noise_model(fid, tmp_path):
    # --r r --noise auto on a coloured closed-loop log: the instruments from r, an AR(1)
    # noise model, innovations white, and the advice that knows r was given
    write(case(6000, seed=4, noise="coloured", loop=True), tmp_path / "cl.csv")
    r = fid("fit", tmp_path / "cl.csv", "-o", tmp_path / "run", "--method", "srivc,oe",
            "--r", "r", "--noise", "auto", *FIXED)  # fmt: skip
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "run" / "fit.json").read_text())
    assert doc["input"]["columns"] == {"t": "t", "u": "u", "y": "y", "r": "r"}
    for m in ("srivc", "oe"):
        e = doc["estimates"][m]
        assert e["covariance"] == "noise model AR(1)" and e["noise"]["model"] == "AR(1)"
        assert e["noise"]["ar"][0] == 1.0 and e["noise"]["chosen"] == "bic"
        t = e["residual_test"]
        assert t["noise"] == "AR(1)" and t["reference"] is True and t["white"] is True
        assert t["summary"].startswith("innovations (AR(1) noise model) white")
    assert any("instruments from r" in n for n in doc["estimates"]["srivc"]["notes"])


@pytest.mark.closed_loop
def test_the_reference_from_an_mcap_log(fid, tmp_path):
    from tests.io.mcap_files import json_log

    c = case(3000, seed=5, noise="white", loop=True)
    t = (1e9 * c.t).astype(np.int64)
    topics = {k: (t, [{"data": float(v)} for v in x]) for k, x in
              (("/cmd", c.u), ("/pos", c.y), ("/setpoint", c.r))}  # fmt: skip
    log = json_log(tmp_path / "cl.mcap", topics)
    r = fid("fit", log, "-o", tmp_path / "run", "--u", "/cmd", "--y", "/pos", "--r",
            "/setpoint", "--method", "srivc", *FIXED)  # fmt: skip
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "run" / "fit.json").read_text())
    sel = doc["input"]["selection"]
    assert sel["u"]["topic"] == "/cmd" and sel["r"]["topic"] == "/setpoint"
    assert "inputs" not in sel  # one input: the reference is not one of them
    assert doc["input"]["columns"]["r"] == "/setpoint:data"


# exit codes: 3 a setting that cannot be, 4 data that are not what was asked for
BAD = [
    (("--r", "nope"), 4, ("'nope'", "found: t, r, u, y")),
    (("--noise", "pink"), 3, ("noise must be white, auto, arma:P,Q",)),
    (("--noise", "auto", "--method", "ls"), 3, ("noise is a setting of srivc and oe, none",)),
    (("--r", "r", "--method", "ls,rls"), 3, ("r is a setting of srivc and oe, none of",)),
]


@pytest.mark.parametrize(("args", "code", "needles"), BAD)
def test_bad_reference_and_noise_settings_are_one_line_errors(fid, tmp_path, args, code, needles):
    write(case(1000, seed=0, noise="white", loop=False), tmp_path / "ol.csv")
    fixed = [a for a in FIXED if a != "--quiet"]
    r = fid("fit", tmp_path / "ol.csv", "-o", tmp_path / "run", *fixed, *args)
    r.assert_clean_error(code, *needles)


def test_load_sets_the_reference_apart_from_several_inputs(tmp_path):
    import fid

    rng = np.random.default_rng(0)
    cols = rng.standard_normal((50, 4))
    t = 0.1 * np.arange(50)
    np.savetxt(tmp_path / "log.csv", np.column_stack([t, cols]), delimiter=",",
               header="t,a,b,set,y", comments="")  # fmt: skip
    s = fid.load(tmp_path / "log.csv", u_col="a,b", y_col="y", r="set")
    assert s.n_inputs == 2 and s.input_names == ("a", "b")
    assert np.array_equal(s.reference, cols[:, 2]) and s.names["r"] == "set"
    assert np.array_equal(s.inputs[1], cols[:, 1]) and np.array_equal(s.y, cols[:, 3])
    plain = fid.load(tmp_path / "log.csv", u_col="a,b", y_col="y")
    assert plain.reference is None and "r" not in plain.names
