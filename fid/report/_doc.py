"""What a run's record says, read for the reports: parameter rows, α, validation, residual
tests, sampling and the order table.

Every reader takes the run's :class:`~fid.record.FitRecord`; a section an older fid did not
write (validation, residual tests, the α and order searches, sampling) is None there and reads
as its default, so a run directory written by an older fid still reports.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..record import AlphaRecord, EstimateRecord, FitRecord, MetricsResidualTest, OrderRow

__all__ = [
    "rounded",
    "estimated_levels",
    "level_of",
    "recursive_method",
    "ORDER_COLUMNS",
    "alpha_estimated",
    "alpha_info",
    "alpha_text",
    "alpha_warning",
    "SEARCHES",
    "search_info",
    "search_text",
    "search_warning",
    "has_residual_tests",
    "initial_state_text",
    "is_chosen",
    "knows_validation",
    "method_columns",
    "order_columns",
    "contribution_series",
    "direct_term_text",
    "m_text",
    "extra_input_params",
    "extra_input_series",
    "input_names",
    "param_key",
    "param_rows",
    "residual_summary",
    "residual_verdict",
    "sampling_note",
    "tested_input",
    "validated",
    "validation_text",
    "x0_estimated",
]


def _fmt(x, digits=4):
    if x is None or isinstance(x, bool) or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}"


def rounded(values, digits: int = 5) -> list:
    """Coefficients rounded as the reports print them (a null one stays None)."""
    return [None if v is None else round(v, digits) for v in values or ()]


def _pm(v, s, digits=4):
    return _fmt(v, digits) if s is None else f"{_fmt(v, digits)} ± {_fmt(s, 2)}"


def _model_inputs(doc: FitRecord) -> tuple:
    return doc.model.inputs if doc.model is not None else ()


def m_text(doc: FitRecord) -> str:
    """m, or one m per input (``2,1``) when there are several, with :func:`direct_term_text`."""
    inputs = _model_inputs(doc)
    ms = [str(len(i.num)) for i in inputs] if len(inputs) > 1 else []
    return (",".join(ms) or str(doc.structure.m)) + direct_term_text(doc)


def direct_term_text(doc: FitRecord) -> str:
    """`` (a direct term: m = n + 1)`` when the model is biproper (with several inputs, the
    inputs that have one), else ``""``: what the reports add after m."""
    st = doc.structure
    n = st.n
    inputs = _model_inputs(doc)
    if len(inputs) > 1:
        names = [i.name for i in inputs if len(i.num) == n + 1]
        return f" (a direct term: m = n + 1 for {', '.join(names)})" if names else ""
    return " (a direct term: m = n + 1)" if st.m == n + 1 else ""


def recursive_method(doc: FitRecord) -> str | None:
    """The method whose θ̂(t) trajectory signals.parquet holds (``theta_*`` columns): the one
    whose estimate records its recursion's settings (``forgetting``), else None."""
    return next((m for m, e in doc.estimates.items() if e.recursive), None)


def param_rows(doc: FitRecord) -> list[dict]:
    """One row per (method, parameter): estimate, std, truth when known."""
    truth = doc.truth or {}
    rows = []
    for method, est in doc.estimates.items():
        # each estimate's own n and m: a log of a joint run holds its own fits beside the
        # common model, each of its own order search's structure
        n, m = len(est.a), len(est.b)
        names = [f"a{i + 1}" for i in range(n)] + [f"b{j + 1}" for j in range(m)]
        vals = est.a + est.b
        stds = (est.std_a or (None,) * n) + (est.std_b or (None,) * m)
        for name, v, s in zip(names, vals, stds, strict=True):
            rows.append(
                {"method": method, "name": name, "value": v, "std": s, "truth": truth.get(name)}
            )
        for name, v, s in extra_input_params(est):
            rows.append(
                {"method": method, "name": name, "value": v, "std": s, "truth": truth.get(name)}
            )
    return rows


def extra_input_params(est: EstimateRecord) -> list[tuple[str, float | None, float | None]]:
    """(name, value, std) of the numerators of the second, third … inputs of a fit.json
    estimate (``b{j}_u{i}``, the θ names; docs/several-inputs.md); [] for one input."""
    out = []
    for i, inp in enumerate(est.inputs[1:], start=2):
        std = inp.std_num or (None,) * len(inp.num)
        for j, (v, s) in enumerate(zip(inp.num, std, strict=True), start=1):
            out.append((f"b{j}_u{i}", v, s))
    return out


