"""report.mcap's /fid/signals encoding: one CDR message per sample decodes, through the MCAP
project's ROS 2 decoder (mcap-ros2-support), to the values written, whatever the mix of float32
and float64 fields (the float64 ones go first, each 8-aligned after the 4-byte encapsulation
header; the float32 ones follow)."""

import numpy as np
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from fid.report import _mcap_samples as ms
from tests.records import record


def test_mixed_float32_and_float64_fields_decode(monkeypatch):
    monkeypatch.setattr(ms, "FLOAT32", frozenset({"innovation", "contribution_u1"}))
    rng = np.random.default_rng(1)
    n = 7
    cols = {k: rng.standard_normal(n) for k in ("t", "innovation", "y", "contribution_u1")}
    cols["y"][0], cols["y"][1] = np.nan, -np.inf
    fields = {k: k for k in ("innovation", "y", "contribution_u1")}  # f32, f64, f32
    schema = Schema(id=1, name=ms.SCHEMA_NAME, encoding="ros2msg", data=ms.ros2msg_schema(fields))
    decode = DecoderFactory().decoder_for("cdr", schema)
    rows = ms.cdr_rows(fields, cols)
    assert rows.shape == (n, 4 + 8 + 4 + 4)
    for i in range(n):
        msg = decode(rows[i].tobytes())
        for k in fields:
            want = cols[k][i].astype(np.float32 if k in ms.FLOAT32 else np.float64)
            np.testing.assert_array_equal(getattr(msg, k), want, err_msg=k)


def test_fields_are_the_signals_columns_in_order():
    est = {"a": [1.0], "b": [1.0], "alpha": 0.5}
    doc = record(input={"format": "csv"}, estimates={"ls": est, "nc-ls": est})
    cols = dict.fromkeys(
        ["t", "u", "y", "y_hat_ls", "y_hat_nc_ls", "theta_a1", "x_hat1", "x_hat_fixed1"]
        + ["innovation", "innovation_fixed", "v_hat"]
    )
    want = ["u", "y", "y_hat_ls", "y_hat_nc_ls", "theta_a1", "x_hat1", "innovation"]
    assert list(ms.signal_fields(doc, cols).items()) == [(k, k) for k in want]
    doc = record(input={"format": "mcap"}, estimates={"ls": est, "nc-ls": est})  # u, y in it
    assert list(ms.signal_fields(doc, cols))[:1] == ["y_hat_ls"]
