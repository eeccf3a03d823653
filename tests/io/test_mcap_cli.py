"""The MCAP side of the command line: ``fid inspect``, ``fid fit LOG.mcap --u --y …`` and
``fid simulate -o FILE.mcap``.

Tolerance: a fit of the MCAP sample and of the CSV sample must give identical estimates — the
two hold bit-identical u and y on the same dt, and the estimators never see t itself.
"""

import json

import numpy as np

from tests.conftest import ROOT
from tests.io.mcap_files import json_log

SAMPLE = ROOT / "sample_data"
STRUCT = ["--alpha", "0.6", "--n", "2", "--m", "2", "--method", "ls", "--quiet"]
MS = 1_000_000


def test_inspect_table_and_json(fid):
    r = fid("inspect", SAMPLE / "paper_example_ros2.mcap")
    assert r.rc == 0 and r.err == ""
    lines = r.out.splitlines()
    assert lines[0].startswith("paper_example_ros2.mcap: MCAP, profile ros2")
    header = next(ln for ln in lines if ln.startswith("topic"))
    cols = ("schema", "encoding", "count", "first (s)", "last (s)", "rate (Hz)", "numeric fields")
    assert all(c in header for c in cols)
    row = next(ln for ln in lines if ln.startswith("/y_stamped "))
    assert "fid_msgs/msg/Float64Stamped" in row and "10001" in row and "100 " in row
    assert row.rstrip().endswith("header.stamp.sec, header.stamp.nanosec, data")
    r = fid("inspect", SAMPLE / "paper_example.mcap", "--json")
    doc = json.loads(r.out)
    assert [c["topic"] for c in doc["channels"]] == ["/u", "/x", "/y", "/y_clean"]
    assert doc["channels"][1]["numeric_fields"] == ["x1", "x2"]


def test_fit_mcap_equals_fit_csv(fid, tmp_path):
    a, b = tmp_path / "mcap", tmp_path / "csv"
    r = fid(
        "fit",
        SAMPLE / "paper_example_ros2.mcap",
        "--u",
        "/u_stamped",
        "--y",
        "/y_stamped",
        "--time",
        "header",
        "-o",
        a,
        *STRUCT,
    )
    assert r.rc == 0, r.err
    r = fid("fit", SAMPLE / "paper_example.csv", "-o", b, *STRUCT)
    assert r.rc == 0, r.err
    da, db = (json.loads((d / "fit.json").read_text()) for d in (a, b))
    assert da["input"]["format"] == "mcap" and da["input"]["n_samples"] == 10001
    cols = {"t": "header stamp", "u": "/u_stamped:data", "y": "/y_stamped:data"}
    assert da["input"]["columns"] == cols
    # model.inputs names each input as the log does (the topic:field, the column): the rest of
    # the model is the same
    assert [i.pop("name") for i in da["model"]["inputs"]] == ["/u_stamped:data"]
    assert [i.pop("name") for i in db["model"]["inputs"]] == ["u"]
    assert da["estimates"] == db["estimates"] and da["model"] == db["model"]


def test_fit_mcap_option_errors(fid, tmp_path):
    out = tmp_path / "run"
    mc, csv = SAMPLE / "paper_example.mcap", SAMPLE / "paper_example.csv"
    fid("fit", mc, "-o", out, *STRUCT).assert_clean_error(3, "--u and --y TOPIC[:FIELD] must be")
    fid("fit", mc, "--u", "/u", "-o", out, *STRUCT).assert_clean_error(3, "--y TOPIC[:FIELD]")
    fid("fit", csv, "--u", "/u", "--time", "log", "-o", out, *STRUCT).assert_clean_error(
        3, "--u, --time apply to .mcap logs"
    )
    fid("fit", mc, "--u", "/u", "--y", "/y", "--u-col", "u", "-o", out, *STRUCT).assert_clean_error(
        3, "--u-col apply to tables"
    )
    fid("fit", mc, "--u", "/u", "--y", "/x", "-o", out, *STRUCT).assert_clean_error(
        4, "topic '/x' in paper_example.mcap has 2 numeric fields; name one as /x:FIELD"
    )
    uy = ["--u", "/u", "--y", "/y", "-o", out, *STRUCT]
    fid("fit", mc, *uy, "--time", "wall").assert_clean_error(
        3, "time must be one of log, publish, header"
    )
    fid("fit", mc, *uy, "--resample", "abc").assert_clean_error(2, "--resample")
    fid("fit", mc, *uy, "--resample", "-1").assert_clean_error(
        3, "resample must be a positive number of seconds"
    )
    assert not out.exists()


def test_fit_jittered_log_directly_or_resampled(fid, tmp_path):
    rng = np.random.default_rng(3)
    n = 1500
    t = np.cumsum(rng.integers(9 * MS, 11 * MS, n))
    u = np.sign(np.sin(0.37 * np.arange(n)) + 0.2)
    y = np.convolve(u, 0.05 * 0.95 ** np.arange(200))[:n]  # any smooth response will do
    p = json_log(
        tmp_path / "j.mcap",
        {
            "/u": (t, [{"data": float(v)} for v in u]),
            "/y": (t + MS, [{"data": float(v)} for v in y]),
        },
    )
    out = tmp_path / "run"
    # as logged: the non-uniform stamps are kept (exact filters on a fine grid, see
    # tests/cli/test_fit_beyond.py for the methods that need uniform sampling)
    r = fid("fit", p, "--u", "/u", "--y", "/y", "-o", tmp_path / "direct", *STRUCT)
    assert r.rc in (0, 7), r.err  # ls on this smooth response may give no stable model
    doc = json.loads((tmp_path / "direct" / "fit.json").read_text())
    assert doc["sampling"]["uniform"] is False and doc["input"]["dt"] is None
    assert "rounded to the grid by at most" in doc["sampling"]["note"]
    assert set(doc["estimates"]) == {"ls"}
    r = fid("fit", p, "--u", "/u", "--y", "/y", "--resample", "0.01", "-o", out, *STRUCT)
    assert r.rc in (0, 7), r.err
    doc = json.loads((out / "fit.json").read_text())
    assert doc["input"]["dt"] == 0.01
    assert any("uniform grid of 0.01 s" in n for n in doc["input"]["notes"])


def test_simulate_mcap_outputs(fid, tmp_path):
    sim = ["--num", "1", "--den", "1,2", "--alpha", "0.8", "--duration", "1"]
    r = fid("simulate", "-o", tmp_path / "a.mcap", *sim, "--encoding", "ros2")
    assert r.rc == 0, r.err
    r = fid("inspect", tmp_path / "a.mcap", "--json")
    topics = [c["topic"] for c in json.loads(r.out)["channels"]]
    assert topics == ["/u", "/u_stamped", "/x", "/y", "/y_clean", "/y_stamped"]
    fid("simulate", "-o", tmp_path / "a.mcap", *sim).assert_clean_error(5, "exists; pass --force")
    fid("simulate", "-o", tmp_path / "b.csv", *sim, "--encoding", "json").assert_clean_error(
        3, "--encoding applies to .mcap outputs"
    )
    r = fid("simulate", "-o", tmp_path / "b.txt", *sim)
    r.assert_clean_error(3, ".csv or .parquet or .mcap")
    fid("simulate", "-o", tmp_path / "c.mcap", *sim, "--encoding", "cbor").assert_clean_error(
        3, "MCAP encoding must be json or ros2"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap"]
