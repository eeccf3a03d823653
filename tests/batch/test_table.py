"""The fleet columns' inputs: log times from a file-name pattern or fit.json's t0, units, and the
parameter vector from batch.json (full covariance) or fit.json (standard errors)."""

import dataclasses
from datetime import UTC, datetime

import numpy as np
import pytest

from fid.errors import SpecError
from fid.fleet._table import fleet_columns, log_parameters, parse_time
from fid.record import FitRecord, RunEntry


def _doc(name, t0=0.0, a1=5.0):
    """The record of a run's fit.json with what the fleet reads (collect_runs gives records)."""
    est = {"a": [a1, 10.0], "b": [1.0], "std_a": [0.1, 0.2], "std_b": [0.05], "alpha": 0.6}
    return FitRecord.from_json(
        {
            "fid_version": "0",
            "input": {
                "path": f"/logs/{name}.csv",
                "sha256": "",
                "format": "csv",
                "n_samples": 10,
                "dt": 0.1,
                "t0": t0,
            },  # fmt: skip
            "structure": {"alpha": 0.6, "n": 2, "m": 1},
            "prefilter": {"spec": "svf"},
            "intersample": {"u": "zoh"},
            "selected": "srivc",
            "estimates": {"srivc": est},
            "alpha": {"mode": "given", "estimate": 0.6},
            "metrics": {"fit_percent": 95.0},
        }
    )


def _run(name, t0=0.0, a1=5.0, batch=None):
    return RunEntry(log=name, doc=_doc(name, t0, a1), error=None, batch=batch)


def test_parse_time_forms():
    want = datetime(2026, 1, 15, 8, 30, tzinfo=UTC).timestamp()
    assert parse_time("20260115T083000") == want
    assert parse_time("2026-01-15T08:30:00") == want
    assert parse_time("2026-01-15T08:30:00+00:00") == want
    assert parse_time("1768465800") == 1768465800.0
    with pytest.raises(SpecError, match="log time 'soon' is not a number of seconds"):
        parse_time("soon")


def test_times_from_pattern_else_t0_and_units():
    runs = [_run(f"U{i}_2026011{i}T000000", t0=100.0 + i) for i in range(4)]
    cols, res, inputs = fleet_columns(runs, time_pattern=r"(?P<t>\d{8}T\d{6})",
                                      unit_pattern=r"^(?P<unit>U\d)_")  # fmt: skip
    assert cols["time"][2] == datetime(2026, 1, 12, tzinfo=UTC).timestamp()
    assert list(cols["unit"]) == ["U0", "U1", "U2", "U3"]
    cols, _, _ = fleet_columns(runs)  # every log has a t0: the MCAP start time / first stamp
    assert list(cols["time"]) == [100.0, 101.0, 102.0, 103.0]
    runs[1] = _run(runs[1].log, t0=0.0)  # unknown for one: no times at all
    cols, _, _ = fleet_columns(runs)
    assert np.all(np.isnan(cols["time"]))
    with pytest.raises(SpecError, match="--time-pattern is not a regular expression"):
        fleet_columns(runs, time_pattern="(")


def test_parameters_from_batch_record_or_fit_json():
    r = _run("a")
    names, value, cov = log_parameters(r)
    assert names == ["a1", "a2", "b1"] and value == [5.0, 10.0, 1.0]
    np.testing.assert_allclose(np.diag(cov), [0.01, 0.04, 0.0025])
    full = [[0.01, 0.001, 0.0], [0.001, 0.04, 0.0], [0.0, 0.0, 0.0025]]
    record = {"estimate": {"method": "srivc", "names": names, "value": value, "cov": full}}
    r = dataclasses.replace(r, batch=record)
    assert log_parameters(r)[2] == full
    record["estimate"]["method"] = "ls"  # not the selected estimate: not used
    assert log_parameters(r)[2] != full
    assert log_parameters(RunEntry(log="x", doc=None, error="e")) is None
