"""The run's rest levels reach what uses its model: ``fid predict`` takes every input less its
level (given or estimated) and ``fid export`` (one input) writes the estimate's in
``operating_point``. Predict once used the first input's level only, export none (u0 = y0 =
0 "for now")."""

import json

import numpy as np
import pandas as pd
import pytest

from tests.reference.logs import TWO_INPUT_ALPHA, _two_input_response

LEVELS = (3.0, 5.0)  # the inputs' rest levels
Y0 = 10.0


@pytest.fixture(scope="module")
def two_levels(tmp_path_factory):
    """A noise-free two-input log at rest at (3, 5; 10), fitted with its levels given."""
    from tests.conftest import run_in_process

    d = tmp_path_factory.mktemp("levels")
    dt, N = 0.01, 3001
    t = dt * np.arange(N)
    rng = np.random.default_rng(3)
    e1 = np.repeat(rng.choice([-1.0, 1.0], N // 40 + 1), 40)[:N]
    e2 = np.sin(0.9 * t) + 0.6 * np.sin(2.7 * t + 0.4) + 0.3 * np.sin(6.1 * t)
    y = Y0 + _two_input_response(e1, e2, dt, ("zoh", "foh"), (0.0, 0.0))
    log = d / "log.csv"
    pd.DataFrame({"t": t, "u1": LEVELS[0] + e1, "u2": LEVELS[1] + e2, "y": y}).to_csv(
        log, index=False
    )
    run = d / "run"
    r = run_in_process("fit", log, "-o", run, "--alpha", str(TWO_INPUT_ALPHA), "--n", "2",
                       "--m", "2,1", "--u-col", "u1,u2", "--intersample", "zoh,foh",
                       "--u0", "3,5", "--y0", str(Y0), "--method", "srivc", "--quiet")  # fmt: skip
    assert r.rc == 0, r.err
    return d, log, run, json.loads((run / "fit.json").read_text())


def test_predict_takes_every_input_less_its_rest_level(fid, two_levels, tmp_path):
    _, log, run, doc = two_levels
    assert [v["value"] for v in doc["operating_point"]["u0_inputs"]] == list(LEVELS)
    fit = doc["estimates"]["srivc"]["fit_percent"]
    assert fit > 99.99  # noise-free, the exact model class
    out = tmp_path / "pred.csv"
    r = fid("predict", run, log, "-o", out, "--u-col", "u1,u2")
    assert r.rc == 0, r.err
    p = pd.read_csv(out)
    # predict's fit % is fit's, by the same function (the second input's level 5 was lost:
    # −143 %)
    y = p["y"].to_numpy()
    got = 100 * (1 - np.linalg.norm(p["residual"]) / np.linalg.norm(y - y.mean()))
    assert got == pytest.approx(fit, abs=1e-9)


def test_export_writes_an_estimated_level(fid, tmp_path):
    """One input, y0 estimated: the estimate's own level (not 0)."""
    log = tmp_path / "log.csv"
    r = fid("simulate", "-o", log, "--num", "1,2", "--den", "1,5,10", "--alpha", "0.6",
            "--duration", "20", "--noise-std", "0.001", "--seed", "1")  # fmt: skip
    assert r.rc == 0, r.err
    df = pd.read_csv(log)
    df["y"] += 7.5
    df.to_csv(log, index=False)
    run = tmp_path / "run"
    r = fid("fit", log, "-o", run, "--alpha", "0.6", "--n", "2", "--m", "2", "--y0", "estimate",
            "--u0", "0", "--method", "srivc", "--quiet")  # fmt: skip
    assert r.rc == 0, r.err
    y0 = json.loads((run / "fit.json").read_text())["estimates"]["srivc"]["y0"]
    assert y0 == pytest.approx(7.5, abs=0.01)
    out = tmp_path / "model.json"
    assert fid("export", run, "-o", out).rc == 0
    op = json.loads(out.read_text())["operating_point"]
    assert op["u0"] == 0.0 and op["y0"] == y0
