"""What a fit.json dict says, read for the reports: parameter rows, α, validation, residual
tests, sampling and the order table.

Every reader takes a fit.json dict and reads the keys added after ``fid.fit/1`` first appeared
(validation, residual tests, the α and order searches, sampling) with defaults, so a run
directory written by an older fid still reports.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

__all__ = [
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


def _pm(v, s, digits=4):
    return _fmt(v, digits) if s is None else f"{_fmt(v, digits)} ± {_fmt(s, 2)}"


def m_text(doc: dict) -> str:
    """m, or one m per input (``2,1``) when there are several, with :func:`direct_term_text`."""
    inputs = (doc.get("model") or {}).get("inputs") or []
    ms = [str(len(i.get("num") or [])) for i in inputs] if len(inputs) > 1 else []
    return (",".join(ms) or str(doc["structure"]["m"])) + direct_term_text(doc)


def direct_term_text(doc: dict) -> str:
    """`` (a direct term: m = n + 1)`` when the model is biproper (with several inputs, the
    inputs that have one), else ``""``: what the reports add after m."""
    st = doc.get("structure") or {}
    n = st.get("n")
    if n is None:
        return ""
    inputs = (doc.get("model") or {}).get("inputs") or []
    if len(inputs) > 1:
        names = [str(i.get("name")) for i in inputs if len(i.get("num") or []) == n + 1]
        return f" (a direct term: m = n + 1 for {', '.join(names)})" if names else ""
    return " (a direct term: m = n + 1)" if st.get("m") == n + 1 else ""


def recursive_method(doc: dict) -> str | None:
    """The method whose θ̂(t) trajectory signals.parquet holds (``theta_*`` columns): the one
    whose estimate records its recursion's settings (``forgetting``), else None."""
    return next((m for m, e in doc.get("estimates", {}).items() if "forgetting" in e), None)


def param_rows(doc: dict) -> list[dict]:
    """One row per (method, parameter): estimate, std, truth when known."""
    st = doc["structure"]
    names = [f"a{i + 1}" for i in range(st["n"])] + [f"b{j + 1}" for j in range(st["m"])]
    truth = doc.get("truth") or {}
    rows = []
    for method, est in doc["estimates"].items():
        vals = est["a"] + est["b"]
        stds = (est["std_a"] or [None] * st["n"]) + (est["std_b"] or [None] * st["m"])
        for name, v, s in zip(names, vals, stds, strict=True):
            rows.append(
                {"method": method, "name": name, "value": v, "std": s, "truth": truth.get(name)}
            )
        for name, v, s in extra_input_params(est):
            rows.append(
                {"method": method, "name": name, "value": v, "std": s, "truth": truth.get(name)}
            )
    return rows


def extra_input_params(est: dict) -> list[tuple[str, float | None, float | None]]:
    """(name, value, std) of the numerators of the second, third … inputs of a fit.json
    estimate (``b{j}_u{i}``, the θ names; docs/several-inputs.md); [] for one input."""
    out = []
    for i, inp in enumerate((est.get("inputs") or [])[1:], start=2):
        std = inp.get("std_num") or [None] * len(inp["num"])
        for j, (v, s) in enumerate(zip(inp["num"], std, strict=True), start=1):
            out.append((f"b{j}_u{i}", v, s))
    return out


def input_names(doc: dict) -> list[str]:
    """Every input's name, in order (fit.json ``model.inputs``; one ``u`` for an older run)."""
    inputs = (doc.get("model") or {}).get("inputs") or []
    first = ((doc.get("input") or {}).get("columns") or {}).get("u") or "u"
    return [str(i.get("name")) for i in inputs] or [str(first)]


def tested_input(doc: dict) -> str:
    """The input the selected estimate's residuals were tested against: ``u`` with one input,
    the first input's name with several (fit.json's ``residual_test.input``; from
    ``model.inputs`` for a run written before it was recorded)."""
    sel = doc.get("selected")
    rt = ((doc.get("estimates") or {}).get(sel) or {}).get("residual_test") or {}
    if rt.get("input"):
        return str(rt["input"])
    names = input_names(doc)
    return names[0] if len(names) > 1 else "u"


def extra_input_series(doc: dict, cols: dict) -> list[tuple[str, str]]:
    """(label, signals column) of the second, third … inputs (``u2`` …) of a several-input run."""
    names = input_names(doc)
    return [
        (names[i - 1] if i <= len(names) else f"u{i}", f"u{i}")
        for i in range(2, 1 + len(names))
        if f"u{i}" in cols
    ]


def contribution_series(doc: dict, cols: dict) -> list[tuple[str, str]]:
    """(label, signals column) of each input's share N_i/D u_i of the selected model's ŷ (a
    several-input run; [] otherwise)."""
    sel = doc.get("selected")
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


