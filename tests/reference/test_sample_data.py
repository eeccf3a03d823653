"""The shipped sample data is what `make sample-data` makes, bit for bit, and what its README
says."""

import numpy as np
import pandas as pd

from tests.conftest import ROOT, run_in_process

SAMPLE = ROOT / "sample_data"


def _paper_sim_args():
    # The Makefile is the single source of the command line; read it from there.
    text = (ROOT / "Makefile").read_text()
    block = text.split("PAPER_SIM :=", 1)[1].split("\n\n", 1)[0]
    return block.replace("\\\n", " ").split()


def test_regenerated_sample_data_is_bit_identical(tmp_path):
    for ext in ("csv", "parquet"):
        out = tmp_path / f"p.{ext}"
        r = run_in_process("simulate", "-o", out, *_paper_sim_args(), cwd=ROOT)
        assert r.rc == 0, r.err
        new = pd.read_csv(out) if ext == "csv" else pd.read_parquet(out)
        old = (pd.read_csv if ext == "csv" else pd.read_parquet)(SAMPLE / f"paper_example.{ext}")
        assert list(new.columns) == list(old.columns)
        for c in new.columns:
            np.testing.assert_array_equal(new[c].to_numpy(), old[c].to_numpy())
    assert (tmp_path / "p.csv").read_bytes() == (SAMPLE / "paper_example.csv").read_bytes()


def test_sample_data_matches_its_stated_truth():
    from fid.fractional import CommensurateTF, simulate

    d = pd.read_csv(SAMPLE / "paper_example.csv")
    r = simulate(CommensurateTF([1, 2], [1, 5, 10], 0.6), d["u"].to_numpy(), 0.01, x0=[0.01, 0.01])
    np.testing.assert_allclose(d["y_clean"], r.y, rtol=0, atol=1e-14)
    noise = d["y"] - d["y_clean"]
    assert abs(np.var(noise) / 1e-4 - 1) < 0.05  # σ_v² = 1e-4 within sampling error (N = 1e4)
    readme = (SAMPLE / "README.md").read_text()
    for needle in ("α = 0.6", "make sample-data", "[5, 10]", "[1, 2]", "[0.01, 0.01]"):
        assert needle in readme
