"""``fid batch`` through ``fid.cli.main`` on a LocalCluster (worker processes), and its errors."""

import csv
import json

import pytest

from fid.batch import resolve_scheduler
from fid.spec import build_spec
from tests.batch.logs import good_log, write_pipeline


@pytest.fixture
def logs(tmp_path):
    d = tmp_path / "logs"
    (d / "x").mkdir(parents=True)
    for i in range(3):
        good_log(d / f"g{i}.csv", seed=i)
    good_log(d / "x" / "g0.csv", seed=10)  # collides with logs/g0.csv
    (d / "bad.csv").write_text("t,u\n0,1\n0.05,2\n")
    return d


@pytest.mark.slow  # > 5 s: worker processes / 30 fits
def test_batch_on_a_local_cluster_then_incremental(fid, tmp_path, logs):
    pipe = write_pipeline(tmp_path)
    out = tmp_path / "out"
    args = ["batch", logs, logs / "x", "-o", out, "--pipeline", pipe, "--workers", "2"]
    r = fid(*args, "--reports", "html", "--json")
    assert r.rc == 0, r.err
    res = json.loads(r.out)
    assert res["workers"] == 2 and res["scheduler"] == "local"
    assert (res["logs"], res["ok"], res["failed"], res["fitted"]) == (5, 4, 1, 5)
    names = sorted(x["name"] for x in res["runs"])
    assert names[0] == "bad" and names[3:] == ["g1", "g2"]
    assert names[1].startswith("g0-") and names[2].startswith("g0-")  # distinct, hashed
    bad = next(x for x in res["runs"] if x["name"] == "bad")
    assert bad["exit_code"] == 4 and "column 'y'" in bad["error"]
    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert sorted(row["log"] for row in rows) == names
    assert {"outlier", "outlier_p", "outlier_params", "drift", "drift_p"} <= set(rows[0])
    assert all((out / n / "report.html").is_file() for n in names if n != "bad")
    rec = json.loads((out / "g1" / "batch.json").read_text())
    assert rec["schema"] == "fid.batch/1" and len(rec["content_sha256"]) == 64
    assert rec["estimate"]["names"] == ["a1", "a2", "b1", "b2"]

    r2 = fid(*args, "--reports", "html", "--json")
    assert r2.rc == 0, r2.err
    assert json.loads(r2.out)["fitted"] == 0


@pytest.mark.parametrize(
    "extra, code, needle",
    [
        (["--workers", "0"], 3, "--workers must be an integer from 1 to"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:9"], 3, "not both"),
        (["--reports", "pdf"], 3, "--reports takes rrd,mcap,html or none, got 'pdf'"),
        (["--false-alarm", "2"], 3, "--false-alarm must be in (0, 1), got 2.0"),
    ],
)
def test_bad_settings_are_one_line_errors(fid, tmp_path, logs, extra, code, needle):
    pipe = write_pipeline(tmp_path)
    r = fid("batch", logs, "-o", tmp_path / "out", "--pipeline", pipe, *extra)
    r.assert_clean_error(code, needle)


def test_missing_logs_are_a_data_error(fid, tmp_path):
    pipe = write_pipeline(tmp_path)
    r = fid("batch", tmp_path / "nope.csv", "-o", tmp_path / "out", "--pipeline", pipe)
    r.assert_clean_error(4, "does not exist")


def test_scheduler_from_flag_then_environment_then_pipeline(tmp_path, monkeypatch):
    p = tmp_path / "p.toml"
    p.write_text('alpha = 0.6\nn = 2\nm = 2\nscheduler = "tcp://pipeline:1"\n')
    spec = build_spec(p)
    monkeypatch.delenv("FID_SCHEDULER", raising=False)
    assert resolve_scheduler(None, spec) == "tcp://pipeline:1"
    monkeypatch.setenv("FID_SCHEDULER", "tcp://env:2")
    assert resolve_scheduler(None, spec) == "tcp://env:2"
    assert resolve_scheduler("tcp://flag:3", spec) == "tcp://flag:3"
    monkeypatch.delenv("FID_SCHEDULER")
    assert resolve_scheduler(None, build_spec(alpha=0.6, n=2, m=2)) is None


def test_an_existing_fleet_report_outside_out_needs_force(fid, tmp_path, logs):
    pipe = write_pipeline(tmp_path)
    (tmp_path / "fleet.html").write_text("mine")
    r = fid("batch", logs, "-o", tmp_path / "out", "--pipeline", pipe, "--html",
            tmp_path / "fleet.html")  # fmt: skip
    r.assert_clean_error(5, "fleet report", "exists; pass --force")
    assert (tmp_path / "fleet.html").read_text() == "mine" and not (tmp_path / "out").exists()


@pytest.mark.slow  # worker processes, 6 fits and 2 joint ones
def test_batch_joint_fits_one_model_per_unit_then_skips_it(fid, tmp_path):
    # --joint --unit-pattern: unit A's two logs fitted jointly into OUT/joint/A; unit B has
    # one log (not pooled, said); a log named "joint" keeps its own run; a second batch finds
    # the joint run current, a changed member log refits it
    d = tmp_path / "logs"
    d.mkdir()
    good_log(d / "unitA_1.csv", seed=1)
    good_log(d / "unitA_2.csv", seed=2)
    good_log(d / "unitB_1.csv", seed=3)
    good_log(d / "joint.csv", seed=4)
    pipe = write_pipeline(tmp_path)
    out = tmp_path / "out"
    args = ["batch", d, "-o", out, "--pipeline", pipe, "--workers", "1", "--reports", "none",
            "--joint", "--unit-pattern", r"unit(?P<unit>[A-Z])", "--json"]  # fmt: skip
    r = fid(*args)
    assert r.rc == 0, r.err
    res = json.loads(r.out)
    assert res["ok"] == 4 and [j["name"] for j in res["joint"]] == ["A"]
    (ja,) = res["joint"]
    assert ja["status"] == "ok" and ja["fitted"] and len(ja["log"]) == 2
    assert any("unit B: one log" in n for n in res["joint_notes"])
    assert any(n.startswith("joint-") and "matches no unit" in n for n in res["joint_notes"])
    doc = json.loads((out / "joint" / "A" / "fit.json").read_text())
    assert doc["selected"] == "joint" and len(doc["logs"]) == 2
    rec = json.loads((out / "joint" / "A" / "batch.json").read_text())
    assert rec["status"] == "ok" and len(rec["content_sha256"]) == 64
    assert rec["estimate"]["names"] == ["a1", "a2", "b1", "b2"]
    names = sorted(x["name"] for x in res["runs"])
    assert names[0].startswith("joint-") and (out / names[0] / "fit.json").is_file()
    with open(out / "summary.csv", newline="") as f:  # the joint run is not a row
        assert sorted(row["log"] for row in csv.DictReader(f)) == names
    again = json.loads(fid(*args).out)
    assert not again["joint"][0]["fitted"] and again["joint"][0]["status"] == "ok"
    good_log(d / "unitA_2.csv", seed=5)
    third = json.loads(fid(*args).out)
    assert third["joint"][0]["fitted"]
