"""`fid report`: the .rrd, .mcap and .html read back and checked for content (never bytes —
rrd bytes differ between identical runs)."""

import json
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from fid.report._mcap_report import REPORT_TOPICS
from tests.conftest import ROOT

SIM = [
    "--num",
    "1,2",
    "--den",
    "1,5,10",
    "--alpha",
    "0.6",
    "--x0",
    "0.01,0.01",
    "--duration",
    "20",
    "--noise-std",
    "0.01",
]


def _run(*args, cwd=ROOT):
    p = subprocess.run(
        [sys.executable, "-m", "fid", *map(str, args)], capture_output=True, text=True, cwd=cwd
    )
    assert p.returncode == 0, p.stderr
    return p


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("rep")
    _run("simulate", "-o", d / "log.parquet", *SIM)
    _run(
        "fit",
        d / "log.parquet",
        "-o",
        d / "run",
        "--pipeline",
        ROOT / "pipelines" / "paper-example-1.toml",
        "-q",
    )
    p = _run("report", d / "run")
    assert "truth" in p.stdout and "a1" in p.stdout  # the summary table
    # ls, nc-ls and rls only: each with its residual test, no α or order search, no split
    assert "resid." in p.stdout and "residual test" in p.stdout and "α search" not in p.stdout
    return d / "run"


def test_rrd_content_through_rerun_reader(run_dir):
    import rerun.chunk as rc

    doc = json.loads((run_dir / "fit.json").read_text())
    sig = pd.read_parquet(run_dir / "signals.parquet")
    reader = rc.RrdReader(run_dir / "report.rrd")
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    chunks = {}
    for c in reader.stream():
        chunks.setdefault(c.entity_path, []).append(c.to_record_batch())

    def scalars(entity):
        # chunks carry their own schema metadata: read each, then put them in time order
        ts, vs = [], []
        for b in chunks[entity]:
            if "time" not in b.schema.names or "Scalars:scalars" not in b.schema.names:
                continue  # the static SeriesLines styling of the same entity
            ts.append(b.column("time").to_numpy().astype("timedelta64[ns]").astype(np.int64))
            vs.append(np.asarray(b.column("Scalars:scalars").flatten()))
        t, v = np.concatenate(ts), np.concatenate(vs)
        order = np.argsort(t, kind="stable")
        return t[order], v[order]

    t, u = scalars("/signals/u")
    np.testing.assert_array_equal(t, np.round(sig["t"].to_numpy() * 1e9).astype(np.int64))
    np.testing.assert_array_equal(u, sig["u"].to_numpy())
    _, a1 = scalars("/params/a1/rls")
    np.testing.assert_array_equal(a1, sig["theta_a1"].to_numpy())
    _, ls = scalars("/params/a2/ls")
    assert ls == pytest.approx([doc["estimates"]["ls"]["a"][1]] * 2)
    _, truth = scalars("/params/b2/truth")
    assert truth == pytest.approx([2.0, 2.0])
    _, x2 = scalars("/observer/x_hat/2")
    np.testing.assert_array_equal(x2, sig["x_hat2"].to_numpy())
    for e in (
        "/fit/ls/y_hat",
        "/fit/rls/residual",
        "/observer/innovation",
        "/summary",
        "/estimates/ls",
    ):
        assert e in chunks, e
    text = chunks["/summary"][0].column("TextDocument:text").to_pylist()[0]
    assert "fit %" in str(text) and "truth" in str(text)
    assert "**Residual test**" in str(text) and "**Selection**" in str(text)
    for m in ("ls", "nc-ls", "rls"):
        assert f"/residual_test/{m}/autocorrelation" in chunks, m
    assert "/alpha/profile" not in chunks
    verify = subprocess.run(
        [str(ROOT / ".venv" / "bin" / "rerun"), "rrd", "verify", str(run_dir / "report.rrd")],
        capture_output=True,
        text=True,
    )
    if verify.returncode == 127:
        pytest.skip("rerun CLI not installed")
    assert verify.returncode == 0, verify.stderr


def test_mcap_report_content(run_dir):
    from mcap.reader import make_reader

    sig = pd.read_parquet(run_dir / "signals.parquet")
    with open(run_dir / "report.mcap", "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(REPORT_TOPICS) <= set(topics)
        for c in topics.values():
            assert c.message_encoding == "json"
            assert summary.schemas[c.schema_id].encoding == "jsonschema"
        counts = summary.statistics.channel_message_counts
        assert counts[topics["/fid/theta"].id] == len(sig)
        assert counts[topics["/fid/summary"].id] == 1
        theta = [json.loads(m.data) for _, _, m in r.iter_messages(topics=["/fid/theta"])]
    np.testing.assert_array_equal([m["a1"] for m in theta], sig["theta_a1"].to_numpy())
    np.testing.assert_array_equal([m["t"] for m in theta], sig["t"].to_numpy())
    exe = ROOT / ".venv" / "bin" / "rerun"
    if exe.exists():
        chk = subprocess.run(
            [str(exe), "mcap", "check", str(run_dir / "report.mcap")],
            capture_output=True,
            text=True,
        )
        assert chk.returncode == 0, chk.stdout + chk.stderr


def test_html_is_self_contained_with_panels(run_dir):
    page = (run_dir / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 7  # 6 panels + the Bode plot
    for title in (
        "Validation",
        "Residual autocorrelation and cross-correlation with u",
        "Input",
        "Output and model fits",
        "Parameter convergence",
        "Reconstructed pseudo-state",
        "Residuals and innovation",
        "Frequency response",
    ):
        assert title in page
    assert "<td><i>truth</i></td>" in page and "src='http" not in page and "<script" not in page
    assert "α search" not in page and "Order search" not in page and "class='split'" not in page


def test_reports_elsewhere_need_force_and_bad_run_dir(fid, run_dir, tmp_path):
    out = tmp_path / "x.rrd"
    out.write_text("keep")
    fid("report", run_dir, "--rrd", out, "--only", "rrd").assert_clean_error(5, "--force")
    assert out.read_text() == "keep"
    fid("report", tmp_path, "-q").assert_clean_error(4, "not a fid run directory")
    fid("report", run_dir, "--only", "pdf").assert_clean_error(3, "--only")


def test_open_without_display_says_how(fid, run_dir, tmp_path):
    d = tmp_path / "copy"
    shutil.copytree(run_dir, d)
    import os

    env_display = os.environ.pop("DISPLAY", None)
    try:
        r = fid("report", d, "--only", "rrd", "--open", "-q")
    finally:
        if env_display is not None:
            os.environ["DISPLAY"] = env_display
    assert r.rc == 0 and "no display here" in r.err and "rerun " in r.err


def test_batch_with_a_failing_log(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    _run("simulate", "-o", logs / "good.csv", *SIM)
    (logs / "bad.csv").write_text("t,u,y\n0,1,2\n")
    out = tmp_path / "runs"
    p = subprocess.run(
        ["make", "-s", "batch", f"LOGS={logs}", f"OUT={out}", "-j2"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    s = pd.read_csv(out / "summary.csv")
    assert list(s["log"]) == ["bad", "good"] and list(s["status"]) == ["failed", "ok"]
    assert "need at least 2" in s.loc[0, "error"]
    assert abs(s.loc[1, "a1"] - 5) < 0.5 and (out / "good" / "report.rrd").exists()
    # a re-run redoes nothing but the summary
    before = (out / "good" / "fit.json").stat().st_mtime_ns
    subprocess.run(
        ["make", "-s", "batch", f"LOGS={logs}", f"OUT={out}"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    assert (out / "good" / "fit.json").stat().st_mtime_ns == before
