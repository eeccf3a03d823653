"""Several inputs from the command line: fid simulate → fid fit from CSV, Parquet and MCAP (and
a pipeline file), fit.json / signals.parquet / summary.csv / the reports, fid predict, fid
export's refusal, and the one-line errors (an input named twice, single-input methods only,
m or intersample of the wrong length, the order search)."""

import json

import numpy as np
import pandas as pd
import pytest

import fid as fidlib
from fid.io import read_run

MODEL = ["--num", "1,2", "--num", "0.5", "--den", "1,3,2.5", "--alpha", "0.7"]
INPUTS = ["--input", "prbs", "--input", "multisine", "--intersample", "zoh,foh"]
FIT = ["--alpha", "0.7", "--n", "2", "--m", "2,1", "--intersample", "zoh,foh"]
TRUE = {"a": [3.0, 2.5], "b1": [1.0, 2.0], "b2": [0.5]}
# noise-free records: srivc and oe recover θ to round-off (~1e-12); 1e-6 is the bound
TOL = 1e-6


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    from fid import cli

    d = tmp_path_factory.mktemp("miso")
    for ext in ("csv", "parquet", "mcap"):
        rc = cli.main(
            ["simulate", "-o", str(d / f"two.{ext}"), *MODEL, *INPUTS, "--duration", "30",
             "--seed", "4"]
        )  # fmt: skip
        assert rc == 0
    return d


def _check_model(doc, methods=("srivc", "oe")):
    for m in methods:
        e = doc["estimates"][m]
        assert e["theta_names"][:5] == ["a1", "a2", "b1", "b2", "b1_u2"]
        np.testing.assert_allclose(e["a"], TRUE["a"], atol=TOL)
        np.testing.assert_allclose(e["inputs"][0]["num"], TRUE["b1"], atol=TOL)
        np.testing.assert_allclose(e["inputs"][1]["num"], TRUE["b2"], atol=TOL)
        assert e["b"] == e["inputs"][0]["num"]  # b stays the first input's
        assert len(e["inputs"][1]["std_num"]) == 1
    inputs = doc["model"]["inputs"]
    assert [i["intersample"] for i in inputs] == ["zoh", "foh"]
    assert doc["model"]["num"] == inputs[0]["num"]


def test_simulate_writes_the_sum_of_the_inputs_responses(logs):
    df = pd.read_csv(logs / "two.csv")
    assert list(df.columns) == ["t", "u1", "u2", "y", "y_clean"]
    from fid.fractional import CommensurateTF, simulate

    dt = 0.01
    y = simulate(CommensurateTF([1, 2], [1, 3, 2.5], 0.7), df.u1, dt, intersample="zoh").y
    y = y + simulate(CommensurateTF([0.5], [1, 3, 2.5], 0.7), df.u2, dt, intersample="foh").y
    np.testing.assert_allclose(df.y, y, rtol=0, atol=1e-12)  # the same exact simulations
    assert np.ptp(df.u1) > 0 and np.ptp(df.u2) > 0 and not np.allclose(df.u1, df.u2)


@pytest.mark.parametrize("ext", ["csv", "parquet"])
def test_fit_tables_two_inputs(fid, logs, tmp_path, ext):
    out = tmp_path / "run"
    r = fid("fit", logs / f"two.{ext}", "-o", out, *FIT, "--u-col", "u1,u2")
    assert r.rc == 0, r.err
    assert "nc-ls: skipped" in r.err and "rls: skipped" in r.err
    rec, cols = read_run(out)  # validated against fit.schema.json
    doc = rec.to_json()
    _check_model(doc)
    assert [i["name"] for i in doc["model"]["inputs"]] == ["u1", "u2"]
    if ext == "parquet":  # fid simulate's metadata: the truth of every input
        assert doc["truth"]["b1_u2"] == 0.5 and doc["truth"]["b2"] == 2.0
    assert {"u", "u2", "y_u1_oe", "y_u2_oe"} <= set(cols)
    np.testing.assert_allclose(cols["y_u1_oe"] + cols["y_u2_oe"], cols["y_hat_oe"], atol=1e-12)
    # the residual test is against the first input, and says so by its name (it said "u")
    rt = doc["estimates"]["oe"]["residual_test"]
    assert rt["input"] == "u1" and "independent of u1 (" in rt["summary"]


def test_fit_mcap_repeated_u(fid, logs, tmp_path):
    out = tmp_path / "run"
    r = fid("fit", logs / "two.mcap", "-o", out, *FIT, "--u", "/u1", "--u", "/u2", "--y", "/y")
    assert r.rc == 0, r.err
    doc = read_run(out)[0].to_json()
    _check_model(doc)
    assert [i["name"] for i in doc["model"]["inputs"]] == ["/u1:data", "/u2:data"]
    assert [i["topic"] for i in doc["input"]["selection"]["inputs"]] == ["/u1", "/u2"]


