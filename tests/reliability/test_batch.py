"""make batch with log names holding spaces, commas and a leading dash (a subprocess of make,
bounded in time): every log is fitted or refused on its own, and summary.csv lists them all."""

import csv
import shutil
import subprocess

import pytest

from .conftest import ROOT


@pytest.mark.slow  # ~25 s: one fit + report in child processes (imports of rerun, matplotlib)
@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_batch_with_spaces_and_commas_in_log_names(logs, tmp_path):
    src = tmp_path / "my logs"
    src.mkdir()
    shutil.copy(logs / "s.csv", src / "a b.csv")
    (src / "-bad, one.csv").write_text("t,u,y\n0,1,2\n")
    pipeline = tmp_path / "ls.toml"
    pipeline.write_text('alpha = 0.6\nn = 2\nm = 2\nmethods = ["ls"]\n')
    out = tmp_path / "out dir"
    cmd = ["make", "-s", "batch", f"LOGS={src}", f"OUT={out}", f"PIPELINE={pipeline}"]
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stdout + p.stderr
    rows = {r["log"]: r for r in csv.DictReader((out / "summary.csv").open())}
    assert sorted(rows) == ["-bad, one", "a b"]
    assert rows["a b"]["status"] == "ok"
    assert rows["-bad, one"]["status"] == "failed"
    assert "need at least 2" in rows["-bad, one"]["error"]
    assert (out / "a b" / "report.html").is_file() and (out / "a b" / "fit.json").is_file()
    # a second run redoes nothing (the status files are newer than the logs)
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and " ok" not in p.stdout, p.stdout
