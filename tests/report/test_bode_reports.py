"""The Bode plot in the three reports: report.html's section, the .rrd's bode/ entities and
views, report.mcap's /fid/frequency_response (fit.json's block, verbatim).

In the .rrd the Bode plot is static x–y geometry in 2D views (rerun 0.41 plots scalars only
against a timeline): the lines are read back through the plot's own tick labels, as a person
reads the plot, and must give fit.json's values (1e-9 relative of the axis span: float32
scene positions). A step test has no spectral estimate of the data: no coherence view and no
empty panel in either report."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fid import cli
from fid.record import FitRecord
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


def _chunks(rrd):
    import rerun.chunk as rc

    chunks = {}
    for c in rc.RrdReader(rrd).stream():
        chunks.setdefault(str(c.entity_path), []).append(c.to_record_batch())
    return chunks


def _column(chunks, path, name):
    b = next(b for b in chunks[path] if name in b.schema.names)
    assert not any(n in b.schema.names for n in ("time", "log10_omega")), path  # static
    return b.column(name).to_pylist()[0]


def _read_plot(chunks, plot, series):
    """(x, y) in data units of ``series`` in ``bode/PLOT``: scene positions mapped back
    through the tick labels (x: decades of ω, y: the value axis)."""
    pos = np.asarray(_column(chunks, f"/bode/{plot}/ticks", "Points2D:positions"), dtype=float)
    labels = _column(chunks, f"/bode/{plot}/ticks", "Points2D:labels")
    nums = [(p, float(t)) for p, t in zip(pos, labels, strict=True) if _number(t)]
    xt = [(p[0], np.log10(v)) for p, v in nums if p[0] >= 0]  # below the box: ω ticks
    yt = [(p[1], v) for p, v in nums if p[0] < 0]  # left of the box: value ticks
    (x0, v0), (x1, v1) = xt[0], xt[-1]
    (y0, w0), (y1, w1) = yt[0], yt[-1]
    strips = _column(chunks, f"/bode/{plot}/lines/{series}", "LineStrips2D:strips")
    pts = np.concatenate([np.asarray(s, dtype=float) for s in strips])
    x = v0 + (pts[:, 0] - x0) * (v1 - v0) / (x1 - x0)
    y = w0 + (pts[:, 1] - y0) * (w1 - w0) / (y1 - y0)
    return 10.0**x, y, abs(w1 - w0)


def _number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def test_rrd_has_the_bode_plot_as_static_xy_plots(run_dir):
    doc = json.loads((run_dir / "fit.json").read_text())
    fr = doc["frequency_response"]
    chunks = _chunks(run_dir / "report.rrd")
    for plot, key in (("magnitude", "magnitude_db"), ("phase", "phase_deg")):
        for m in ("ls", "srivc", "truth"):
            want = fr["truth"][key] if m == "truth" else fr["methods"][m][key]
            w, v, span = _read_plot(chunks, plot, m)
            np.testing.assert_allclose(w, fr["omega"], rtol=1e-6)
            np.testing.assert_allclose(v, want, rtol=0, atol=1e-6 * span)
        assert f"/bode/{plot}/dots/data" in chunks and f"/bode/{plot}/legend" in chunks
    legend = _column(chunks, "/bode/magnitude/legend", "Points2D:labels")
    assert {"ls", "srivc", "truth", "excited band"} <= set(legend)
    assert "/bode/coherence/dots/coherence" in chunks
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if not Path(exe).exists():
        pytest.skip("rerun CLI not installed")
    verify = subprocess.run(
        [exe, "rrd", "verify", str(run_dir / "report.rrd")], capture_output=True
    )
    assert verify.returncode == 0, verify.stderr


def test_rrd_bode_views_are_2d_views_of_their_plots(run_dir):
    from tests.report.test_reports import _blueprint_views

    views = _blueprint_views(run_dir / "report.rrd")
    bode = {k: v for k, v in views.items() if k.startswith(("Bode", "Coherence"))}
    assert {v[1] for v in bode.values()} == {"/bode/magnitude", "/bode/phase", "/bode/coherence"}
    assert {v[0] for v in bode.values()} == {"2D"}


@pytest.fixture(scope="module")
def step_run(tmp_path_factory):
    """A step test from rest (README's heater): no Welch estimate of the data."""
    d = tmp_path_factory.mktemp("step")
    sim = ["--num", "0.9", "--den", "1,0.15", "--alpha", "0.8", "--input", "step"]
    sim += ["--y0", "21.5", "--noise-std", "0.05", "--dt", "0.5", "--duration", "600"]
    assert cli.main(["simulate", "-o", str(d / "heater.csv"), *sim]) == 0
    fit = ["--alpha", "0.8", "--n", "1", "--m", "1", "--y0", "estimate", "-q"]
    assert cli.main(["fit", str(d / "heater.csv"), "-o", str(d / "run"), *fit]) == 0
    assert cli.main(["report", str(d / "run"), "-q"]) == 0
    return d / "run"


def test_a_step_test_has_no_coherence_view_nor_panel(step_run):
    from tests.report.test_reports import _blueprint_views

    doc = json.loads((step_run / "fit.json").read_text())
    assert doc["frequency_response"]["data"] is None and doc["frequency_response"]["truth"] is None
    views = _blueprint_views(step_run / "report.rrd")
    assert not any("Coherence" in k for k in views)
    assert any(k.startswith("Bode magnitude") for k in views)
    chunks = _chunks(step_run / "report.rrd")
    assert not any(p.startswith("/bode/coherence") for p in chunks)
    assert not any("/dots/" in p for p in chunks if p.startswith("/bode/"))
    legend = _column(chunks, "/bode/magnitude/legend", "Points2D:labels")
    assert "truth" not in legend and not any(x.startswith("data") for x in legend)
    page = (step_run / "report.html").read_text()
    section = page[page.index("<h2 id='bode'>") :]
    assert "Dots:" not in section and "coherence" not in section.split("<img")[0]
    assert "no spectral estimate" in section and "Dashed: the truth" not in section
    from fid.report._bode import bode_title

    assert bode_title(FitRecord.from_json(doc).frequency_response) == (
        "Bode plot: models with 95 % band (delta method)"
    )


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
    assert "summed" not in bode_section(FitRecord.from_json(doc))
    doc["frequency_response"]["data"]["max_bins_per_point"] = 7
    assert "up to 7 bins summed in each log-spaced band" in bode_section(FitRecord.from_json(doc))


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
