"""The run summary as rows, markdown and a rich table — shared by every report.

Every reader here takes a fit.json dict and reads the keys added after ``fid.fit/1`` first
appeared (validation, residual tests, the α and order searches, sampling) with defaults, so a
run directory written by an older fid still reports.
"""

from __future__ import annotations

import math

__all__ = [
    "ORDER_COLUMNS",
    "alpha_estimated",
    "alpha_info",
    "alpha_warning",
    "is_chosen",
    "knows_validation",
    "residual_summary",
    "validated",
    "alpha_text",
    "method_columns",
    "order_columns",
    "param_rows",
    "print_summary",
    "residual_verdict",
    "sampling_note",
    "summary_markdown",
    "validation_text",
]


def _fmt(x, digits=4):
    if x is None or isinstance(x, bool) or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}"


def _pm(v, s, digits=4):
    return _fmt(v, digits) if s is None else f"{_fmt(v, digits)} ± {_fmt(s, 2)}"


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
    return rows


# --- the fields added with validation, residual tests and the searches ---------------------


def alpha_info(doc: dict) -> dict:
    """``doc["alpha"]``, or the given α of an older fit.json."""
    return doc.get("alpha") or {"mode": "given", "estimate": doc["structure"]["alpha"]}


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


def method_columns(doc: dict, compact: bool = False) -> list[tuple[str, object]]:
    """The per-method columns that follow the parameters and fit %, as (header, cell(est))
    pairs, only those that apply to this run: validation fit %, α, x(0), residual test.
    ``compact`` (the terminal): x(0) without std, the residual verdict without its reason."""
    cols: list[tuple[str, object]] = []
    if validated(doc):
        cols.append(("val. fit %", lambda e: _fmt(e.get("validation_fit_percent"))))
    if alpha_estimated(doc):
        cols.append(("α", lambda e: _pm(e.get("alpha"), e.get("std_alpha"))))
    if x0_estimated(doc):
        cols.append(("x(0)", lambda e: _x0_cell(e, compact)))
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
    a = alpha_info(doc)
    if a.get("mode") != "auto":
        return None
    txt = f"α̂ = {_pm(a.get('estimate'), a.get('std'), 5)}"
    ci = a.get("ci95")
    if ci:
        txt += f" (95 % interval [{ci[0]:.4f}, {ci[1]:.4f}])"
    if a.get("corr_a1") is not None:
        txt += f", corr(α, a1) = {a['corr_a1']:.3f}"
    if a.get("evaluations") is not None:
        txt += f", {a['evaluations']} evaluations"
    return txt


def alpha_warning(doc: dict) -> str | None:
    a = alpha_info(doc)
    if a.get("mode") == "auto" and a.get("hit_bound"):
        return (
            f"the α search hit the {a['hit_bound']} bound of its range: α̂ may lie outside "
            "it, and its std is not meaningful"
        )
    return None


def validation_text(doc: dict) -> str:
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
        f"a separate log `{v.get('path')}` ({v.get('n_validation')} samples"
        + (f", sha256 {sha[:12]}…" if sha else "")
        + f") for validation, all {v.get('n_estimation')} samples of the input for estimation"
    )
    if v.get("note"):
        txt += f"; {v['note']}"
    return txt


def residual_summary(doc: dict) -> tuple[str, dict] | None:
    """(method, metrics.residual_test) of the selected estimate, or None."""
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


