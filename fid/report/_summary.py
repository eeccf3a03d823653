"""The run summary as markdown and a rich table — shared by every report (the fit.json readers
are in ``_doc``)."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from ..record import MetricsRecord
from ._doc import (
    ORDER_COLUMNS,
    SEARCHES,
    _fmt,
    initial_state_text,
    is_chosen,
    knows_validation,
    m_text,
    method_columns,
    order_columns,
    param_key,
    param_rows,
    residual_summary,
    residual_verdict,
    rounded,
    sampling_note,
    search_info,
    search_text,
    search_warning,
    validation_text,
)
from ._term_table import estimate_table_rows, split_columns

if TYPE_CHECKING:
    from ..record import FitRecord

__all__ = ["print_summary", "summary_markdown"]


# what can open markdown or HTML mid-line: emphasis, code, links and images, raw HTML and
# entities, tables, strikethrough (line-start markers never arise: the text follows fid's own)
_MD_PUNCT = re.compile(r"([\\`*_\[\]<>|~&])")


def md_text(text) -> str:
    """Plain text inside markdown, after fid's own words on a line: the punctuation that opens
    markdown or HTML mid-line backslash-escaped, so a string from a file (a column, topic or
    file name, a warning quoting one) is shown as it is and never becomes a link, an image,
    emphasis or raw HTML."""
    return _MD_PUNCT.sub(r"\\\1", str(text))


def md_code(text) -> str:
    """A markdown code span that holds ``text`` whatever backticks it contains (CommonMark: the
    fence is one backtick longer than the longest run inside, padded with a space)."""
    text = str(text).replace("\n", " ")
    runs = [len(r) for r in re.findall(r"`+", text)]
    fence = "`" * (max(runs, default=0) + 1)
    pad = " " if runs or text.startswith(" ") else ""
    return f"{fence}{pad}{text}{pad}{fence}"


# characters per markdown table: wider ones are split (a viewer's text panel does not wrap a
# table's cells: rerun's Summary view cut the residual column at the right)
MD_TABLE_WIDTH = 90


def _estimate_tables(doc: FitRecord) -> list[str]:
    """The estimates as markdown tables: method, parameters ± std, fit %, converged and the
    per-method columns, split into tables of at most ``MD_TABLE_WIDTH`` characters, each
    repeating the method column."""
    rows = param_rows(doc)
    names = sorted({r["name"] for r in rows}, key=param_key)
    truth = doc.truth or {}
    extra = method_columns(doc)
    heads = ["method", *names, "fit %", "converged", *(h for h, _ in extra)]
    cells = []
    if truth:
        cells.append(
            ["*truth*", *(_fmt(truth.get(n)) for n in names), "", ""]
            + [_fmt(truth.get("alpha")) if h == "α" else "" for h, _ in extra]
        )
    for method, est in doc.estimates.items():
        mark = " (selected)" if method == doc.selected else ""
        mine = (r for r in rows if r["method"] == method)
        values = [f"{_fmt(r['value'])} ± {_fmt(r['std'], 2)}" for r in mine]
        cells.append(
            [f"{method}{mark}", *values, _fmt(est.fit_percent),
             "yes" if est.converged else "no", *(cell(est) for _, cell in extra)]
        )  # fmt: skip
    out: list[str] = []
    for group in split_columns(heads, cells, MD_TABLE_WIDTH):
        out += ["| " + " | ".join(heads[i] for i in group) + " |", "|" + "---|" * len(group)]
        # the truth row only where it has a value
        keep = (r for k, r in enumerate(cells) if k or not truth or any(r[i] for i in group[1:]))
        out += ["| " + " | ".join(row[i] for i in group) + " |" for row in keep]
        out.append("")
    return out[:-1]


def summary_markdown(doc: FitRecord) -> str:
    """Structure, estimates ± std, fit %, validation, residual test, searches, warnings — the
    report's text panel."""
    st = doc.structure
    lines = [
        "# fid run",
        "",
        f"**Input** {len(doc.logs)} logs, {doc.input.n_samples} samples in all"
        if doc.joint
        else f"**Input** {md_code(doc.input.path)} — {doc.input.n_samples} samples, "
        f"dt = {_fmt(doc.input.dt)} s",
        "",
        f"**Structure** α = {st.alpha:g}, n = {st.n}, m = {m_text(doc)}; prefilter "
        f"{md_code(doc.prefilter.spec)}; u {doc.intersample.u}, y linear",
        "",
    ]
    note = sampling_note(doc)
    if note:
        lines += [f"**Sampling** not uniform: {note}", ""]
    if doc.model:
        m = doc.model
        lines += [
            f"**Model** ({doc.selected}): num = {rounded(m.num)}, den = {rounded(m.den)}",
            "",
        ]
        if len(m.inputs or []) > 1:  # several inputs: one numerator each over den
            lines += [
                "**Inputs** "
                + "; ".join(
                    f"{md_code(i.name)}: num = {rounded(i.num)} ({i.intersample})" for i in m.inputs
                ),
                "",
            ]
    lines += _estimate_tables(doc)
    if doc.joint:  # several logs: one row each
        from ._joint_text import LOG_HEADS, log_rows

        lines += [
            "",
            f"**The {len(doc.logs)} logs**",
            "",
            "| " + " | ".join(LOG_HEADS) + " |",
            "|" + "---|" * len(LOG_HEADS),
        ]
        lines += ["| " + " | ".join(md_text(c) for c in row) + " |" for row in log_rows(doc)]
        lines += ["", "*On the time axis the logs follow one another, each after a short "
                  "break.*"]  # fmt: skip
    if doc.selection_reason:
        lines += ["", f"**Selection** {md_text(doc.selection_reason)}"]
    mt = doc.metrics or MetricsRecord()
    if mt.validation_fit_percent is not None:
        lines += [
            "",
            f"**Validation fit** {_fmt(mt.validation_fit_percent)} % "
            f"(estimation {_fmt(mt.fit_percent)} %)",
        ]
    if knows_validation(doc):
        lines += ["", f"**Validation** {validation_text(doc, code=md_code)}"]
    rs = residual_summary(doc)
    if rs:
        sel, rt = rs
        verdict = "PASSED" if rt.passed else "FAILED"
        lines += [
            "",
            f"**Residual test** {verdict} ({sel}, on the {rt.on} data): {rt.summary}",
        ]
        for method, est in doc.estimates.items():
            other = est.residual_test
            if method != sel and other:
                lines.append(f"- {method}: {other.summary or residual_verdict(est)}")
    ic_txt = initial_state_text(doc)
    if ic_txt:
        lines += ["", f"**Initial state** {ic_txt}"]
    for key, (sym, _) in SEARCHES.items():  # the α search, the dead-time search
        a_txt = search_text(doc, key)
        if a_txt:
            lines += ["", f"**{sym} search** {a_txt}"]
            a = search_info(doc, key)
            if a.note:
                lines += ["", f"*{a.note}*"]
            w = search_warning(doc, key)
            if w:
                lines += ["", f"**Warning** {w}"]
    search = doc.structure_search
    if search and search.table:
        ch = search.chosen or {}
        lines += [
            "",
            f"**Order search** chose n = {ch.get('n')}, m = {ch.get('m')}",
            "",
            "| " + " | ".join(h for h, _, _ in ORDER_COLUMNS) + " | |",
            "|" + "---|" * (len(ORDER_COLUMNS) + 1),
        ]
        for row in search.table:
            mark = "← chosen" if is_chosen(doc, row) else ""
            lines.append("| " + " | ".join(order_columns(row)) + f" | {mark} |")
        if search.rule:
            lines += ["", f"*{search.rule}*"]
    obs = doc.observer
    if obs:
        lines += [
            "",
            f"**Observer** {obs.mode}, a_o = {rounded(obs.ao, 4)}, "
            f"innovation RMS {_fmt(obs.innovation_rms)}",
        ]
    if doc.warnings:
        lines += ["", "**Warnings**", ""] + [f"- {md_text(w)}" for w in doc.warnings]
    return "\n".join(lines) + "\n"


