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


def test_html_says_when_welch_bins_were_summed_in_bands(run_dir):
    # the sample data (1e4 samples, 625 bins) are not banded; a long log's are, and the
    # section says so (fit.json's data.max_bins_per_point)
    from fid.report._bode import bode_section

    doc = json.loads((run_dir / "fit.json").read_text())
    assert doc["frequency_response"]["data"]["max_bins_per_point"] == 1
    assert "summed" not in bode_section(doc)
    doc["frequency_response"]["data"]["max_bins_per_point"] = 7
    assert "up to 7 bins summed in each log-spaced band" in bode_section(doc)


def test_long_logs_welch_estimate_is_at_most_4000_bands():
    # 2e5 samples: N/8-sample segments give 12499 bins, summed into ≤ 4000 log-spaced bands;
    # a band of one bin is that bin (the low end), and the coherent band keeps γ² near 1
    from fid.frequency import MAX_DATA_POINTS, data_response, hold_response
    from fid.spectra import welch_densities

    rng = np.random.default_rng(3)
    N = 200_000
    u = rng.standard_normal(N)
    y = np.convolve(u, np.exp(-np.arange(400) / 40.0))[:N] + 0.05 * rng.standard_normal(N)
    d = data_response(u, y, 0.01)
    assert d.omega.size <= MAX_DATA_POINTS < N // 16
    assert d.max_bins_per_point > 1
    # the lowest bins are bands of one: the plain Welch ratio there
    f, puu, _, puy = welch_densities([u, y], 100.0, N // 8, pairs=[(0, 1)])
    w = 2 * np.pi * f[1:6]
    np.testing.assert_allclose(d.omega[:5], w, rtol=1e-15)
    H = puy[1:6] / puu[1:6] / hold_response(w, 0.01, "zoh")
    np.testing.assert_allclose(d.response[:5], H, rtol=1e-12)
    assert np.all(np.diff(d.omega) > 0)
    assert np.median(d.coherence[d.omega < 10]) > 0.95