def summary_markdown(doc: dict) -> str:
    """Structure, estimates ± std, fit %, validation, residual test, searches, warnings — the
    report's text panel."""
    st = doc["structure"]
    lines = [
        "# fid run",
        "",
        f"**Input** `{doc['input']['path']}` — {doc['input']['n_samples']} samples, "
        f"dt = {_fmt(doc['input']['dt'])} s",
        "",
        f"**Structure** α = {st['alpha']:g}, n = {st['n']}, m = {st['m']}; prefilter "
        f"`{doc['prefilter']['spec']}`; u {doc['intersample']['u']}, y linear",
        "",
    ]
    note = sampling_note(doc)
    if note:
        lines += [f"**Sampling** not uniform: {note}", ""]
    if doc.get("model"):
        m = doc["model"]
        lines += [
            f"**Model** ({doc['selected']}): num = {[round(v, 5) for v in m['num']]}, "
            f"den = {[round(v, 5) for v in m['den']]}",
            "",
        ]
    rows = param_rows(doc)
    names = sorted({r["name"] for r in rows}, key=lambda s: (s[0], int(s[1:])))
    truth = doc.get("truth") or {}
    extra = method_columns(doc)
    head = (
        "| method | "
        + " | ".join(names)
        + " | fit % | converged |"
        + "".join(f" {h} |" for h, _ in extra)
    )
    lines += [head, "|" + "---|" * (len(names) + 3 + len(extra))]
    if truth:
        lines.append(
            "| *truth* | "
            + " | ".join(_fmt(truth.get(n)) for n in names)
            + " | | |"
            + "".join(f" {_fmt(truth.get('alpha')) if h == 'α' else ''} |" for h, _ in extra)
        )
    for method, est in doc["estimates"].items():
        cells = []
        for r in rows:
            if r["method"] == method:
                cells.append(f"{_fmt(r['value'])} ± {_fmt(r['std'], 2)}")
        mark = " (selected)" if method == doc["selected"] else ""
        lines.append(
            f"| {method}{mark} | "
            + " | ".join(cells)
            + f" | {_fmt(est['fit_percent'])} | {'yes' if est['converged'] else 'no'} |"
            + "".join(f" {cell(est)} |" for _, cell in extra)
        )
    if doc.get("selection_reason"):
        lines += ["", f"**Selection** {doc['selection_reason']}"]
    mt = doc.get("metrics") or {}
    if mt.get("validation_fit_percent") is not None:
        lines += [
            "",
            f"**Validation fit** {_fmt(mt['validation_fit_percent'])} % "
            f"(estimation {_fmt(mt.get('fit_percent'))} %)",
        ]
    if knows_validation(doc):
        lines += ["", f"**Validation** {validation_text(doc)}"]
    rs = residual_summary(doc)
    if rs:
        sel, rt = rs
        verdict = "PASSED" if rt.get("passed") else "FAILED"
        lines += [
            "",
            f"**Residual test** {verdict} ({sel}, on the {rt.get('on', 'estimation')} data): "
            f"{rt.get('summary', '')}",
        ]
        for method, est in doc["estimates"].items():
            other = est.get("residual_test")
            if method != sel and other:
                lines.append(f"- {method}: {other.get('summary', residual_verdict(est))}")
    a_txt = alpha_text(doc)
    if a_txt:
        lines += ["", f"**α search** {a_txt}"]
        a = alpha_info(doc)
        if a.get("note"):
            lines += ["", f"*{a['note']}*"]
        w = alpha_warning(doc)
        if w:
            lines += ["", f"**Warning** {w}"]
    search = doc.get("structure_search")
    if search and search.get("table"):
        ch = search.get("chosen") or {}
        lines += [
            "",
            f"**Order search** chose n = {ch.get('n')}, m = {ch.get('m')}",
            "",
            "| " + " | ".join(h for h, _, _ in ORDER_COLUMNS) + " | |",
            "|" + "---|" * (len(ORDER_COLUMNS) + 1),
        ]
        for row in search["table"]:
            mark = "← chosen" if is_chosen(doc, row) else ""
            lines.append("| " + " | ".join(order_columns(row)) + f" | {mark} |")
        if search.get("rule"):
            lines += ["", f"*{search['rule']}*"]
    obs = doc.get("observer")
    if obs:
        lines += [
            "",
            f"**Observer** {obs['mode']}, a_o = {[round(v, 4) for v in obs['ao']]}, "
            f"innovation RMS {_fmt(obs['innovation_rms'])}",
        ]
    if doc["warnings"]:
        lines += ["", "**Warnings**", ""] + [f"- {w}" for w in doc["warnings"]]
    return "\n".join(lines) + "\n"