def input_names(doc: FitRecord) -> list[str]:
    """Every input's name, in order (fit.json ``model.inputs``; one ``u`` for an older run)."""
    first = doc.input.columns.get("u") or "u"
    return [i.name for i in _model_inputs(doc)] or [str(first)]


def tested_input(doc: FitRecord) -> str:
    """The input the selected estimate's residuals were tested against: ``u`` with one input,
    the first input's name with several (fit.json's ``residual_test.input``; from
    ``model.inputs`` for a run written before it was recorded)."""
    est = doc.estimate
    rt = est.residual_test if est is not None else None
    if rt is not None and rt.input:
        return rt.input
    names = input_names(doc)
    return names[0] if len(names) > 1 else "u"


def extra_input_series(doc: FitRecord, cols: dict) -> list[tuple[str, str]]:
    """(label, signals column) of the second, third … inputs (``u2`` …) of a several-input run."""
    names = input_names(doc)
    return [
        (names[i - 1] if i <= len(names) else f"u{i}", f"u{i}")
        for i in range(2, 1 + len(names))
        if f"u{i}" in cols
    ]


def contribution_series(doc: FitRecord, cols: dict) -> list[tuple[str, str]]:
    """(label, signals column) of each input's share N_i/D u_i of the selected model's ŷ (a
    several-input run; [] otherwise)."""
    sel = doc.selected
    if not sel:
        return []
    col = sel.replace("-", "_")
    names = input_names(doc)
    return [
        (f"N{i}/D · {name} ({sel})", f"y_u{i}_{col}")
        for i, name in enumerate(names, start=1)
        if f"y_u{i}_{col}" in cols
    ]


def param_key(name: str) -> tuple:
    """Sort key of parameter names: a1…an, b1…bm, then b1_u2 … (input by input)."""
    head, _, inp = name.partition("_u")
    return (head[0], int(inp or 1), int(head[1:]))


# --- the fields added with validation, residual tests and the searches ---------------------


def alpha_info(doc: FitRecord) -> AlphaRecord:
    """``doc.alpha``, or the given α of an older fit.json."""
    from ..record import AlphaRecord

    return doc.alpha or AlphaRecord(mode="given", estimate=doc.structure.alpha)


#: the searched quantities whose profile the reports show: fit.json key → (symbol, unit)
SEARCHES = {"alpha": ("α", ""), "delay": ("τ", " s")}


def search_info(doc: FitRecord, key: str = "alpha") -> AlphaRecord:
    """The record of a searched quantity of :data:`SEARCHES` (``alpha``, ``delay``), or its
    given value (a fit.json without the key: α from the structure, no dead time)."""
    from ..record import DelayRecord

    if key == "alpha":
        return alpha_info(doc)
    return doc.delay or DelayRecord(mode="given", estimate=0.0)


def alpha_estimated(doc: FitRecord) -> bool:
    """Whether α was estimated (``--alpha auto``, or a method that refines α, like oe)."""
    return alpha_info(doc).mode == "auto" or any(
        e.std_alpha is not None for e in doc.estimates.values()
    )


def x0_estimated(doc: FitRecord) -> bool:
    return any(e.x0 is not None for e in doc.estimates.values())


def validated(doc: FitRecord) -> bool:
    return doc.validation is not None or any(
        e.validation_fit_percent is not None for e in doc.estimates.values()
    )


def has_residual_tests(doc: FitRecord) -> bool:
    return any(e.residual_test for e in doc.estimates.values())


def knows_validation(doc: FitRecord) -> bool:
    """Whether the fit.json records validation at all (older ones do not)."""
    return "validation" not in doc.absent or validated(doc) or has_residual_tests(doc)


def residual_verdict(est: EstimateRecord | None) -> str:
    """'pass', 'FAIL' (with what failed) or '—' for one estimate's residual test."""
    rt = est.residual_test if est is not None else None
    if not rt:
        return "—"
    if rt.passed:
        return "pass"
    checks = (("white", rt.white), ("independent", rt.independent))
    failed = [w for w, ok in checks if not ok]
    return "FAIL" + (f" (not {' nor '.join(failed)})" if failed else "")


