"""``--delay`` from the command line (docs/delay.md): fit.json's fields and their schema, the
reports' τ profile, ``fid simulate --delay`` and ``fid predict``, pipeline keys, and the
refusals (one line, exit 3)."""

import json

import pytest

STRUCT = ["--alpha", "0.6", "--n", "2", "--m", "2"]
PLANT = ["--num", "1,2", "--den", "1,5,10", "--alpha", "0.6"]


@pytest.fixture(scope="module")
def delayed(tmp_path_factory):
    """A 20 s record of the paper's plant with τ = 0.437 s, fitted with --delay auto."""
    from tests.conftest import run_in_process

    d = tmp_path_factory.mktemp("delay")
    log = d / "delayed.csv"
    r = run_in_process("simulate", "-o", log, *PLANT, "--delay", "0.437", "--duration", "20",
                       "--noise-std", "0.01", "--seed", "4")  # fmt: skip
    assert r.rc == 0, r.err
    out = d / "run"
    r = run_in_process("fit", log, "-o", out, *STRUCT, "--delay", "auto", "--method", "srivc,oe",
                       "--quiet")  # fmt: skip
    assert r.rc == 0, r.err
    return d, log, out, json.loads((out / "fit.json").read_text())


def test_fit_json_records_the_delay_search_and_every_estimates_delay(delayed):
    from fid.io._schema import first_violation, fit_schema

    _, _, _, doc = delayed
    assert first_violation(doc, fit_schema()) is None
    s = doc["delay"]
    assert s["mode"] == "auto" and s["max_delay"] == pytest.approx(0.25 * 20, rel=1e-9)
    assert s["ci95"][0] < s["estimate"] < s["ci95"][1]
    assert len(s["profile"]) == s["evaluations"] == len(s["profile_converged"])
    for m in ("srivc", "oe"):
        e = doc["estimates"][m]
        assert "delay" in e["theta_names"] and e["std_delay"] > 0
        # 4 reported standard errors: a false failure has probability ~1e-4
        assert abs(e["delay"] - 0.437) < 4 * e["std_delay"], (m, e["delay"], e["std_delay"])
    (inp,) = doc["model"]["inputs"]
    sel = doc["estimates"][doc["selected"]]
    assert inp == {"name": "u", "num": doc["model"]["num"], "delay": sel["delay"], "u0": 0.0,
                   "intersample": "zoh"}  # fmt: skip


def test_a_given_delay_is_recorded_as_given(tmp_path, fid):
    log = tmp_path / "d.csv"
    assert fid("simulate", "-o", log, *PLANT, "--delay", "0.2", "--duration", "10").rc == 0
    out = tmp_path / "run"
    r = fid("fit", log, "-o", out, *STRUCT, "--delay", "0.2", "--method", "ls,srivc", "--quiet")
    assert r.rc == 0, r.err
    doc = json.loads((out / "fit.json").read_text())
    assert doc["delay"] == {"mode": "given", "estimate": 0.2}
    assert all(e["delay"] == 0.2 and e["std_delay"] is None for e in doc["estimates"].values())
    assert doc["observer"] is None  # the observers do not model a dead time


def test_the_reports_show_the_tau_profile(delayed, fid):
    from mcap.reader import make_reader

    from tests.report.test_reports import _blueprint_views

    _, _, out, _ = delayed
    r = fid("report", out, "--quiet")
    assert r.rc == 0, r.err
    views = _blueprint_views(out / "report.rrd")
    assert any(name.startswith("τ profile") for name in views), list(views)
    html = (out / "report.html").read_text()
    assert "τ search" in html and "alt='τ profile'" in html.replace('"', "'")
    with open(out / "report.mcap", "rb") as f:
        msgs = [json.loads(m.data) for _, c, m in make_reader(f).iter_messages()
                if c.topic == "/fid/delay_profile"]  # fmt: skip
    (msg,) = msgs
    assert msg["estimate"] == json.loads((out / "fit.json").read_text())["delay"]["estimate"]
    assert len(msg["delay"]) == len(msg["mean_square_error"])


def test_predict_honours_the_models_delay(delayed, fid):
    d, _, out, _ = delayed
    other = d / "other.csv"
    r = fid("simulate", "-o", other, *PLANT, "--delay", "0.437", "--duration", "10",
            "--noise-std", "0.01", "--seed", "9")  # fmt: skip
    assert r.rc == 0, r.err
    r = fid("predict", out, other, "-o", d / "pred.csv")
    assert r.rc == 0, r.err
    fit = float(r.err.split("fit ")[1].split(" %")[0])
    assert fit > 95  # from rest, the delayed model (without its delay: ~80 %)


def test_pipeline_keys(tmp_path, fid, delayed):
    _, log, _, _ = delayed
    p = tmp_path / "p.toml"
    p.write_text('alpha = 0.6\nn = 2\nm = 2\nmethods = "srivc"\ndelay = "auto"\nmax_delay = 1.0\n')
    out = tmp_path / "run"
    r = fid("fit", log, "-o", out, "--pipeline", p, "--quiet")
    assert r.rc == 0, r.err
    doc = json.loads((out / "fit.json").read_text())
    assert doc["delay"]["max_delay"] == 1.0 and doc["pipeline"]["delay"] == "auto"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--delay", "50"], "delay must be shorter than the record (20 s), got 50 s"),
        (["--delay", "-1"], "delay must be a finite number of seconds ≥ 0, got -1"),
        (["--delay", "soon"], "delay must be a number of seconds or 'auto', got 'soon'"),
        (["--max-delay", "3"], "max-delay is the range of --delay auto"),
        (["--delay", "auto", "--max-delay", "30"], "max-delay must be shorter than the record"),
        (["--delay", "auto", "--max-delay", "0"], "max_delay must be a positive number"),
    ],
)
def test_bad_delay_settings_are_refused_with_one_line(delayed, tmp_path, fid, args, message):
    _, log, _, _ = delayed
    r = fid("fit", log, "-o", tmp_path / "run", *STRUCT, *args)
    assert r.rc == 3, r.err
    assert r.err.count("\n") == 1 and r.err.startswith("fid: error: ") and message in r.err
    assert not (tmp_path / "run").exists()


def test_simulate_refuses_a_delay_longer_than_the_record(tmp_path, fid):
    r = fid("simulate", "-o", tmp_path / "x.csv", *PLANT, "--duration", "1", "--delay", "2")
    assert (
        r.rc == 3 and r.err == "fid: error: delay must be shorter than the record (1 s), got 2 s\n"
    )
    assert not (tmp_path / "x.csv").exists()


def test_several_inputs_with_a_delay_are_refused(tmp_path, fid):
    # per-input dead times are not done: refused with one line, not silently given to one
    log = tmp_path / "two.csv"
    two = ["--num", "1,2", "--num", "1", "--den", "1,5,10", "--alpha", "0.6", "--duration", "5"]
    r = fid("simulate", "-o", tmp_path / "x.csv", *two, "--delay", "0.1")
    assert r.rc == 3 and r.err.startswith("fid: error: --delay is for one input")
    assert fid("simulate", "-o", log, *two).rc == 0
    r = fid("fit", log, "-o", tmp_path / "run", "--u-col", "u1,u2", *STRUCT, "--m", "2,1",
            "--delay", "auto")  # fmt: skip
    assert r.rc == 3 and r.err.count("\n") == 1, r.err
    assert r.err.startswith("fid: error: --delay is for one input")
