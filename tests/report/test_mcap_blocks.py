"""report.mcap's /fid/signals encoding: the CDR of a block decodes, through the MCAP
project's ROS 2 decoder (mcap-ros2-support), to the values written, whatever the order of
float32 and float64 arrays and the block's length (CDR aligns each element to its size
after the 4-byte encapsulation header: a float32 array of odd length shifts what follows)."""

import numpy as np
import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from fid.report import _mcap_blocks as mb


@pytest.mark.parametrize("n", [1, 2, 3, 1000])
def test_mixed_float32_and_float64_arrays_decode(monkeypatch, n):
    monkeypatch.setattr(mb, "FLOAT32", frozenset({"innovation", "contribution_u1"}))
    rng = np.random.default_rng(n)
    cols = {k: rng.standard_normal(n + 5) for k in ("t", "innovation", "y", "contribution_u1")}
    cols["y"][0] = np.nan
    fields = {k: k for k in cols}  # float64, float32, float64, float32
    schema = Schema(id=1, name=mb.SCHEMA_NAME, encoding="ros2msg", data=mb.ros2msg_schema(fields))
    decode = DecoderFactory().decoder_for("cdr", schema)
    msg = decode(mb.cdr_block(fields, cols, slice(2, 2 + n)))
    for k, v in cols.items():
        want = v[2 : 2 + n].astype(np.float32 if k in mb.FLOAT32 else np.float64)
        np.testing.assert_array_equal(np.asarray(getattr(msg, k)), want, err_msg=k)


def test_fields_are_the_signals_columns_in_order():
    doc = {"input": {"format": "csv"}, "estimates": {"ls": {}, "nc-ls": {}}}
    cols = dict.fromkeys(
        ["t", "u", "y", "y_hat_ls", "y_hat_nc_ls", "theta_a1", "x_hat1", "x_hat_fixed1"]
        + ["innovation", "innovation_fixed", "v_hat"]
    )
    want = ["t", "u", "y", "y_hat_ls", "y_hat_nc_ls", "theta_a1", "x_hat1", "innovation"]
    assert list(mb.signal_fields(doc, cols).items()) == [(k, k) for k in want]
    doc["input"]["format"] = "mcap"  # the log holds u and y
    assert list(mb.signal_fields(doc, cols))[:2] == ["t", "y_hat_ls"]