def print_logs_table(doc: FitRecord, file=None, *, console=None) -> None:
    """A joint run's logs on the terminal: one row each (the common model on it)."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from ._joint_text import LOG_HEADS, log_rows

    console = console or Console(file=file)
    lt = Table(title=f"the {len(doc.logs)} logs (the common model on each)",
               title_justify="left")  # fmt: skip
    for h in LOG_HEADS:
        lt.add_column(h, justify="left" if h in ("log", "start", "alone", "resid.")
                      else "right", overflow="fold")  # fmt: skip
    for row in log_rows(doc, compact=True):
        lt.add_row(*(escape(c) for c in row))
    console.print(lt)


def print_summary(doc: FitRecord, file=None, *, width: int | None = None) -> None:
    """A rich table of the estimates on the terminal, then the selection, the validation and
    residual test of the selected estimate, the α search and the order search."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console(file=file, width=width)  # width None: the terminal's, or 80 in a pipe
    heads, cells, selected = estimate_table_rows(doc)
    # the heading once, wrapped at the terminal's width between words (as a table title it
    # was wrapped at each table's width, inside the file name of the narrower second table)
    console.print(
        f"fid — {escape(doc.input.path)} (α = {doc.structure.alpha:g}, "
        f"n = {doc.structure.n}, m = {escape(m_text(doc))}, "
        f"prefilter {escape(doc.prefilter.spec)})"
    )
    groups = split_columns(heads, cells, console.width)
    for k, group in enumerate(groups):
        part = f"estimates ({k + 1} of {len(groups)})" if len(groups) > 1 else None
        table = Table(title=part, title_justify="left")
        for i in group:
            # no_wrap + fold: a cell is never cut; widths come from split_columns
            table.add_column(
                escape(heads[i]),
                justify="left" if i == 0 or heads[i] == "resid." else "right",
                no_wrap=True,
                overflow="fold",
            )
        for r, row in enumerate(cells):
            texts = []
            for i in group:
                c = escape(row[i])
                if heads[i] == "resid." and c not in ("", "—"):
                    c = f"[green]{c}[/green]" if c == "pass" else f"[red]{c}[/red]"
                texts.append(c)
            table.add_row(*texts, style="bold" if r in selected else None)
        console.print(table)
    if doc.joint:
        print_logs_table(doc, console=console)
    if doc.selection_reason:
        console.print(f"selected {escape(doc.selection_reason)}")
    if knows_validation(doc) and not doc.joint:
        console.print(f"validation: {escape(validation_text(doc))}")
    rs = residual_summary(doc)
    if rs:
        sel, rt = rs
        colour = "green" if rt.passed else "red"
        verdict = "passed" if rt.passed else "FAILED"
        console.print(
            f"residual test [{colour}]{verdict}[/{colour}] ({escape(str(sel))}, on the "
            f"{rt.on} data): {escape(rt.summary)}"
        )
    ic_txt = initial_state_text(doc)
    if ic_txt:
        console.print(f"initial state: {escape(ic_txt)}")
    for key, (sym, _) in SEARCHES.items():
        a_txt = search_text(doc, key)
        if a_txt:
            console.print(f"{sym} search: {escape(a_txt)}")
    search = doc.structure_search
    if search and search.table:
        ch = search.chosen or {}
        ot = Table(title=f"order search: chose n = {ch.get('n')}, m = {ch.get('m')} (lowest BIC)")
        keep = ("n", "m", "α", "p", "fit %", "val. fit %", "AIC", "BIC", "note")
        for h in keep:
            ot.add_column(h, justify="left" if h == "note" else "right")
        for srow in search.table:
            by_head = dict(zip((h for h, _, _ in ORDER_COLUMNS), order_columns(srow), strict=True))
            for flag in ("stable", "converged"):
                if getattr(srow, flag) is False:
                    by_head["note"] = f"not {flag}; {by_head['note']}".rstrip("; ")
            if is_chosen(doc, srow):
                by_head["note"] = f"← chosen {by_head['note']}".rstrip()
            ot.add_row(*(escape(by_head[h]) for h in keep))
        console.print(ot)
    note = sampling_note(doc)
    if note:
        console.print(f"[yellow]sampling[/yellow]: {escape(note)}")
    for key in SEARCHES:
        w = search_warning(doc, key)
        if w:
            console.print(f"[yellow]warning[/yellow]: {w}")
    for w in doc.warnings:
        console.print(f"[yellow]warning[/yellow]: {escape(w)}")
