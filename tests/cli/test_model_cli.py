"""Using a fitted model: fit.json's frequency response, fid.load_run, fid predict, fid export.

In-process (``cli.main``). The fitted run is the sample data (Wei et al. 2015, section 4) by
srivc and oe, validated on a second log of the same plant (another seed and input).
"""

import json

import numpy as np
import pandas as pd
import pytest

import fid
from fid import cli
from tests.conftest import ROOT

SAMPLE = ROOT / "sample_data"
STRUCT = ["--alpha", "0.6", "--n", "2", "--m", "2"]
PLANT = ["--num", "1,2", "--den", "1,5,10", "--alpha", "0.6"]


def run_cli(capsys, *args):
    rc = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def clean_error(capsys, code, *args, needle=""):
    rc, _, err = run_cli(capsys, *args)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == code, err
    assert len(lines) == 1 and lines[0].startswith("fid: error: "), err
    assert needle in lines[0], lines[0]


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("model")
    second = d / "second.parquet"
    assert (
        cli.main(
            ["simulate", "-o", str(second), *PLANT, "--input", "prbs", "--duration", "40"]
            + ["--noise-std", "0.01", "--seed", "7"]
        )
        == 0
    )
    run = d / "run"
    rc = cli.main(
        ["fit", str(SAMPLE / "paper_example.parquet"), "-o", str(run), *STRUCT, "-q"]
        + ["--method", "srivc,oe", "--validate-data", str(second)]
    )
    assert rc == 0
    return d, run, second


def test_fit_json_frequency_response_layout(work):
    _, run, _ = work
    doc = json.loads((run / "fit.json").read_text())
    fr = doc["frequency_response"]
    K = len(fr["omega"])
    assert K > 50 and np.all(np.diff(fr["omega"]) > 0)
    for m in ("srivc", "oe"):
        r = fr["methods"][m]
        for key in ("magnitude_db", "phase_deg"):
            for suffix in ("", "_lo", "_hi"):
                assert len(r[key + suffix]) == K
            assert np.all(np.array(r[key + "_lo"]) <= np.array(r[key + "_hi"]))
    d = fr["data"]
    assert {"omega", "magnitude_db", "phase_deg", "coherence"} <= set(d)
    assert len(fr["truth"]["magnitude_db"]) == K
    est = doc["estimates"]["srivc"]
    assert np.array(est["cov_ab"]).shape == (4, 4)
    assert np.array(est["cov"]).shape == (len(est["theta_names"]),) * 2


def test_truth_inside_the_srivc_band_over_the_excited_band(work):
    _, run, _ = work
    fr = json.loads((run / "fit.json").read_text())["frequency_response"]
    w = np.array(fr["omega"])
    lo, hi = fr["band"]
    inb = (w >= lo) & (w <= hi)
    r, t = fr["methods"]["srivc"], fr["truth"]
    inside = np.ones(w.size, bool)
    for key in ("magnitude_db", "phase_deg"):
        v = np.array(t[key])
        inside &= (np.array(r[key + "_lo"]) <= v) & (v <= np.array(r[key + "_hi"]))
    # issue 11: ≥ 90 % of the grid points (measured: 100 % of 72 points, both at once)
    assert inside[inb].mean() >= 0.9


def test_load_run_gives_the_model_its_band_and_simulation(work):
    _, run, second = work
    r = fid.load_run(run)
    doc = r.record.to_json()
    assert r.selected == doc["selected"] and set(r.estimates) == {"srivc", "oe"}
    np.testing.assert_array_equal(r.model.den, doc["model"]["den"])
    w = np.array(doc["frequency_response"]["omega"])
    for m in ("srivc", "oe"):
        f = r.frequency_response(w, method=m)
        saved = doc["frequency_response"]["methods"][m]
        # the reloaded covariance gives the band of the run (JSON round-trips floats exactly)
        np.testing.assert_allclose(f.bounds()["magnitude_db_hi"], saved["magnitude_db_hi"], 1e-12)
        np.testing.assert_allclose(f.bounds()["phase_deg_lo"], saved["phase_deg_lo"], 1e-12)
    sig = fid.load(second)
    y = r.simulate(np.asarray(sig.u), sig.dt)
    assert y.shape == (sig.n_samples,)
    assert 100 * (1 - np.linalg.norm(sig.y - y) / np.linalg.norm(sig.y - sig.y.mean())) > 80


