"""``make demo``'s summary (python -m fid.demo) over a paper run and an α-search run."""

import subprocess
import sys

import pytest

from tests.conftest import ROOT

SAMPLE = ROOT / "sample_data" / "paper_example.csv"


@pytest.mark.slow  # an α search and a real process (python -m fid.demo, what make demo runs)
def test_demo_summary(fid, tmp_path):
    r1, r2 = tmp_path / "paper-example-1", tmp_path / "unknown-alpha"
    r = fid("fit", SAMPLE, "-o", r1, "--pipeline", ROOT / "pipelines" / "paper-example-1.toml")
    assert r.rc == 0, r.err
    r = fid(
        "fit",
        SAMPLE,
        "-o",
        r2,
        "--alpha",
        "auto",
        "--n",
        "2",
        "--m",
        "2",
        "--method",
        "srivc",
        "--validate",
        "0.3",
        "--quiet",
    )
    assert r.rc == 0, r.err
    p = subprocess.run(
        # the α-search run first: a run after it must still find the sample data's columns
        [sys.executable, "-m", "fid.demo", str(SAMPLE), str(SAMPLE), str(r2), str(r1)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert p.returncode == 0, p.stderr
    assert "bit-identical" in p.stdout
    lines = p.stdout.splitlines()
    rls = next(ln for ln in lines if ln.startswith("paper-example-1") and " rls" in ln)
    assert "e-0" in rls.split()[-1]  # the adaptive observer's x̂1 error is shown
    assert any("α search: α̂ = 0.59" in ln or "α search: α̂ = 0.60" in ln for ln in lines)
    srivc = next(ln for ln in lines if ln.startswith("unknown-alpha"))
    assert "±" in srivc  # α estimated
