"""The Bode plot in the three reports: report.html's section, the .rrd's bode/ entities and
views, report.mcap's /fid/frequency_response (fit.json's block, verbatim)."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fid import cli
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    run = tmp_path_factory.mktemp("bode") / "run"
    rc = cli.main(
        ["fit", str(ROOT / "sample_data" / "paper_example.parquet"), "-o", str(run), "-q"]
        + ["--alpha", "0.6", "--n", "2", "--m", "2", "--method", "ls,srivc"]
    )
    assert rc == 0
    assert cli.main(["report", str(run), "-q"]) == 0
    return run


def test_html_has_the_bode_section(run_dir):
    page = (run_dir / "report.html").read_text()
    assert "<h2 id='bode'>Frequency response</h2>" in page and "alt='Bode plot'" in page
    assert "delta method" in page


def test_rrd_has_bode_lines_on_a_log_omega_timeline(run_dir):
    import rerun.chunk as rc

    doc = json.loads((run_dir / "fit.json").read_text())
    fr = doc["frequency_response"]
    reader = rc.RrdReader(run_dir / "report.rrd")
    chunks = {}
    for c in reader.stream():
        chunks.setdefault(c.entity_path, []).append(c.to_record_batch())
    path = "/bode/magnitude/srivc/magnitude_db"
    assert path in chunks and "/bode/phase/truth/phase_deg" in chunks
    assert "/bode/coherence/data/coherence" in chunks
    b = next(b for b in chunks[path] if "log10_omega" in b.schema.names)
    v = np.asarray(b.column("Scalars:scalars").flatten())
    np.testing.assert_allclose(v, fr["methods"]["srivc"]["magnitude_db"], rtol=0, atol=1e-12)
    x = b.column("log10_omega").to_numpy() / 1e6
    np.testing.assert_allclose(x, np.log10(fr["omega"]), atol=1e-6)
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if not Path(exe).exists():
        pytest.skip("rerun CLI not installed")
    verify = subprocess.run(
        [exe, "rrd", "verify", str(run_dir / "report.rrd")], capture_output=True
    )
    assert verify.returncode == 0, verify.stderr


def test_mcap_has_the_frequency_response(run_dir):
    from mcap.reader import make_reader

    doc = json.loads((run_dir / "fit.json").read_text())
    with open(run_dir / "report.mcap", "rb") as f:
        msgs = [
            json.loads(m.data)
            for _, _, m in make_reader(f).iter_messages(topics=["/fid/frequency_response"])
        ]
    assert msgs == [doc["frequency_response"]]
