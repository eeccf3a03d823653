"""JSON-ready numbers: what fit.json and the other documents hold."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["estimate_inputs", "json_num", "model_inputs"]


def json_num(x):
    """``x`` (a number, array, list or tuple, nested) as plain floats, non-finite as None
    (JSON has no NaN or infinity); None stays None."""
    if x is None:
        return None
    if isinstance(x, (np.ndarray, list, tuple)):
        return [json_num(v) for v in np.asarray(x).tolist()]
    x = float(x)
    return x if math.isfinite(x) else None


def model_inputs(rec, est) -> list[dict]:
    """fit.json ``model.inputs``: one entry per input, in order, ``{name, num, direct, delay,
    u0, intersample}`` (``model.num`` stays the first input's numerator; ``direct`` its direct
    term, b1 when m = n + 1, else 0).

    Parameters
    ----------
    rec : RunRecord
        The run (its signals name the inputs; its grid's inter-sample assumptions).
    est : Estimate
        The selected estimate (one numerator per input).

    Returns
    -------
    list of dict
        ``delay`` is each input's dead time τ_i (``Estimate.delays``) and ``u0`` the
        input's rest level (the run's known one, or the estimate's: ``Estimate.u0s``).
    """
    from ..inputs import per_input

    names = rec.signals.input_names
    hows = per_input(rec.spec.intersample, len(names))
    return [
        {
            "name": name,
            "num": json_num(G.num),
            "direct": json_num(G.direct),  # the feedthrough b1 when m = n + 1, else 0
            "delay": json_num(tau),
            "u0": json_num(level),  # the input's rest level, known or estimated
            "intersample": how,
        }
        for name, G, how, tau, level in zip(
            names, est.models, hows, est.delays, est.u0s, strict=True
        )
    ]


def estimate_inputs(rec, est) -> list[dict]:
    """An estimate's ``inputs`` in fit.json: each input's numerator b and its standard errors
    (``num``/``std_num``, highest power of s^α first) and dead time (``delay``, with
    ``std_delay`` when it was estimated), in the order of ``model.inputs`` (which names them: an
    estimate is the same whatever the log calls its columns), and its rest level ``u0`` (the
    estimate's, with ``std_u0`` where it estimated it; else the run's known level)."""
    out = []
    for b, sb, tau, st, u0, su in zip(
        est.numerators, est.std_numerators, est.delays, est.std_delays, est.u0s,
        est.std_u0s, strict=True,
    ):  # fmt: skip
        entry = {"num": json_num(b), "std_num": json_num(sb), "delay": json_num(tau)}
        if st is not None:  # τ_i estimated (oe refines every input's)
            entry["std_delay"] = json_num(st)
        entry["u0"] = json_num(u0)
        if su is not None:  # the input's level estimated
            entry["std_u0"] = json_num(su)
        out.append(entry)
    return out
