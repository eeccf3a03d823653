"""The small MCAP conventions of fid's writers and inspector (issue 13, item 6): schema names
without a doubled prefix, one JSON-schema draft, one ``library`` string for both writers, and
bool fields that are not listed as signals unless asked for."""

import json

import numpy as np
import pytest

from fid.io import inspect_mcap, load_mcap
from fid.report import write_signals_mcap
from fid.report._mcap_common import JSON_SCHEMA_DRAFT, library
from fid.report._mcap_report import write_report_mcap
from tests.io.mcap_files import json_log
from tests.records import record


def _summary(path):
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        r = make_reader(f)
        return r.get_header(), r.get_summary()


def _report_inputs():
    n = 50
    t = np.arange(n) * 0.1
    cols = {
        "t": t,
        "u": np.sin(t),
        "y": np.cos(t),
        "y_hat_ls": np.cos(t) + 1e-3,
        "theta_a1": np.full(n, 2.0),
        "x_hat1": np.sin(2 * t),
        "innovation": np.full(n, 1e-3),
    }
    doc = record(
        input={"format": "csv", "t0": 0.0, "n_samples": n},
        estimates={"ls": {"a": [2.0], "b": [1.0], "fit_percent": 99.0, "alpha": 0.5}},
        structure={"alpha": 0.5, "n": 1, "m": 1},
        selected="ls",
    )
    return doc, cols


def _report(tmp_path):

    doc, cols = _report_inputs()
    p = tmp_path / "report.mcap"
    write_report_mcap(p, doc, cols, force=False)  # a minimal record: the layout is checked
    return p


@pytest.fixture
def written(tmp_path):
    t = np.arange(20) * 0.01
    cols = {"t": t, "u": np.sin(t), "y": np.cos(t), "x1": t, "x2": -t}
    out = [write_signals_mcap(tmp_path / "s.mcap", cols, force=False)]
    out.append(write_signals_mcap(tmp_path / "r.mcap", cols, encoding="ros2", force=False))
    out.append(_report(tmp_path))
    return out


def test_one_library_string_and_one_schema_draft(written):
    assert library().startswith("fid/") and "mcap" in library()
    names = []
    for path in written:
        header, summary = _summary(path)
        assert header.library == library(), path
        for s in summary.schemas.values():
            names.append(s.name)
            if s.encoding == "jsonschema":
                doc = json.loads(s.data)
                assert doc.get("$schema") == JSON_SCHEMA_DRAFT, (path, s.name)
    assert names and not [n for n in names if n.startswith("fid.fid.")]
    assert "fid_msgs/msg/Signals" in names and "fid.Float64" in names


def test_bool_fields_are_not_signals_unless_named(tmp_path):
    n = 50
    times = np.arange(n) * 10_000_000
    msgs = [{"ok": bool(i % 2), "v": float(i)} for i in range(n)]
    path = json_log(tmp_path / "b.mcap", {"/a": (times, msgs), "/b": (times, msgs)})
    (ch, _) = sorted(inspect_mcap(path)["channels"], key=lambda c: c["topic"])
    assert ch["numeric_fields"] == ["v"]  # not "ok"
    for reader in ("python", "rerun"):
        s = load_mcap(path, u="/a", y="/b", reader=reader)  # the one numeric field: v
        np.testing.assert_array_equal(s.u, np.arange(n, dtype=float))
    # a bool when asked for (the rerun path parses JSON as float64 columns; auto falls back)
    for reader in ("python", "auto"):
        s = load_mcap(path, u="/a:ok", y="/b:v", reader=reader)
        np.testing.assert_array_equal(s.u, (np.arange(n) % 2).astype(float))