def _x0_cell(est: EstimateRecord, compact: bool = False) -> str:
    x0 = est.x0
    if x0 is None:
        return "—"
    if compact:
        return ", ".join(_fmt(v, 3) for v in x0)
    std = est.std_x0 or (None,) * len(x0)
    return ", ".join(_pm(v, s, 3) for v, s in zip(x0, std, strict=False))


def level_of(e: EstimateRecord, k: str) -> tuple[Any, Any]:
    """(value, std) of rest level ``k`` in estimate ``e``: ``y0``, ``u0`` (the first input's)
    or ``u0_u{i}`` (input i's, from ``inputs[i−1]``); std None where it was not estimated."""
    if k == "y0":
        return e.y0, e.std_y0
    if k == "u0":
        return e.u0, e.std_u0
    i = int(k.rsplit("_u", 1)[1]) - 1
    if i >= len(e.inputs):
        return None, None
    return e.inputs[i].u0, e.inputs[i].std_u0


def estimated_levels(doc: FitRecord) -> list[str]:
    """The rest levels some estimate estimated, in the order y0, u0, u0_u2 …"""
    k = max((len(e.inputs) for e in doc.estimates.values()), default=1)
    names = ["y0", "u0", *(f"u0_u{i}" for i in range(2, k + 1))]
    return [n for n in names if any(level_of(e, n)[1] is not None for e in doc.estimates.values())]


def _level_cell(k: str) -> Callable[[EstimateRecord], str]:
    def cell(e: EstimateRecord) -> str:
        v, s = level_of(e, k)
        return "—" if s is None else _pm(v, s, 5)

    return cell


def method_columns(
    doc: FitRecord, compact: bool = False
) -> list[tuple[str, Callable[[EstimateRecord], str]]]:
    """The per-method columns that follow the parameters and fit %, as (header, cell(est))
    pairs, only those that apply to this run: validation fit %, α, x(0), residual test.
    ``compact`` (the terminal): x(0) without std, the residual verdict without its reason."""
    cols: list[tuple[str, Callable[[EstimateRecord], str]]] = []
    if validated(doc):
        cols.append(("val. fit %", lambda e: _fmt(e.validation_fit_percent)))
    if alpha_estimated(doc):
        cols.append(("α", lambda e: _pm(e.alpha, e.std_alpha)))
    if x0_estimated(doc):
        cols.append(("x(0)", lambda e: _x0_cell(e, compact)))
    for lvl in estimated_levels(doc):  # estimated rest levels (--y0/--u0 estimate)
        cols.append((lvl, _level_cell(lvl)))
    if has_residual_tests(doc):
        cols.append(
            (
                "resid." if compact else "residuals",
                lambda e: residual_verdict(e).split(" ")[0] if compact else residual_verdict(e),
            )
        )
    return cols


def alpha_text(doc: FitRecord) -> str | None:
    """One line on the α search (``--alpha auto``), None when α was given."""
    return search_text(doc, "alpha")


def search_text(doc: FitRecord, key: str = "alpha") -> str | None:
    """One line on the search of ``key`` (``alpha``: ``--alpha auto``, ``delay``: ``--delay
    auto``), None when the quantity was given."""
    a = search_info(doc, key)
    if a.mode != "auto":
        return None
    sym, unit = SEARCHES[key]
    digits, cf = (5, ".4f") if key == "alpha" else (5, ".5g")
    txt = f"{sym}̂ = {_pm(a.estimate, a.std, digits)}{unit}"
    ci = a.ci95
    if ci and ci[0] is not None and ci[1] is not None:
        txt += f" (95 % interval [{ci[0]:{cf}}, {ci[1]:{cf}}]{unit})"
    if a.corr_a1 is not None:
        txt += f", corr({sym}, a1) = {a.corr_a1:.3f}"
    if a.evaluations is not None:
        txt += f", {a.evaluations} evaluations"
    return txt


