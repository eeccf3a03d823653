"""JSON-ready numbers: what fit.json and the other documents hold."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["json_num", "model_inputs"]


def json_num(x):
    """``x`` (a number, array, list or tuple, nested) as plain floats, non-finite as None
    (JSON has no NaN or infinity); None stays None."""
    if x is None:
        return None
    if isinstance(x, (np.ndarray, list, tuple)):
        return [json_num(v) for v in np.asarray(x).tolist()]
    x = float(x)
    return x if math.isfinite(x) else None


def model_inputs(nums, *, names, delays, intersample, u0=None) -> list[dict]:
    """fit.json's ``model.inputs``: one entry per input, in order, ``{name, num, delay, u0,
    intersample}`` (``model.num`` stays the first input's numerator).

    Parameters
    ----------
    nums : sequence of array_like
        Each input's numerator, highest power first.
    names : sequence of str
        The input signals' names.
    delays : sequence of float
        Each input's dead time τ, s.
    intersample : sequence of str
        Each input's inter-sample assumption.
    u0 : sequence of float, optional
        Each input's rest level [default: 0].

    Returns
    -------
    list of dict
    """
    u0 = [0.0] * len(nums) if u0 is None else list(u0)
    return [
        {"name": n, "num": json_num(b), "delay": json_num(d), "u0": json_num(z), "intersample": i}
        for n, b, d, z, i in zip(names, nums, delays, u0, intersample, strict=True)
    ]
