"""``fid fit LOG LOG …``, ``--window``, ``--split-gaps`` and ``--past`` (issue 23): one model
from several logs through the pipeline, the run folder and every reader of it.

The logs are issue 23's case from the exact generator (tests/reference/closed_loop.py, via
tests/reference/test_joint.py): G(s) = 2/(s^1.2 + 1.5 s^0.6 + 1) at three dt and levels, the
third log starting 15 s after the plant was stepped to 0.8. Noise-free, the pipeline's joint
fit is exact to the generator's accuracy (its kernel's test: 6e-14; here 1.2e-13 relative);
the bound, 1e-9, is the generator's (Talbot ≤ 1e-11) and the filters' (~1e-10) error with
room for the solver's stopping tolerances.
"""

import json

import numpy as np
import pytest

import fid
from fid.types import Signals, Source
from tests.reference.closed_loop import TRUTH
from tests.reference.test_joint import three_arrays

FIXED = ("--alpha", "0.6", "--n", "2", "--m", "1", "--method", "srivc,oe", "--quiet")


def signals(t, u, y, dt, name):
    return Signals(t, u, y, {"t": "t", "u": "u", "y": "y"}, Source(f"{name}.csv", "0" * 64,
                   "csv"), dt)  # fmt: skip


def write(path, t, u, y):
    np.savetxt(path, np.column_stack([t, u, y]), delimiter=",", header="t,u,y", comments="",
               fmt="%.17g")  # fmt: skip
    return path


@pytest.fixture(scope="module")
def noisy(tmp_path_factory):
    """The three logs at 30 dB (N = 1500 each), as CSV files."""
    d = tmp_path_factory.mktemp("joint")
    return [write(d / f"{k}.csv", t, u, y) for k, (t, u, y, _) in
            zip("abc", three_arrays(seed=1, noise_db=30, N=1500), strict=True)]  # fmt: skip


def test_noise_free_logs_give_the_plant_exactly_through_the_pipeline():
    # three logs, three dt and levels, the third not at rest: fit_run with --past 15 (the
    # true length) recovers a, b, every y0 and the held past's level 0.8
    logs = [signals(*a, name) for a, name in zip(three_arrays(past=15.0, N=1500), "abc",
                                                 strict=True)]  # fmt: skip
    spec = fid.build_spec(alpha=0.6, n=2, m=1, methods="srivc,oe", past=15.0)
    run = fid.fit_run(logs, spec)
    assert run.selected == "joint" and run.labels == ("a", "b", "c")
    assert np.allclose(run.joint.estimate.theta, TRUTH, rtol=1e-9, atol=0)  # measured 1.2e-13
    y0 = [r.results["joint"].estimate.y0 for r in run.logs]
    assert np.allclose(y0, [20.0, 21.5, 19.2], rtol=0, atol=1e-9)
    part = run.joint.logs[2]
    assert part.past == 15.0 and abs(part.past_level - 0.8) < 1e-9
    assert run.logs[2].initial_state.mode == "past"
    for r in run.logs:  # the common model on each log reproduces it to round-off
        assert r.results["joint"].fit_percent > 100 - 1e-5