def test_predict_equals_validate_data_and_simulate(work, capsys):
    d, run, second = work
    out = d / "pred.csv"
    rc, _, err = run_cli(capsys, "predict", run, second, "-o", out)
    assert rc == 0, err
    doc = json.loads((run / "fit.json").read_text())
    p = pd.read_csv(out)
    assert list(p.columns) == ["t", "u", "y_hat", "y", "residual"]
    fp = 100 * (1 - np.linalg.norm(p.y - p.y_hat) / np.linalg.norm(p.y - p.y.mean()))
    # the same code as --validate-data: the same fit % (CSV round-trips floats exactly)
    assert fp == pytest.approx(doc["metrics"]["validation_fit_percent"], abs=1e-9)
    assert f"fit {doc['metrics']['validation_fit_percent']:.2f} %" in err
    # ŷ is fid simulate's y_clean for the same model and input
    inp = d / "input.csv"
    pd.DataFrame({"t": p.t, "u": p.u}).to_csv(inp, index=False)
    sim = d / "sim.csv"
    m = doc["model"]
    num, den = ",".join(map(repr, m["num"])), ",".join(map(repr, m["den"]))
    rc, _, err = run_cli(
        capsys, "simulate", "-o", sim, "--num", num, "--den", den, "--alpha", m["alpha"],
        "--input", inp,
    )  # fmt: skip
    assert rc == 0, err
    np.testing.assert_allclose(pd.read_csv(sim).y_clean, p.y_hat, rtol=0, atol=1e-10)


def test_predict_ic_recovers_the_initial_state(tmp_path, work, capsys):
    _, run, _ = work
    log = tmp_path / "x0.parquet"
    model = fid.load_run(run).model
    num, den = (",".join(repr(float(v)) for v in c) for c in (model.num, model.den))
    rc, _, _ = run_cli(
        capsys, "simulate", "-o", log, "--num", num, "--den", den, "--alpha", "0.6",
        "--x0", "0.3,-0.2", "--duration", "20", "--input", "multisine", "--seed", "2",
    )  # fmt: skip
    assert rc == 0
    rc, _, err = run_cli(capsys, "predict", run, log, "-o", tmp_path / "p.parquet", "--ic")
    assert rc == 0, err
    p = pd.read_parquet(tmp_path / "p.parquet")
    # noise-free log of the same model: x(0) exact to the simulator's round-off
    np.testing.assert_allclose(p.y_hat, p.y, atol=1e-9)
    assert "x(0) = [0.3, -0.2]" in err
    rc, _, err = run_cli(capsys, "predict", run, log, "-o", tmp_path / "r.parquet")
    assert rc == 0 and np.max(np.abs(pd.read_parquet(tmp_path / "r.parquet").residual)) > 0.01


def test_predict_from_mcap_to_mcap_and_without_y(tmp_path, work, capsys):
    _, run, _ = work
    out = tmp_path / "p.mcap"
    rc, _, err = run_cli(
        capsys, "predict", run, SAMPLE / "paper_example.mcap", "--u", "/u", "--y", "/y",
        "-o", out, "--method", "oe",
    )  # fmt: skip
    assert rc == 0, err
    back = fid.load(out, u="/u", y="/y_hat")
    ref = fid.load(SAMPLE / "paper_example.mcap", u="/u", y="/y")
    np.testing.assert_array_equal(back.u, ref.u)
    table = tmp_path / "u_only.csv"
    pd.DataFrame({"t": ref.t, "u": ref.u}).to_csv(table, index=False)
    rc, _, err = run_cli(capsys, "predict", run, table, "-o", tmp_path / "u.csv")
    assert rc == 0, err
    assert list(pd.read_csv(tmp_path / "u.csv").columns) == ["t", "u", "y_hat"]
    clean_error(capsys, 3, "predict", run, table, "-o", tmp_path / "v.csv", "--ic", needle="--ic")


