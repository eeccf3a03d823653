"""The fleet columns of ``fid summary``: each log's parameters, time and unit -> the flags."""

from __future__ import annotations

import re
from datetime import UTC, datetime
from pathlib import PurePath
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SpecError
from ._stats import FleetResult, fleet_statistics

if TYPE_CHECKING:
    from ..record import RunEntry

__all__ = ["FLEET_COLUMNS", "fleet_columns", "log_parameters", "parse_time"]

#: the columns ``fid summary`` appends (docs/batch.md)
FLEET_COLUMNS = ("outlier", "outlier_p", "outlier_params", "drift", "drift_p", "time", "unit")

_STAMPS = ("%Y%m%dT%H%M%S", "%Y%m%dT%H%M", "%Y%m%d", "%Y-%m-%dT%H-%M-%S", "%Y-%m-%d")


def parse_time(text: str) -> float:
    """A time in a file name -> seconds since 1970 UTC: ``20260115T083000`` (and the other
    forms of :data:`_STAMPS`), ISO 8601, or a plain number of seconds.

    Raises
    ------
    SpecError
        The text is none of these.
    """
    try:
        return float(text)
    except ValueError:
        pass
    for fmt in _STAMPS:
        try:
            return datetime.strptime(text, fmt).replace(tzinfo=UTC).timestamp()
        except ValueError:
            continue
    try:
        d = datetime.fromisoformat(text)
    except ValueError:
        raise SpecError(
            f"log time {text!r} is not a number of seconds, YYYYMMDDTHHMMSS or ISO 8601"
        ) from None
    return (d if d.tzinfo else d.replace(tzinfo=UTC)).timestamp()


def _compile(pattern: str | None, group: str, option: str):
    if pattern is None:
        return None
    try:
        rx = re.compile(pattern)
    except re.error as exc:
        raise SpecError(f"{option} is not a regular expression: {exc}: {pattern!r}") from None
    return rx, group if group in rx.groupindex else 0


def _match(rx, text: str) -> str | None:
    if rx is None:
        return None
    m = rx[0].search(text)
    return None if m is None else m.group(rx[1])


def log_parameters(run: RunEntry) -> tuple[list[str], list[float], list[list[float]]] | None:
    """The parameter vector of a run and its covariance: from ``batch.json`` (full covariance)
    when ``fid batch`` wrote it, else from fit.json's standard errors (diagonal)."""
    d = run.doc
    if not d:
        return None
    est = (run.batch or {}).get("estimate")
    if est and est.get("method") == d.selected:
        return est["names"], est["value"], est["cov"]
    sel = d.estimates.get(d.selected or "")
    if not sel:
        return None
    names = [f"a{i + 1}" for i in range(len(sel.a))] + [f"b{j + 1}" for j in range(len(sel.b))]
    from ..report._doc import extra_input_params

    value, std = (
        [*sel.a, *sel.b],
        [*(sel.std_a or (None,) * len(sel.a)), *(sel.std_b or (None,) * len(sel.b))],
    )
    for nm, v, s in extra_input_params(sel):  # several inputs: b1_u2 …
        names, value, std = names + [nm], value + [v], std + [s]
    if (d.alpha.mode if d.alpha is not None else None) == "auto" and sel.std_alpha is not None:
        names, value, std = names + ["alpha"], value + [sel.alpha], std + [sel.std_alpha]
    if any(v is None for v in value + std):
        return None
    vals = [float(v) for v in value if v is not None]
    stds = [float(s) for s in std if s is not None]
    return names, vals, np.diag(np.square(stds)).tolist()


def fleet_columns(
    runs: list[RunEntry],
    *,
    time_pattern: str | None = None,
    unit_pattern: str | None = None,
    false_alarm: float = 0.01,
) -> tuple[dict[str, np.ndarray], FleetResult | None, dict]:
    """The fleet columns for the rows of :func:`fid.io.collect_runs` (each with its ``batch``
    record), the statistics behind them and what went in.

    A log's time is the first match (group ``t`` if the pattern has one) of ``time_pattern``
    in its file name, else fit.json's ``input.t0`` (an MCAP log's start time, a table's first
    time stamp) when every fitted log has a non-zero one; its unit is the match (group
    ``unit``) of ``unit_pattern``. The family tested is the logs sharing the most common
    parameter set (the same n, m, and α estimated or not).

    Raises
    ------
    SpecError
        A pattern that is not a regular expression or a time that cannot be read, or a
        false-alarm rate outside (0, 1).
    """
    if not 0 < false_alarm < 1:
        raise SpecError(f"--false-alarm must be in (0, 1), got {false_alarm}")
    trx = _compile(time_pattern, "t", "--time-pattern")
    urx = _compile(unit_pattern, "unit", "--unit-pattern")
    L = len(runs)
    params = [log_parameters(r) for r in runs]
    files = [PurePath(r.doc.input.path).name if r.doc else r.log for r in runs]
    times: list[float | None] = [None] * L
    if trx is not None:
        for i, f in enumerate(files):
            text = _match(trx, f) or _match(trx, runs[i].log)
            times[i] = None if text is None else parse_time(text)
    else:
        t0 = [r.doc.input.t0 for r in runs if r.doc]
        if t0 and all(v not in (None, 0) for v in t0):
            times = [r.doc.input.t0 if r.doc else None for r in runs]
    units = None
    if urx is not None:
        units = [_match(urx, f) or _match(urx, runs[i].log) for i, f in enumerate(files)]
    sets: dict[tuple, int] = {}
    for pr in params:
        if pr is not None:
            sets[tuple(pr[0])] = sets.get(tuple(pr[0]), 0) + 1
    cols = {
        "outlier": np.zeros(L, bool),
        "outlier_p": np.full(L, np.nan),
        "outlier_params": np.array([""] * L, dtype=object),
        "drift": np.zeros(L, bool),
        "drift_p": np.full(L, np.nan),
        "time": np.array([np.nan if t is None else t for t in times], dtype=float),
        "unit": np.array(["" if u is None else u for u in (units or [None] * L)], dtype=object),
    }
    inputs = {"files": files, "times": times, "units": units, "params": params}
    if not sets:
        return cols, None, inputs
    family = max(sets, key=lambda k: (sets[k], -len(k)))
    values = [pr[1] if pr is not None and tuple(pr[0]) == family else None for pr in params]
    covs = [pr[2] if pr is not None and tuple(pr[0]) == family else None for pr in params]
    res = fleet_statistics(
        values,
        covs,
        names=family,
        times=None if all(t is None for t in times) else times,
        units=units,
        false_alarm=false_alarm,
    )
    cols["outlier"] = res.outlier.copy()
    cols["outlier_p"] = res.outlier_p.copy()
    cols["outlier_params"] = np.array([",".join(m) for m in res.moved], dtype=object)
    cols["drift"] = res.drift.copy()
    cols["drift_p"] = res.drift_p.copy()
    inputs["family"] = family
    return cols, res, inputs
