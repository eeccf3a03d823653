"""The estimates table for the terminal: numbers never cut, a fixed number of significant
digits per column, split into several tables side by side when too wide.

rich cuts a cell that does not fit (``0.97…``) and 80 columns is its width whenever stdout is a
pipe or a CI log. Here each cell is laid out first: an estimate is its value with ``± std`` on a
second line, every column keeps its widest cell, and the columns after ``method`` are grouped
into as many tables as the width needs, each repeating the method column.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ._doc import (
    alpha_estimated,
    estimated_levels,
    has_residual_tests,
    level_of,
    param_key,
    param_rows,
    residual_verdict,
    validated,
)

if TYPE_CHECKING:
    from ..record import FitRecord

__all__ = ["estimate_table_rows", "format_sig", "split_columns"]

VALUE_DIGITS, STD_DIGITS = 4, 2


def format_sig(x, digits: int) -> str:
    """``x`` with ``digits`` significant digits, trailing zeros kept (1.000, 0.00040); — when
    missing or not finite."""
    if x is None or isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
        return "—"
    if x == 0:
        return "0"
    text = f"{x:#.{digits}g}"
    return text.rstrip(".") if "e" not in text else text


def _pm(v, s) -> str:
    text = format_sig(v, VALUE_DIGITS)
    return text if s is None else f"{text}\n± {format_sig(s, STD_DIGITS)}"


def estimate_table_rows(doc: FitRecord) -> tuple[list[str], list[list[str]], set[int]]:
    """(headers, rows of cell texts, indexes of the rows that are the selected estimate)."""
    rows = param_rows(doc)
    names = sorted({r["name"] for r in rows}, key=param_key)
    heads = ["method", *names, "fit %"]
    alpha = alpha_estimated(doc)
    x0_len = max((len(e.x0 or []) for e in doc.estimates.values()), default=0)
    if validated(doc):
        heads.append("val. fit %")
    if alpha:
        heads.append("α")
    heads += [f"x{i + 1}(0)" for i in range(x0_len)]
    levels = estimated_levels(doc)
    heads += levels
    resid = has_residual_tests(doc)
    if resid:
        heads.append("resid.")
    truth = doc.truth or {}
    out, selected = [], set()
    if truth:
        row = ["truth", *[format_sig(truth.get(n), VALUE_DIGITS) for n in names], ""]
        if validated(doc):
            row.append("")
        if alpha:
            row.append(format_sig(truth.get("alpha"), VALUE_DIGITS))
        x0 = truth.get("x0") or []
        row += [format_sig(x0[i], VALUE_DIGITS) if i < len(x0) else "" for i in range(x0_len)]
        row += [""] * len(levels)
        if resid:
            row.append("")
        out.append(row)
    for method, est in doc.estimates.items():
        row = [method + (" *" if method == doc.selected else "")]
        row += [_pm(r["value"], r["std"]) for r in rows if r["method"] == method]
        row.append(format_sig(est.fit_percent, VALUE_DIGITS))
        if validated(doc):
            row.append(format_sig(est.validation_fit_percent, VALUE_DIGITS))
        if alpha:
            row.append(_pm(est.alpha, est.std_alpha))
        x0 = est.x0 or []
        sx = est.std_x0 or [None] * len(x0)
        row += [_pm(x0[i], sx[i]) if i < len(x0) else "—" for i in range(x0_len)]
        row += [_pm(*level_of(est, k)) if level_of(est, k)[1] is not None else "—" for k in levels]
        if resid:
            row.append(residual_verdict(est).split(" ")[0])
        if method == doc.selected:
            selected.add(len(out))
        out.append(row)
    return heads, out, selected


def _width(head: str, cells: list[str]) -> int:
    return max(len(line) for text in [head, *cells] for line in text.split("\n"))


def split_columns(heads: list[str], rows: list[list[str]], width: int) -> list[list[int]]:
    """Groups of column indexes, each with column 0 first, whose box table fits ``width``
    (rich's box: a border, then each column's text plus one space each side and a border)."""
    widths = [_width(h, [r[i] for r in rows]) for i, h in enumerate(heads)]
    groups, current = [], [0]
    used = 1 + widths[0] + 3
    for i in range(1, len(heads)):
        if len(current) > 1 and used + widths[i] + 3 > width:
            groups.append(current)
            current, used = [0], 1 + widths[0] + 3
        current.append(i)
        used += widths[i] + 3
    groups.append(current)
    return groups