def alpha_info(doc: dict) -> dict:
    """``doc["alpha"]``, or the given α of an older fit.json."""
    return doc.get("alpha") or {"mode": "given", "estimate": doc["structure"]["alpha"]}


#: the searched quantities whose profile the reports show: fit.json key → (symbol, unit)
SEARCHES = {"alpha": ("α", ""), "delay": ("τ", " s")}


def search_info(doc: dict, key: str = "alpha") -> dict:
    """``doc[key]`` of a searched quantity of :data:`SEARCHES` (``alpha``, ``delay``), or
    its given value (a fit.json without the key: α from the structure, no dead time)."""
    if key == "alpha":
        return alpha_info(doc)
    return doc.get(key) or {"mode": "given", "estimate": 0.0}


def alpha_estimated(doc: dict) -> bool:
    """Whether α was estimated (``--alpha auto``, or a method that refines α, like oe)."""
    return alpha_info(doc).get("mode") == "auto" or any(
        e.get("std_alpha") is not None for e in doc["estimates"].values()
    )


def x0_estimated(doc: dict) -> bool:
    return any(e.get("x0") is not None for e in doc["estimates"].values())


def validated(doc: dict) -> bool:
    return bool(doc.get("validation")) or any(
        e.get("validation_fit_percent") is not None for e in doc["estimates"].values()
    )


def has_residual_tests(doc: dict) -> bool:
    return any(e.get("residual_test") for e in doc["estimates"].values())


def knows_validation(doc: dict) -> bool:
    """Whether the fit.json records validation at all (older ones do not)."""
    return "validation" in doc or validated(doc) or has_residual_tests(doc)


def residual_verdict(est: dict | None) -> str:
    """'pass', 'FAIL' (with what failed) or '—' for one estimate's residual test."""
    rt = (est or {}).get("residual_test")
    if not rt:
        return "—"
    if rt.get("passed"):
        return "pass"
    checks = (("white", rt.get("white")), ("independent", rt.get("independent")))
    failed = [w for w, ok in checks if not ok]
    return "FAIL" + (f" (not {' nor '.join(failed)})" if failed else "")


def _x0_cell(est: dict, compact: bool = False) -> str:
    x0 = est.get("x0")
    if x0 is None:
        return "—"
    if compact:
        return ", ".join(_fmt(v, 3) for v in x0)
    std = est.get("std_x0") or [None] * len(x0)
    return ", ".join(_pm(v, s, 3) for v, s in zip(x0, std, strict=False))


def level_of(e: dict, k: str) -> tuple[Any, Any]:
    """(value, std) of rest level ``k`` in estimate ``e``: ``y0``, ``u0`` (the first input's)
    or ``u0_u{i}`` (input i's, from ``inputs[i−1]``); std None where it was not estimated."""
    if k in ("y0", "u0"):
        return e.get(k), e.get(f"std_{k}")
    i = int(k.rsplit("_u", 1)[1]) - 1
    inputs = e.get("inputs") or []
    entry = inputs[i] if i < len(inputs) else {}
    return entry.get("u0"), entry.get("std_u0")


def estimated_levels(doc: dict) -> list[str]:
    """The rest levels some estimate estimated, in the order y0, u0, u0_u2 …"""
    k = max((len(e.get("inputs") or []) for e in doc["estimates"].values()), default=1)
    names = ["y0", "u0", *(f"u0_u{i}" for i in range(2, k + 1))]
    return [
        n for n in names if any(level_of(e, n)[1] is not None for e in doc["estimates"].values())
    ]


def _level_cell(k: str) -> Callable[[dict], str]:
    def cell(e: dict) -> str:
        v, s = level_of(e, k)
        return "—" if s is None else _pm(v, s, 5)

    return cell


def method_columns(doc: dict, compact: bool = False) -> list[tuple[str, Callable[[dict], str]]]:
    """The per-method columns that follow the parameters and fit %, as (header, cell(est))
    pairs, only those that apply to this run: validation fit %, α, x(0), residual test.
    ``compact`` (the terminal): x(0) without std, the residual verdict without its reason."""
    cols: list[tuple[str, Callable[[dict], str]]] = []
    if validated(doc):
        cols.append(("val. fit %", lambda e: _fmt(e.get("validation_fit_percent"))))
    if alpha_estimated(doc):
        cols.append(("α", lambda e: _pm(e.get("alpha"), e.get("std_alpha"))))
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


def alpha_text(doc: dict) -> str | None:
    """One line on the α search (``--alpha auto``), None when α was given."""
    return search_text(doc, "alpha")