def initial_state_text(doc: FitRecord) -> str | None:
    """One line on x(0) (``--ic``) and the rest levels, None for an older fit.json."""
    from ..record import LevelRecord

    ic = doc.initial_state
    if not ic:
        return None
    if ic.mode == "past":  # a joint fit's --past: the held input before t0 stands for x(0)
        return f"x(0) not estimated: {ic.note} (--past)"
    txt = f"x(0) {'estimated' if ic.estimated else 'not estimated'} (--ic {ic.mode}"
    txt += f": {ic.note.split(': ', 1)[-1]})" if ic.mode == "auto" else ")"
    op = doc.operating_point
    parts = []
    none = LevelRecord(mode="")
    levels = [("u0", (op.u0 if op else None) or none)]
    for i, lvl in enumerate(op.u0_inputs[1:] if op else (), start=2):  # several inputs
        levels.append((f"u0_u{i}", lvl))
    for k, lvl in [*levels, ("y0", (op.y0 if op else None) or none)]:
        if lvl.mode == "estimate":
            parts.append(f"{k} estimated")
        elif lvl.mode == "first" or lvl.value:
            parts.append(f"{k} = {_fmt(lvl.value, 6)} ({lvl.mode})")
    if parts:
        txt += "; rest levels " + ", ".join(parts)
    return txt


def alpha_warning(doc: FitRecord) -> str | None:
    return search_warning(doc, "alpha")


def search_warning(doc: FitRecord, key: str = "alpha") -> str | None:
    """The warning of a search of ``key`` that hit a bound of its range, else None."""
    a = search_info(doc, key)
    if a.mode == "auto" and a.hit_bound:
        sym = SEARCHES[key][0]
        return (
            f"the {sym} search hit the {a.hit_bound} bound of its range: {sym}̂ may lie "
            "outside it, and its std is not meaningful"
        )
    return None


def validation_text(doc: FitRecord, code=lambda s: f"`{s}`") -> str:
    """What the validation fit % and the residual test were computed on."""
    v = doc.validation
    if not v:
        return (
            "no held-out data: fit % and the residual test are on the estimation data "
            "(fid fit --validate FRACTION or --validate-data LOG to hold data out)"
        )
    if v.kind == "fraction":
        frac = v.fraction
        return (
            f"the last {_fmt(100 * frac if frac is not None else None)} % of the record held out: "
            f"{v.n_validation} samples from t = {_fmt(v.t_start, 6)} s for validation, the "
            f"first {v.n_estimation} for estimation"
        )
    sha = v.sha256 or ""
    txt = (
        f"a separate log {code(v.path)} ({v.n_validation} samples"
        + (f", sha256 {sha[:12]}…" if sha else "")
        + f") for validation, all {v.n_estimation} samples of the input for estimation"
    )
    if v.note:
        txt += f"; {v.note}"
    return txt


def residual_summary(doc: FitRecord) -> tuple[str | None, MetricsResidualTest] | None:
    """(method, metrics.residual_test) of the selected estimate, or None (the method is None
    when the fit.json names no selected estimate)."""
    from ..record import MetricsResidualTest

    mt = doc.metrics.residual_test if doc.metrics is not None else None
    sel = doc.selected
    if mt:
        return sel, mt
    est = doc.estimate
    rt = est.residual_test if est is not None else None
    if rt:
        return sel, MetricsResidualTest(
            passed=rt.passed,
            white=rt.white,
            independent=rt.independent,
            on="validation" if doc.validation else "estimation",
            summary=rt.summary or "",
        )
    return None


def sampling_note(doc: FitRecord) -> str | None:
    s = doc.sampling
    if s is None or s.uniform:
        return None
    return s.note or "the log is not uniformly sampled"


ORDER_COLUMNS = (  # (header, key of structure_search.table rows, number format)
    ("n", "n", None),
    ("m", "m", None),
    ("α", "alpha", ".5g"),
    ("p", "p", None),
    ("fit %", "fit_percent", ".3f"),
    ("val. fit %", "validation_fit_percent", ".3f"),
    ("σ²", "sigma2", ".4g"),
    ("AIC", "aic", ".1f"),
    ("BIC", "bic", ".1f"),
    ("stable", "stable", None),
    ("converged", "converged", None),
    ("note", "note", None),
)


def order_columns(row: OrderRow) -> list[str]:
    """The cells of one row of the order-search table (headers in ORDER_COLUMNS)."""
    out = []
    for _, key, spec in ORDER_COLUMNS:
        v = getattr(row, key)
        if isinstance(v, bool):
            out.append("yes" if v else "no")
        elif spec is None:
            out.append("" if v is None else str(v))
        elif isinstance(v, int | float) and math.isfinite(v):
            out.append(format(v, spec))
        else:
            out.append("—")
    return out


def is_chosen(doc: FitRecord, row: OrderRow) -> bool:
    ss = doc.structure_search
    ch = ss.chosen if ss is not None else {}
    return (row.n, row.m) == (ch.get("n"), ch.get("m"))
