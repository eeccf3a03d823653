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


def model_inputs(estimate, *, names: dict, intersample: str) -> list[dict]:
    """fit.json ``model.inputs``: one entry per input, in order — ``name``, ``num`` (its
    numerator b1…bm), ``delay`` (s), ``u0`` (its rest level) and ``intersample``.

    Parameters
    ----------
    estimate : Estimate
        The selected estimate (its ``u0`` is the rest level the run used or estimated).
    names : dict
        The log's signal names (``Signals.names``).
    intersample : str
        How the input moves between samples.

    Returns
    -------
    list of dict
    """
    return [
        {
            "name": names.get("u"),
            "num": json_num(estimate.tf().num),
            "delay": 0.0,
            "u0": json_num(0.0 if estimate.u0 is None else estimate.u0),
            "intersample": intersample,
        }
    ]