def print_summary(doc: dict, file=None) -> None:
    """A rich table of the estimates on the terminal, then the selection, the validation and
    residual test of the selected estimate, the α search and the order search."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console(file=file)
    rows = param_rows(doc)
    names = sorted({r["name"] for r in rows}, key=lambda s: (s[0], int(s[1:])))
    table = Table(
        title=f"fid — {doc['input']['path']} (α = {doc['structure']['alpha']:g}, "
        f"prefilter {doc['prefilter']['spec']})"
    )
    table.add_column("method")
    for n in names:
        table.add_column(n, justify="right")
    table.add_column("fit %", justify="right")
    extra = method_columns(doc, compact=True)
    for h, _ in extra:
        if h == "resid.":
            table.add_column(h, justify="left", min_width=6, no_wrap=True)
        else:
            table.add_column(h, justify="right")
    truth = doc.get("truth") or {}
    if truth:
        table.add_row(
            "truth",
            *[_fmt(truth.get(n)) for n in names],
            "",
            *[_fmt(truth.get("alpha")) if h == "α" else "" for h, _ in extra],
        )
    for method, est in doc["estimates"].items():
        cells = [f"{_fmt(r['value'])} ± {_fmt(r['std'], 2)}" for r in rows if r["method"] == method]
        label = method + (" *" if method == doc["selected"] else "")
        more = []
        for h, cell in extra:
            c = cell(est)
            if h == "resid.":
                c = f"[green]{c}[/green]" if c == "pass" else f"[red]{c}[/red]" if c != "—" else c
            more.append(c)
        table.add_row(label, *cells, _fmt(est["fit_percent"]), *more)
    console.print(table)
    if doc.get("selection_reason"):
        console.print(f"selected {escape(doc.get('selection_reason'))}")
    if knows_validation(doc):
        console.print(f"validation: {escape(validation_text(doc))}")
    rs = residual_summary(doc)
    if rs:
        sel, rt = rs
        colour = "green" if rt.get("passed") else "red"
        verdict = "passed" if rt.get("passed") else "FAILED"
        console.print(
            f"residual test [{colour}]{verdict}[/{colour}] ({escape(str(sel))}, on the "
            f"{rt.get('on', 'estimation')} data): {escape(rt.get('summary', ''))}"
        )
    a_txt = alpha_text(doc)
    if a_txt:
        console.print(f"α search: {escape(a_txt)}")
    search = doc.get("structure_search")
    if search and search.get("table"):
        ch = search.get("chosen") or {}
        ot = Table(title=f"order search: chose n = {ch.get('n')}, m = {ch.get('m')} (lowest BIC)")
        keep = ("n", "m", "α", "p", "fit %", "val. fit %", "AIC", "BIC", "note")
        for h in keep:
            ot.add_column(h, justify="left" if h == "note" else "right")
        for row in search["table"]:
            cells = dict(zip((h for h, _, _ in ORDER_COLUMNS), order_columns(row), strict=True))
            for flag in ("stable", "converged"):
                if row.get(flag) is False:
                    cells["note"] = f"not {flag}; {cells['note']}".rstrip("; ")
            if is_chosen(doc, row):
                cells["note"] = f"← chosen {cells['note']}".rstrip()
            ot.add_row(*(escape(cells[h]) for h in keep))
        console.print(ot)
    note = sampling_note(doc)
    if note:
        console.print(f"[yellow]sampling[/yellow]: {escape(note)}")
    w = alpha_warning(doc)
    if w:
        console.print(f"[yellow]warning[/yellow]: {w}")
    for w in doc["warnings"]:
        console.print(f"[yellow]warning[/yellow]: {escape(w)}")
