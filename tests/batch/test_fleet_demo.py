"""The fleet demo at a fixed seed: the fleet report flags exactly the three shifted units (with
the parameter each moved) as outliers and the drifting unit as drifting, nothing else, at the
stated false-alarm rate 0.01; and ``fid summary --html --rrd`` writes the fleet report.

The logs are fitted by the batch task itself (:func:`fid.batch.run_log`, what each Dask worker
runs) in this process, to keep the test fast; the cluster is tested in test_cluster.py. Over
seeds the detection and false-alarm rates are measured by ``make bench-accuracy``."""

import csv
from pathlib import Path

import pytest

from fid import build_spec
from fid.batch import pipeline_hash, run_log
from fid.batch._demo import make_fleet, write_pipeline


@pytest.mark.slow  # > 5 s: worker processes / 30 fits
def test_fleet_demo_flags_exactly_the_shifted_and_drifting_units(fid, tmp_path):
    truth = make_fleet(tmp_path / "logs", seed=0)
    assert len(truth["files"]) == 30
    spec = build_spec(write_pipeline(tmp_path / "fleet.toml"))
    out = tmp_path / "runs"
    out.mkdir()
    h = pipeline_hash(spec, reports=None)
    for f in truth["files"]:
        r = run_log(f, Path(f).stem, str(out), spec, pipeline_sha256=h, reports=None)
        assert r["status"] == "ok", r
    html, rrd = tmp_path / "fleet.html", tmp_path / "fleet.rrd"
    r = fid(
        "summary", out, "-o", tmp_path / "summary.csv", "--time-pattern", truth["time_pattern"],
        "--unit-pattern", truth["unit_pattern"], "--html", html, "--rrd", rrd,
    )  # fmt: skip
    assert r.rc == 0, r.err
    assert "30 logs, 0 failed, 3 outliers, 8 in a drifting series" in r.err
    with open(tmp_path / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    outliers = {row["unit"]: row["outlier_params"] for row in rows if row["outlier"] == "true"}
    assert outliers == truth["outliers"]  # {"U05": "a1", "U12": "b2", "U19": "a2"}
    for row in rows:
        p = float(row["outlier_p"])
        assert (p < 0.01) == (row["outlier"] == "true")
    drifting = {row["unit"] for row in rows if row["drift"] == "true"}
    assert drifting == {truth["drifting"][0]}
    assert all(row["time"] != "nan" for row in rows)
    text = html.read_text()
    assert "Fleet report" in text and "Forest plot of a1" in text and "a1 over time" in text
    assert "U05_" in text and "drifting series: U23" in text
    assert rrd.read_bytes()[:4] == b"RRF2"