def test_export_model_document_and_matlab(tmp_path, work, capsys):
    _, run, _ = work
    out, mfile = tmp_path / "model.json", tmp_path / "model.m"
    rc, _, err = run_cli(
        capsys, "export", run, "-o", out, "--band", "0.01,100", "--order", "6", "--matlab", mfile
    )
    assert rc == 0, err
    doc = json.loads(out.read_text())
    assert doc["schema"] == "fid.model/1"
    assert doc["operating_point"]["u0"] == 0 and doc["operating_point"]["y0"] == 0
    assert doc["uncertainty"]["parameters"] == ["a1", "a2", "b1", "b2"]
    r = doc["rational"]
    assert r["band"] == [0.01, 100] and len(r["poles"]) == 26
    assert r["max_magnitude_error_db"] < 0.5 and r["max_phase_error_deg"] < 3.0
    text = mfile.read_text()
    assert "fotf([1.0 " in text and "zpk([" in text and "[1.2 0.6 0.0]" in text
    # the rational model of the document is the one load_run gives
    H = fid.load_run(run).rational((0.01, 100), 6)
    np.testing.assert_allclose(r["gain"], H.gain, rtol=1e-15)


def test_bad_use(tmp_path, work, capsys):
    _, run, second = work
    clean_error(capsys, 4, "predict", tmp_path / "nope", second, "-o", tmp_path / "a.csv",
                needle="fit.json")  # fmt: skip
    clean_error(capsys, 3, "predict", run, second, "-o", tmp_path / "a.csv", "--method", "ls",
                needle="--method")  # fmt: skip
    clean_error(capsys, 3, "predict", run, second, "-o", tmp_path / "a.txt", needle="a.txt")
    (tmp_path / "exists.csv").write_text("x\n")
    clean_error(capsys, 5, "predict", run, second, "-o", tmp_path / "exists.csv")
    clean_error(capsys, 3, "export", run, "-o", tmp_path / "m.json", "--band", "1", needle="--band")
    clean_error(capsys, 3, "export", run, "-o", tmp_path / "m.json", "--band", "10,1",
                needle="band")  # fmt: skip
    clean_error(capsys, 3, "export", run, "-o", tmp_path / "m.json", "--order", "0",
                needle="order")  # fmt: skip
    clean_error(capsys, 5, "export", run, "-o", tmp_path / "exists.csv")


def test_band_carries_alpha_when_alpha_is_estimated(tmp_path):
    run = tmp_path / "auto"
    rc = cli.main(
        ["fit", str(SAMPLE / "paper_example.parquet"), "-o", str(run), "-q", "--alpha", "auto"]
        + ["--n", "2", "--m", "2", "--method", "oe"]
    )
    assert rc == 0
    from fid.frequency import response_covariance

    r = fid.load_run(run)
    C, with_alpha = response_covariance(r.estimate("oe"))
    assert with_alpha and C.shape == (5, 5)
    fr = r.record.to_json()["frequency_response"]
    w = np.array(fr["omega"])
    lo, hi = fr["band"]
    inb = (w >= lo) & (w <= hi)
    inside = np.ones(w.size, bool)
    for key in ("magnitude_db", "phase_deg"):
        v = np.array(fr["truth"][key])
        b = fr["methods"]["oe"]
        inside &= (np.array(b[key + "_lo"]) <= v) & (v <= np.array(b[key + "_hi"]))
    assert inside[inb].mean() >= 0.9  # measured 100 %