def test_fid_fit_of_three_logs_writes_one_model_and_every_log(fid, noisy, tmp_path):
    out = tmp_path / "run"
    # (the past's length given: its search is the kernel's test and the bench's; here 24 s)
    r = fid("fit", *noisy, "-o", out, *FIXED[:-1], "--past", "15")
    assert r.rc == 0, r.err
    assert "the 3 logs" in r.err and "one model of 3 logs" in r.err.splitlines()[-1]
    doc = json.loads((out / "fit.json").read_text())
    assert doc["selected"] == "joint" and list(doc["estimates"]) == ["joint"]
    assert [d["input"]["path"] for d in doc["logs"]] == [str(p) for p in noisy]
    e = doc["estimates"]["joint"]
    # 30 dB, 3 × 1500 samples: a1, a2, b1 within 4 standard errors of the truth
    theta = np.array([*e["a"], *e["b"]])
    std = np.array([*e["std_a"], *e["std_b"]])
    assert np.all(np.abs(theta - TRUTH) < 4 * std), (theta, std)
    c = doc["logs"][2]
    assert c["initial_state"]["mode"] == "past" and c["initial_state"]["past_s"] == 15
    # the PRBS log starts at rest: its level is its own; the others' starts are not at rest
    # and their y0 trades with the held past (u0 estimated with it), so only their fit counts
    assert round(doc["logs"][1]["estimates"]["joint"]["y0"], 1) == 21.5
    assert all(d["estimates"]["joint"]["fit_percent"] > 95 for d in doc["logs"])
    for d in doc["logs"]:  # each log keeps its own fits beside the common model
        assert {"srivc", "oe", "joint"} <= set(d["estimates"]) and d["selected"] == "joint"
    run, cols = fid_read(out)
    assert run.joint and len(run.logs) == 3
    assert cols["log"].tolist() == [1.0] * 1500 + [2.0] * 1500 + [3.0] * 1500
    assert doc["input"]["n_samples"] == 4500 and np.all(np.isfinite(cols["y_hat_joint"]))
    # the readers: the reports (a section per log), predict and export of the common model
    r = fid("report", out, "--only", "html,rrd,mcap", "--quiet")
    assert r.rc == 0, r.err
    page = (out / "report.html").read_text()
    for k, name in enumerate("abc", start=1):
        assert f"id='log-{k}'>Log {k}: {name}<" in page
    assert "The 3 logs" in page and "past" in page
    r = fid("predict", out, noisy[0], "-o", tmp_path / "p.csv", "--quiet")
    assert r.rc == 0, r.err
    r = fid("export", out, "-o", tmp_path / "m.json", "--quiet")
    assert r.rc == 0, r.err


def fid_read(out):
    from fid.io import read_run

    return read_run(out)


def test_the_record_reads_back_as_written(fid, noisy, tmp_path):
    # FitRecord.from_json(doc).to_json() == doc, logs included; and the schema holds
    from fid.io._schema import first_violation, fit_schema
    from fid.record import FitRecord

    out = tmp_path / "run"
    assert fid("fit", *noisy[:2], "-o", out, *FIXED).rc == 0
    doc = json.loads((out / "fit.json").read_text())
    assert FitRecord.from_json(doc).to_json() == doc
    assert first_violation(doc, fit_schema()) is None
    bad = json.loads(json.dumps(doc))
    bad["logs"][1]["input"]["n_samples"] = "many"
    assert "n_samples" in first_violation(bad, fit_schema())


def test_windows_of_one_log(fid, noisy, tmp_path):
    # two windows: fitted jointly, each its own log; one window: an ordinary run of it
    out = tmp_path / "two"
    r = fid("fit", noisy[1], "-o", out, *FIXED, "--window", "0:6", "--window", "8:14.99")
    assert r.rc == 0, r.err
    doc = json.loads((out / "fit.json").read_text())
    wins = [d["input"]["selection"]["window"] for d in doc["logs"]]
    assert wins == [[0.0, 6.0], [8.0, 14.99]]
    assert [d["input"]["n_samples"] for d in doc["logs"]] == [601, 700]
    assert doc["logs"][1]["input"]["t0"] == pytest.approx(8.0)
    one = tmp_path / "one"
    assert fid("fit", noisy[1], "-o", one, *FIXED, "--window", "2:9").rc == 0
    doc = json.loads((one / "fit.json").read_text())
    assert "logs" not in doc and doc["input"]["selection"] == {"window": [2.0, 9.0]}
    assert doc["input"]["n_samples"] == 701
    r = fid("fit", noisy[1], "-o", tmp_path / "x", *FIXED, "--window", "20:30")
    r.assert_clean_error(4, "window 20:30 s holds 0 sample(s)", "0 … 14.99 s")