def search_text(doc: dict, key: str = "alpha") -> str | None:
    """One line on the search of ``key`` (``alpha``: ``--alpha auto``, ``delay``: ``--delay
    auto``), None when the quantity was given."""
    a = search_info(doc, key)
    if a.get("mode") != "auto":
        return None
    sym, unit = SEARCHES[key]
    digits, cf = (5, ".4f") if key == "alpha" else (5, ".5g")
    txt = f"{sym}̂ = {_pm(a.get('estimate'), a.get('std'), digits)}{unit}"
    ci = a.get("ci95")
    if ci:
        txt += f" (95 % interval [{ci[0]:{cf}}, {ci[1]:{cf}}]{unit})"
    if a.get("corr_a1") is not None:
        txt += f", corr({sym}, a1) = {a['corr_a1']:.3f}"
    if a.get("evaluations") is not None:
        txt += f", {a['evaluations']} evaluations"
    return txt


def initial_state_text(doc: dict) -> str | None:
    """One line on x(0) (``--ic``) and the rest levels, None for an older fit.json."""
    ic = doc.get("initial_state")
    if not ic:
        return None
    txt = f"x(0) {'estimated' if ic.get('estimated') else 'not estimated'} (--ic {ic['mode']}"
    txt += f": {ic['note'].split(': ', 1)[-1]})" if ic.get("mode") == "auto" else ")"
    op = doc.get("operating_point") or {}
    parts = []
    levels = [("u0", op.get("u0") or {})]
    for i, lvl in enumerate((op.get("u0_inputs") or [])[1:], start=2):  # several inputs
        levels.append((f"u0_u{i}", {"mode": "value", **lvl}))
    for k, lvl in [*levels, ("y0", op.get("y0") or {})]:
        if lvl.get("mode") == "estimate":
            parts.append(f"{k} estimated")
        elif lvl.get("mode") == "first" or lvl.get("value"):
            parts.append(f"{k} = {_fmt(lvl.get('value'), 6)} ({lvl.get('mode')})")
    if parts:
        txt += "; rest levels " + ", ".join(parts)
    return txt


def alpha_warning(doc: dict) -> str | None:
    return search_warning(doc, "alpha")


def search_warning(doc: dict, key: str = "alpha") -> str | None:
    """The warning of a search of ``key`` that hit a bound of its range, else None."""
    a = search_info(doc, key)
    if a.get("mode") == "auto" and a.get("hit_bound"):
        sym = SEARCHES[key][0]
        return (
            f"the {sym} search hit the {a['hit_bound']} bound of its range: {sym}̂ may lie "
            "outside it, and its std is not meaningful"
        )
    return None


def validation_text(doc: dict, code=lambda s: f"`{s}`") -> str:
    """What the validation fit % and the residual test were computed on."""
    v = doc.get("validation")
    if not v:
        return (
            "no held-out data: fit % and the residual test are on the estimation data "
            "(fid fit --validate FRACTION or --validate-data LOG to hold data out)"
        )
    if v.get("kind") == "fraction":
        frac = v.get("fraction")
        t0 = v.get("t_start")
        return (
            f"the last {_fmt(100 * frac if frac is not None else None)} % of the record held out: "
            f"{v.get('n_validation')} samples from t = {_fmt(t0, 6)} s for validation, the "
            f"first {v.get('n_estimation')} for estimation"
        )
    sha = v.get("sha256") or ""
    txt = (
        f"a separate log {code(v.get('path'))} ({v.get('n_validation')} samples"
        + (f", sha256 {sha[:12]}…" if sha else "")
        + f") for validation, all {v.get('n_estimation')} samples of the input for estimation"
    )
    if v.get("note"):
        txt += f"; {v['note']}"
    return txt


def residual_summary(doc: dict) -> tuple[str | None, dict] | None:
    """(method, metrics.residual_test) of the selected estimate, or None (the method is None
    when the fit.json names no selected estimate)."""
    mt = (doc.get("metrics") or {}).get("residual_test")
    sel = doc.get("selected")
    if mt:
        return sel, mt
    est = doc["estimates"].get(sel) if sel else None
    rt = (est or {}).get("residual_test")
    if rt:
        return sel, {
            "passed": rt.get("passed"),
            "white": rt.get("white"),
            "independent": rt.get("independent"),
            "on": "validation" if doc.get("validation") else "estimation",
            "summary": rt.get("summary", ""),
        }
    return None


def sampling_note(doc: dict) -> str | None:
    s = doc.get("sampling") or {}
    if s.get("uniform", True):
        return None
    return s.get("note") or "the log is not uniformly sampled"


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


def order_columns(row: dict) -> list[str]:
    """The cells of one row of the order-search table (headers in ORDER_COLUMNS)."""
    out = []
    for _, key, spec in ORDER_COLUMNS:
        v = row.get(key)
        if isinstance(v, bool):
            out.append("yes" if v else "no")
        elif spec is None:
            out.append("" if v is None else str(v))
        elif isinstance(v, int | float) and math.isfinite(v):
            out.append(format(v, spec))
        else:
            out.append("—")
    return out


def is_chosen(doc: dict, row: dict) -> bool:
    ch = (doc.get("structure_search") or {}).get("chosen") or {}
    return (row.get("n"), row.get("m")) == (ch.get("n"), ch.get("m"))