def test_fit_ros2_mcap_stamped_inputs(fid, logs, tmp_path):
    # a several-input ROS 2 record from fid simulate has a header-stamped twin of every input
    # (it had /u_stamped only for a single input: --time header failed with exit 4)
    log = tmp_path / "two_ros2.mcap"
    args = ["-o", log, *MODEL, *INPUTS, "--duration", "30", "--seed", "4", "--encoding", "ros2"]
    assert fid("simulate", *args).rc == 0
    out = tmp_path / "run"
    stamped = ["--u", "/u1_stamped", "--u", "/u2_stamped", "--y", "/y_stamped"]
    r = fid("fit", log, "-o", out, *FIT, *stamped, "--time", "header", "--quiet")
    assert r.rc == 0, r.err
    doc = read_run(out)[0].to_json()
    _check_model(doc)
    assert doc["input"]["selection"]["time"] == "header"


def test_pipeline_file_lists(fid, logs, tmp_path):
    p = tmp_path / "two.toml"
    p.write_text(
        'alpha = 0.7\nn = 2\nm = [2, 1]\nu_col = ["u1", "u2"]\nintersample = ["zoh", "foh"]\n'
        'methods = ["srivc"]\n'
    )
    out = tmp_path / "run"
    r = fid("fit", logs / "two.csv", "-o", out, "--pipeline", p, "--quiet")
    assert r.rc == 0, r.err
    doc = read_run(out)[0].to_json()
    _check_model(doc, methods=("srivc",))
    assert doc["pipeline"]["u_col"] == "u1,u2" and doc["pipeline"]["m"] == [2, 1]


def test_library_load_several_inputs(logs):
    s = fidlib.load(logs / "two.parquet", u_col="u1,u2")
    assert s.n_inputs == 2 and s.input_names == ("u1", "u2")
    m = fidlib.load(logs / "two.mcap", u=["/u1", "/u2"], y="/y")
    np.testing.assert_array_equal(m.inputs[1], s.inputs[1])


def test_reports_summary_predict_and_export(fid, logs, tmp_path):
    out = tmp_path / "run"
    assert fid("fit", logs / "two.csv", "-o", out, *FIT, "--u-col", "u1,u2", "-q").rc == 0
    r = fid("report", out, "--quiet")
    assert r.rc == 0, r.err
    _, cols = read_run(out)
    html = (out / "report.html").read_text()
    assert "b1_u2" in html and "contribution" in html
    assert "cross-correlation with u1" in html and "cross-correlation with u<" not in html
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(out / "report.mcap", "rb") as f:
        schema, _, msg = next(make_reader(f).iter_messages(topics=["/fid/signals"]))
    first = DecoderFactory().decoder_for("cdr", schema)(msg.data)  # the first sample
    assert first.u2 == cols["u2"][0]
    share = first.y_u1_oe + first.y_u2_oe
    assert abs(share - first.y_hat_oe) <= 1e-12
    # summary.csv: the second input's numerator as its own columns
    summ = tmp_path / "summary.csv"
    assert fid("summary", tmp_path, "-o", summ).rc == 0
    row = pd.read_csv(summ).iloc[0]
    assert abs(row["b1_u2"] - 0.5) < TOL and row["std_b1_u2"] >= 0
    # predict on another two-input record (seed 4 → same inputs: exact)
    pred = tmp_path / "pred.csv"
    r = fid("predict", out, logs / "two.parquet", "-o", pred, "--u-col", "u1,u2")
    assert r.rc == 0, r.err
    p = pd.read_csv(pred)
    assert "u2" in p and np.max(np.abs(p.residual)) < 1e-6 * np.max(np.abs(p.y))
    fid(
        "predict", out, logs / "two.parquet", "-o", pred, "--u-col", "u1", "--force"
    ).assert_clean_error(3, "2 input(s) and the log 1")
    # export: every input's numerator with its own rational approximation
    r = fid("export", out, "-o", tmp_path / "m.json")
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "m.json").read_text())
    assert [i["name"] for i in doc["model"]["inputs"]] == ["u1", "u2"]
    assert abs(doc["model"]["inputs"][1]["num"][-1] - 0.5) < TOL