def test_a_log_with_a_gap_is_split_into_experiments(fid, tmp_path):
    # two experiments stamped in one log with 30 s between them: fitted whole, u is held
    # across the gap (and a warning says so); --split-gaps fits the pieces jointly
    t1, u1, y1, _ = three_arrays(seed=2, noise_db=30, N=1000)[0]  # two multisines, dt 0.02
    t2, u2, y2, _ = three_arrays(seed=3, noise_db=30, N=1000)[0]
    log = write(tmp_path / "gap.csv", np.concatenate([t1, t1[-1] + 30 + t2]),
                np.concatenate([u1, u2]), np.concatenate([y1, y2 + 0.7]))  # fmt: skip
    r = fid("fit", log, "-o", tmp_path / "whole", *FIXED[:-1])
    assert r.rc == 0, r.err
    assert "1 gap(s) in time" in r.err and "--split-gaps" in r.err
    r = fid("fit", log, "-o", tmp_path / "split", *FIXED, "--split-gaps")
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "split" / "fit.json").read_text())
    assert [d["input"]["n_samples"] for d in doc["logs"]] == [1000, 1000]
    assert all(d["sampling"]["uniform"] for d in doc["logs"])  # each piece is uniform
    whole = json.loads((tmp_path / "whole" / "fit.json").read_text())
    assert doc["metrics"]["fit_percent"] > whole["metrics"]["fit_percent"]


def test_the_pipeline_file_lists_the_logs(fid, noisy, tmp_path):
    # logs = [...] relative to the pipeline file: fid fit --pipeline P -o RUN
    pipe = noisy[0].parent / "joint.toml"
    pipe.write_text('alpha = 0.6\nn = 2\nm = 1\nmethods = "srivc,oe"\nlogs = ["a.csv", "b.csv"]\n')
    r = fid("fit", "--pipeline", pipe, "-o", tmp_path / "run", "--quiet")
    assert r.rc == 0, r.err
    doc = json.loads((tmp_path / "run" / "fit.json").read_text())
    assert len(doc["logs"]) == 2 and doc["pipeline"]["logs"] == ["a.csv", "b.csv"]


@pytest.mark.parametrize(
    "extra, code, needle",
    [
        (["--validate", "0.3"], 3, "do not apply to a joint fit"),
        (["--window", "0:5", "--split-gaps"], 3, "give --window or --split-gaps, not both"),
        (["--window", "5:1"], 3, "window must be START:END"),
        (["--past", "-2"], 3, "past must be none, auto or a positive number of seconds"),
    ],
)
def test_joint_settings_that_do_not_fit_are_one_line(fid, noisy, tmp_path, extra, code, needle):
    r = fid("fit", *noisy[:2], "-o", tmp_path / "run", *FIXED, *extra)
    r.assert_clean_error(code, needle)
    assert not (tmp_path / "run").exists()


def test_logs_with_other_inputs_and_no_log_at_all_are_refused(fid, tmp_path):
    # one log of one input beside one of two: refused in one line, naming each log's count
    # (the command line reads every log with the same --u-col, so it is the library's case);
    # and fid fit with no log and no pipeline logs
    from fid import build_spec, fit_run
    from fid.errors import SpecError

    t, u, y, dt = three_arrays(N=400)[0]
    one = signals(t, u, y, dt, "one")
    names = {"t": "t", "u": "u", "y": "y"}
    two = Signals(t, inputs=(u, -u), y=y, names=names, source=Source("two.csv", "0" * 64, "csv"),
                  dt=dt, input_names=("u", "v"))  # fmt: skip
    spec = build_spec(alpha=0.6, n=2, m=1, methods="srivc,oe")
    with pytest.raises(SpecError, match=r"the same inputs; inputs per log: one: 1, two: 2"):
        fit_run([one, two], spec)
    r = fid("fit", "-o", tmp_path / "none", *FIXED)
    r.assert_clean_error(3, "fid fit needs a log")


def test_a_log_that_cannot_be_fitted_is_named(fid, noisy, tmp_path):
    const = tmp_path / "flat.csv"
    const.write_text("t,u,y\n" + "".join(f"{0.05 * i},0,{20 + 0.001 * (i % 3)}\n"
                                         for i in range(300)))  # fmt: skip
    r = fid("fit", noisy[0], const, "-o", tmp_path / "run", *FIXED)
    r.assert_clean_error(6, "log 2 (flat)")


