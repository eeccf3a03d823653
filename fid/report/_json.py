"""JSON-ready numbers: what fit.json and the other documents hold."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["json_num"]


def json_num(x):
    """``x`` (a number, array, list or tuple, nested) as plain floats, non-finite as None
    (JSON has no NaN or infinity); None stays None."""
    if x is None:
        return None
    if isinstance(x, (np.ndarray, list, tuple)):
        return [json_num(v) for v in np.asarray(x).tolist()]
    x = float(x)
    return x if math.isfinite(x) else None