BAD = [
    (["--u-col", "u1,u1", *FIT], "'u1' is named twice"),
    (["--u-col", "u1,u2", *FIT, "--method", "rls"], "rls fits a single input"),
    (["--u-col", "u1,u2", *FIT[:4], "--m", "2,1,1"], "m must be one value or one per input"),
    (
        ["--u-col", "u1,u2", *FIT[:6], "--intersample", "zoh,foh,zoh"],
        "intersample must be one value or one per input",
    ),
    (["--u-col", "u1", *FIT[:6]], "one input"),
]


@pytest.mark.parametrize(("args", "needle"), BAD)
def test_errors_are_one_line(fid, logs, tmp_path, args, needle):
    fid("fit", logs / "two.csv", "-o", tmp_path / "run", *args).assert_clean_error(3, needle)


def test_mcap_input_named_twice(fid, logs, tmp_path):
    args = ["--u", "/u1", "--u", "/u1", "--y", "/y"]
    r = fid("fit", logs / "two.mcap", "-o", tmp_path / "run", *FIT, *args)
    r.assert_clean_error(3, "'/u1' is named twice")


def test_to_control_is_one_by_k(fid, logs, tmp_path):
    pytest.importorskip("control", reason="python-control (fid[control]) is not installed")
    from fid.rational import rational_approximation

    out = tmp_path / "run"
    assert fid("fit", logs / "two.csv", "-o", out, *FIT, "--u-col", "u1,u2", "-q").rc == 0
    run = fidlib.load_run(out)
    models = run.estimate().models
    band = run.default_band()
    w = np.geomspace(band[0] * 10, band[1] / 10, 7)  # inside the band the error is stated for
    for form in ("tf", "ss"):
        sys_ = run.to_control(form=form)
        assert (sys_.noutputs, sys_.ninputs) == (1, 2)
        fr = np.asarray(sys_(1j * w)).reshape(2, -1)
        for i, G in enumerate(models):
            # each column is input i's rational approximation: within its own stated error
            stated = rational_approximation(G, band, 6).max_magnitude_error_db
            err_db = np.abs(20 * np.log10(np.abs(fr[i] / G(1j * w))))
            assert np.all(err_db <= stated + 1e-9), (form, i, err_db.max(), stated)


def test_batch_fleet_parameters_include_every_input(logs, tmp_path):
    from fid.batch._tasks import selected_estimate
    from fid.pipeline import fit_run
    from fid.spec import build_spec

    sig = fidlib.load(logs / "two.parquet", u_col="u1,u2")
    rec = fit_run(sig, build_spec(alpha=0.7, n=2, m="2,1", intersample="zoh,foh"))
    est = selected_estimate(rec)
    assert est["names"] == ["a1", "a2", "b1", "b2", "b1_u2"]
    assert abs(est["value"][-1] - 0.5) < TOL and np.shape(est["cov"]) == (5, 5)


def test_order_search_with_several_inputs(fid, logs, tmp_path):
    # --n auto with one m per input: only n is searched (n = 1 is skipped: m = 2 > n);
    # noise-free, so BIC picks the true n = 2 and θ is exact
    out = tmp_path / "run"
    args = ["--alpha", "0.7", "--n", "auto", "--m", "2,1", "--intersample", "zoh,foh"]
    r = fid("fit", logs / "two.csv", "-o", out, "--u-col", "u1,u2", *args, "--method", "srivc")
    assert r.rc == 0, r.err
    doc = read_run(out)[0].to_json()
    assert doc["structure_search"]["chosen"] == {"n": 2, "m": 2}
    assert all(row["m"] == 2 for row in doc["structure_search"]["table"])
    _check_model(doc, methods=("srivc",))


def test_html_names_every_input_and_says_why_no_observer_ran(fid, tmp_path):
    # the page's header lines (not only the tables) know the run has two inputs
    from fid.report._html import _m_text, _observer_line, _source
    from tests.records import record

    model = {"alpha": 0.6, "num": [1.0, 2.0], "den": [1.0, 1.0, 1.0]}
    doc = record(
        input={"columns": {"t": "t", "u": "u1", "y": "y"}},
        model={**model, "inputs": [{"name": "u1", "num": [1.0, 2.0], "intersample": "zoh"},
                                   {"name": "u2", "num": [0.5], "intersample": "zoh"}]},
        structure={"m": 2},
        observer=None,
    )  # fmt: skip
    assert "u = <code>u1, u2</code>" in _source(doc)
    assert _m_text(doc) == "2,1"
    assert "not run (the observers are single-input)" in _observer_line(doc)
    one = record(
        model={**model, "inputs": [{"name": "u", "num": [1.0], "intersample": "zoh"}]},
        structure={"m": 1},
    )
    assert _m_text(one) == "1"
    assert _observer_line(one) == "<p><b>Observer</b> not run</p>"  # one input, no observer