def test_the_recordings_put_the_logs_one_after_another(fid, noisy, tmp_path):
    # report.rrd (read by rerun's own reader, verified by its CLI) and report.mcap (read by the
    # mcap reader): the signals of both logs on one time axis, the second after the first
    # with a break (a NaN row) between them, the log table in the summary
    import subprocess

    import rerun.chunk as rc
    from mcap.reader import make_reader

    from tests.conftest import rerun_cli

    out = tmp_path / "run"
    assert fid("fit", *noisy[:2], "-o", out, *FIXED).rc == 0
    assert fid("report", out, "--only", "rrd,mcap", "--quiet").rc == 0
    ts, ys = [], []
    text = ""
    for c in rc.RrdReader(out / "report.rrd").stream():
        b = c.to_record_batch()
        if c.entity_path == "/signals" and "Scalars:scalars" in b.schema.names:
            ts.append(b.column("time").to_numpy().astype("timedelta64[ns]").astype(np.int64))
            ys.append(np.asarray(b.column("Scalars:scalars").to_pylist(), dtype=float)[:, 1])
        if c.entity_path == "/summary":
            text = str(b.column("TextDocument:text").to_pylist()[0])
    t, y = np.concatenate(ts), np.concatenate(ys)
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    assert np.all(np.diff(t) > 0) and y.size == 1500 + 1 + 1500  # both logs and one break
    assert np.isnan(y[1500]) and t[1501] > t[1499]
    span = 1499 * 0.02
    assert t[1501] == pytest.approx((span + 0.05 * span) * 1e9, rel=1e-9)
    assert "**The 2 logs**" in text and "| a |" in text and "| b |" in text
    exe = rerun_cli()
    if exe is not None:
        v = subprocess.run([exe, "rrd", "verify", str(out / "report.rrd")], capture_output=True,
                           text=True)  # fmt: skip
        assert v.returncode == 0, v.stderr
    with open(out / "report.mcap", "rb") as f:
        stamps = [m.log_time for _, ch, m in make_reader(f).iter_messages()
                  if ch.topic == "/fid/signals"]  # fmt: skip
    assert len(stamps) == 3001 and stamps == sorted(stamps)


def test_the_order_search_runs_on_the_joint_cost(fid, noisy, tmp_path):
    # --n auto: every structure the logs' own searches tried, fitted jointly, the least joint
    # BIC chosen (the truth: n = 2, m = 1); each log keeps its own fits of its own structure
    # beside the common model, and every report and table reads them (a log's estimates of
    # other n, m than the run's)
    out = tmp_path / "run"
    r = fid("fit", *noisy[:2], "-o", out, "--alpha", "0.6", "--n", "auto", "--max-order", "2",
            "--method", "ls,rls,srivc,oe")  # fmt: skip
    assert r.rc == 0, r.err
    assert " 2  1 " in r.err and "←" in r.err  # the table on stderr, the chosen row marked
    doc = json.loads((out / "fit.json").read_text())
    search = doc["structure_search"]
    assert search["rule"].startswith("joint BIC") and search["chosen"] == {"n": 2, "m": 1}
    assert len(search["table"]) >= 3 and (doc["structure"]["n"], doc["structure"]["m"]) == (2, 1)
    r = fid("report", out, "--quiet")
    assert r.rc == 0, r.err
    r = fid("report", out, "--only", "html")
    assert r.rc == 0 and "order search: chose n = 2, m = 1" in r.out + r.err


def test_a_failed_structure_is_a_row_of_the_table():
    from fid.search_results import OrderSearch

    row = {
        "n": 3,
        "m": 3,
        "alpha": None,
        "p": None,
        "fit_percent": None,
        "validation_fit_percent": None,
        "aic": None,
        "bic": None,
        "note": "no stable start",
    }
    s = OrderSearch(rows=(row,), chosen=(2, 1), alpha=0.6, alpha_searches={}, estimates={})
    assert "no stable start" in s.format() and " — " in s.format()
