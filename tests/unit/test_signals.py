"""fid.io._signals: a table file -> validated, read-only Signals (times from the first sample)."""

import hashlib

import numpy as np
import pandas as pd
import pytest

from fid.errors import DataError
from fid.io._signals import load_input, uniform_dt
from fid.io._signals import load_table as load


def _csv(path, **cols):
    pd.DataFrame(cols).to_csv(path, index=False)
    return path


def test_uniform_dt():
    t = 0.01 * np.arange(1001)  # per-sample rounding of k·0.01 is far below 1e-6·dt
    assert uniform_dt(t) == pytest.approx(0.01, rel=1e-15)
    jitter = t.copy()
    jitter[500] += 2e-8  # 2e-6·dt: just outside the relative spread 1e-6
    assert uniform_dt(jitter) is None
    assert uniform_dt(np.array([0.0])) is None


def test_load_times_from_the_first_sample_and_provenance(tmp_path):
    t = 100.0 + 0.5 * np.arange(5)
    p = _csv(tmp_path / "x.csv", time=t, cmd=np.arange(5.0), out=np.arange(5.0) ** 2)
    s = load(p, t_col="time", u_col="cmd", y_col="out")
    np.testing.assert_array_equal(s.t, 0.5 * np.arange(5))
    assert s.t0 == 100.0 and s.dt == 0.5 and s.n_samples == 5
    assert s.names == {"t": "time", "u": "cmd", "y": "out"}
    assert s.source.sha256 == hashlib.sha256(p.read_bytes()).hexdigest()
    assert s.source.format == "csv" and s.notes == ()
    for a in (s.t, s.u, s.y):
        assert not a.flags.writeable
    assert load_input(_csv(tmp_path / "in.csv", t=t, u=t)).y is None  # an input: no y


def test_time_must_strictly_increase(tmp_path):
    p = _csv(tmp_path / "x.csv", t=[0.0, 1.0, 1.0, 2.0], u=[0.0] * 4, y=[0.0] * 4)
    with pytest.raises(
        DataError, match="'t' in x.csv must be strictly increasing; repeated at row 3"
    ):
        load(p)
    p = _csv(tmp_path / "x.csv", t=[0.0, 2.0, 1.0, 3.0], u=[0.0] * 4, y=[0.0] * 4)
    with pytest.raises(DataError, match="decreasing at row 3 "):
        load(p)


def test_non_finite_rows_refused_or_dropped(tmp_path):
    p = _csv(tmp_path / "x.csv", t=[0.0, 1.0, 2.0, 3.0], u=[1.0, np.inf, 1.0, 1.0], y=[0.0] * 4)
    with pytest.raises(DataError, match="column 'u' in x.csv holds .* at row 2 .*--drop-nonfinite"):
        load(p)
    s = load(p, drop_nonfinite=True)
    np.testing.assert_array_equal(s.t, [0.0, 2.0, 3.0])
    assert s.notes == ("dropped 1 non-finite rows",) and s.dt is None


def test_other_refusals(tmp_path):
    p = _csv(tmp_path / "x.csv", t=[0.0], u=[1.0], y=[2.0])
    with pytest.raises(DataError, match="x.csv has 1 usable samples; need at least 2"):
        load(p)
    with pytest.raises(DataError, match="t, u and y must be different columns, got t, u, u"):
        load(p, y_col="u")
    (tmp_path / "log.mcap").write_bytes(b"")
    with pytest.raises(
        DataError, match=r"log.mcap is an MCAP log, not a table: read it with fid.load\(path, u="
    ):
        load(tmp_path / "log.mcap")


def test_bad_values_are_printed_as_plain_numbers(tmp_path):
    p = _csv(tmp_path / "x.csv", t=[0.0, 1.0, 2.0], u=[1.0, np.inf, 1.0], y=[0.0] * 3)
    with pytest.raises(DataError, match="holds inf at row 2"):
        load(p)
    p = _csv(tmp_path / "y.csv", t=[0.0, 2.0, 1.0], u=[0.0] * 3, y=[0.0] * 3)
    with pytest.raises(DataError, match="decreasing at row 3 \\(2.0 then 1.0\\)"):
        load(p)
