"""fit.json read back: the one reader, which validates a document once, as it is read.

Every command that reads a run (``fid report``, ``predict``, ``export``, ``summary``, ``batch``)
and :func:`fid.load_run` get fit.json from :func:`read_fit_json`, so a document is checked in
one place and in one way: strict JSON (no NaN or Infinity, every number finite), at most
:data:`~fid.limits.MAX_FIT_JSON_BYTES` and :data:`~fid.limits.MAX_JSON_DEPTH` levels, the schema
fid writes (fid/io/fit.schema.json), and what a schema cannot say — that every estimate has the
structure's n and m coefficients, square covariances of the right size, a selected method among
the estimates. A document that fails any of these raises :class:`~fid.errors.DataError` with
one line naming the first bad value (exit 4), never a bug further on.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import DataError
from ..limits import (
    MAX_COEFFICIENT,
    MAX_FIT_JSON_BYTES,
    MAX_INPUTS,
    MAX_JSON_DEPTH,
    MAX_JSON_NUMBER,
)
from ..record import FitRecord

__all__ = ["check_fit_doc", "parse_json", "read_fit_json", "run_logs"]

_BAD = "is not a valid fid.fit/1 document"


def read_fit_json(path) -> FitRecord:
    """A fit.json file as its typed record, validated (see the module).

    Parameters
    ----------
    path : str or os.PathLike
        The fit.json file.

    Returns
    -------
    FitRecord
        The document (schema ``fid.fit/1``, docs/formats.md).

    Raises
    ------
    DataError
        The file cannot be read or is not a valid fid.fit/1 document.
    """
    path = Path(path)
    bad = f"{path.name} {_BAD}"
    try:
        size = path.stat().st_size
        if size > MAX_FIT_JSON_BYTES:
            raise DataError(
                f"{bad}: it holds {size} bytes (at most {MAX_FIT_JSON_BYTES >> 20} MiB)"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise DataError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    return check_fit_doc(parse_json(data, bad), path.name)


def parse_json(data: bytes, bad: str = f"fit.json {_BAD}"):
    """Strict JSON: UTF-8, no ``NaN``/``Infinity``, numbers within ±MAX_JSON_NUMBER, bounded
    nesting.

    Parameters
    ----------
    data : bytes
        The file's content.
    bad : str
        How a message starts (``fit.json is not a valid fid.fit/1 document``).

    Returns
    -------
    object
        The parsed value.

    Raises
    ------
    DataError
        Not UTF-8, not JSON, a non-finite number, or nested deeper than
        :data:`~fid.limits.MAX_JSON_DEPTH`.
    """
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise DataError(f"{bad}: it is not UTF-8 text") from None
    depth = _max_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise DataError(
            f"{bad}: it is nested too deeply ({depth} levels; at most {MAX_JSON_DEPTH})"
        )
    try:
        return json.loads(text, parse_constant=_no_constant, parse_float=_finite, parse_int=_int)
    except json.JSONDecodeError as exc:
        raise DataError(f"{bad}: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    except _NotFinite as exc:
        raise DataError(f"{bad}: {exc}") from None
    except RecursionError:  # pragma: no cover - the depth check comes first
        raise DataError(f"{bad}: it is nested too deeply") from None


class _NotFinite(ValueError):
    pass


def _no_constant(name: str):
    raise _NotFinite(f"{name} is not a JSON number (fid writes null for a value it has not)")


def _finite(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise _NotFinite(f"the number {text[:40]} is out of the range of a double")
    if abs(v) > MAX_JSON_NUMBER:
        raise _NotFinite(
            f"the number {text[:40]} is beyond ±{MAX_JSON_NUMBER:g} (no quantity fid writes "
            "comes near it)"
        )
    return v


def _int(text: str) -> int:
    if len(text.lstrip("-")) > 18:
        raise _NotFinite(f"the integer {text[:40]}… has more than 18 digits")
    return int(text)


def _max_depth(text: str) -> int:
    """The deepest nesting of ``[``/``{`` outside strings, without recursion (a linear scan)."""
    import re

    depth = deepest = 0
    # strings first (escapes included), so brackets inside them do not count
    for m in re.finditer(r'"(?:[^"\\]|\\.)*"|[\[\]{}]', text):
        c = m.group()
        if c in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > MAX_JSON_DEPTH:
                    return deepest
        elif c in "]}":
            depth -= 1
    return deepest


def check_fit_doc(doc, name: str = "fit.json") -> FitRecord:
    """The record of ``doc`` when it is a valid fid.fit/1 document (schema and consistency),
    else DataError.

    Parameters
    ----------
    doc : object
        A parsed fit.json.
    name : str
        How messages name the document.

    Returns
    -------
    FitRecord
        ``doc`` read as :class:`fid.record.FitRecord` (``doc`` itself is not changed).

    Raises
    ------
    DataError
        The first value that does not fit, named by its path.
    """
    from ._schema import first_violation, fit_schema

    try:
        problem = first_violation(doc, fit_schema()) or _inconsistency(doc)
    except RecursionError:
        problem = "it is nested too deeply"
    if problem:
        raise DataError(f"{name} {_BAD}: {problem}")
    try:
        return FitRecord.from_json(doc)
    except DataError as exc:  # a type the schema subset does not state
        raise DataError(f"{name} {_BAD}: {str(exc).removeprefix('fit.json ')}") from None


def _length(v) -> int | None:
    return None if v is None else len(v)


def _square(v, size: int) -> bool:
    return v is None or (len(v) == size and all(len(row) == size for row in v))


def _too_big(named) -> str | None:
    for at, values in named:
        for i, v in enumerate(values):
            if v is not None and abs(v) > MAX_COEFFICIENT:
                return (
                    f"{at}[{i}] is {v!r}; a model coefficient is at most "
                    f"{MAX_COEFFICIENT:g} in size"
                )
    return None


def _residual_test(rt, at: str) -> str | None:
    """A residual test's arrays have one value per lag (``auto``: lags 0…lags)."""
    if not rt:
        return None
    auto, lags = rt.get("auto"), rt.get("lags")
    if auto is not None and lags is not None and len(auto) != lags + 1:
        return f"{at}.auto has {len(auto)} values for lags 0…{lags}"
    cross, cross_lags = rt.get("cross"), rt.get("cross_lags")
    if (cross is None) != (cross_lags is None) or (cross and len(cross) != len(cross_lags)):
        return f"{at}.cross and {at}.cross_lags must have one value per lag"
    return None


def _inconsistency(doc: dict) -> str | None:
    """What the schema cannot say: sizes that must agree across the document."""
    st = doc["structure"]
    n, m = st["n"], st["m"]
    for method, e in doc["estimates"].items():
        at = f"estimates.{method}"
        for key, want, what in (("a", n, "structure.n"), ("b", m, "structure.m")):
            if len(e[key]) != want:
                return f"{at}.{key} has {len(e[key])} coefficients; {what} is {want}"
        coefficients = [(f"{at}.a", e["a"]), (f"{at}.b", e["b"])]
        coefficients += [
            (f"{at}.inputs[{i}].num", v["num"]) for i, v in enumerate(e.get("inputs") or [])
        ]
        big = _too_big(coefficients)
        if big:
            return big
        for key, like in (("std_a", "a"), ("std_b", "b"), ("std_c", "c"), ("std_x0", "x0")):
            got, want = _length(e.get(key)), _length(e.get(like))
            if got is not None and got != want:
                return f"{at}.{key} has {got} values; {at}.{like} has {want}"
        if e.get("x0") is not None and len(e["x0"]) != n:
            return f"{at}.x0 has {len(e['x0'])} values; structure.n is {n}"
        if len(e["theta_names"]) != len(e["theta"]):
            return (
                f"{at}.theta_names has {len(e['theta_names'])} names for "
                f"{len(e['theta'])} values of {at}.theta"
            )
        if not _square(e.get("cov_ab"), n + m):
            return f"{at}.cov_ab must be a {n + m}×{n + m} matrix (structure n + m)"
        if not _square(e.get("cov"), len(e["theta"])):
            p = len(e["theta"])
            return f"{at}.cov must be a {p}×{p} matrix (one row per value of {at}.theta)"
        bad = _residual_test(e.get("residual_test"), f"{at}.residual_test")
        if bad:
            return bad
        inputs = e.get("inputs") or []
        if len(inputs) > MAX_INPUTS:
            return f"{at}.inputs has {len(inputs)} inputs; at most {MAX_INPUTS}"
        if inputs and len(inputs[0]["num"]) != m:
            return (
                f"{at}.inputs[0].num has {len(inputs[0]['num'])} coefficients; structure.m is {m}"
            )
        for i, inp in enumerate(inputs):
            if len(inp["std_num"]) != len(inp["num"]):
                k, got = len(inp["num"]), len(inp["std_num"])
                return f"{at}.inputs[{i}].std_num has {got} values for {k} coefficients"
            if len(inp["num"]) > n + 1:
                return (
                    f"{at}.inputs[{i}].num has {len(inp['num'])} coefficients; structure.n is {n}"
                )
    sel = doc["selected"]
    if sel is not None and sel not in doc["estimates"]:
        shown = ", ".join(doc["estimates"]) or "none"
        return f"selected is {sel!r}, which is not among the estimates ({shown})"
    model = doc["model"]
    if model is not None:
        coefficients = [
            ("model.num", model.get("num") or []),
            ("model.den", model.get("den") or []),
        ]
        coefficients += [
            (f"model.inputs[{i}].num", v["num"]) for i, v in enumerate(model.get("inputs") or [])
        ]
        big = _too_big(coefficients)
        if big:
            return big
        if len(model.get("den") or [None] * (n + 1)) != n + 1:
            return f"model.den has {len(model['den'])} coefficients; structure.n + 1 is {n + 1}"
        if len(model.get("inputs") or []) > MAX_INPUTS:
            return f"model.inputs has {len(model['inputs'])} inputs; at most {MAX_INPUTS}"
    fr = doc.get("frequency_response")
    if fr is not None:
        lo, hi = fr["band"]
        if not 0 < lo < hi:
            return f"frequency_response.band must be 0 < lo < hi, got [{lo!r}, {hi!r}]"
        k = len(fr["omega"])
        for method, r in fr["methods"].items():
            for key, v in r.items():
                if isinstance(v, list) and len(v) != k:
                    at = f"frequency_response.methods.{method}.{key}"
                    return f"{at} has {len(v)} values for the {k} of frequency_response.omega"
        for part in ("data", "truth"):
            d = fr.get(part) or {}
            sizes = {key: len(v) for key, v in d.items() if isinstance(v, list)}
            want = sizes.get("omega", k)
            for key, size in sizes.items():
                if size != want:
                    return (
                        f"frequency_response.{part}.{key} has {size} values; its omega has {want}"
                    )
    return None


def run_logs(doc: FitRecord) -> tuple[list[str], list[str]]:
    """The logs a run was fitted (and validated) on, by path and by SHA-256, as its fit.json
    records them: a command reading the run may write onto none of them.

    Parameters
    ----------
    doc : FitRecord
        A run's record.

    Returns
    -------
    list of str, list of str
        The paths (as recorded; a relative one is relative to where the fit ran) and the
        digests.
    """
    parts = [doc.input, doc.validation]
    paths = [p.path for p in parts if p is not None and p.path]
    digests = [p.sha256 for p in parts if p is not None and p.sha256 is not None]
    return paths, digests
