"""A static, self-contained HTML report: the same panels as the Rerun recording, plots embedded
as PNG, and the summary table."""

from __future__ import annotations

import html
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from ..record import MetricsRecord
from ._atomic import atomic_file
from ._bode import bode_section
from ._doc import (
    ORDER_COLUMNS,
    SEARCHES,
    alpha_info,
    direct_term_text,
    initial_state_text,
    is_chosen,
    knows_validation,
    method_columns,
    order_columns,
    param_key,
    param_rows,
    residual_summary,
    rounded,
    sampling_note,
    search_info,
    search_text,
    search_warning,
    tested_input,
    validated,
    validation_text,
)
from ._figures import profile_panel, residual_panel, split_time, time_panels, zoom_window
from ._term_table import format_sig

if TYPE_CHECKING:
    from ..record import FitRecord, ModelRecord

__all__ = ["write_html"]

_PM = " ±\u00a0"  # a line may break before "± std", not after "±"


def _round(x, digits=5):
    if isinstance(x, list | tuple):
        return [_round(v, digits) for v in x]
    return float(f"{x:.{digits}g}") if isinstance(x, int | float) else x


def _img(title: str, png: tuple[str, int]) -> str:
    """A 2× PNG shown at its CSS width (sharp on high-density screens, scaled down on narrow
    ones)."""
    data, width = png
    return f"<img alt='{html.escape(title)}' width='{width}' src='data:image/png;base64,{data}'>"


def _est(v, s) -> str:
    """value, and ± std on its own line: narrow columns that never wrap inside a number."""
    text = format_sig(v, 5)
    return text if s is None else f"{text} <br><small>±\u00a0{format_sig(s, 2)}</small>"


def _table(doc: FitRecord) -> str:
    rows = param_rows(doc)
    names = sorted({r["name"] for r in rows}, key=param_key)
    extra = [(h, c) for h, c in method_columns(doc) if h != "x(0)"]
    n_x0 = max((len(e.x0 or []) for e in doc.estimates.values()), default=0)
    fit_head = "fit % (estimation)" if validated(doc) else "fit %"
    head = "".join(f"<th>{html.escape(n)}</th>" for n in names)
    head += f"<th>{fit_head}</th>" + "".join(f"<th>{html.escape(h)}</th>" for h, _ in extra)
    head += "".join(f"<th>x{i + 1}(0)</th>" for i in range(n_x0))
    body = []
    truth = doc.truth or {}
    if truth:
        tx0 = truth.get("x0") or []
        body.append(
            "<tr><td><i>truth</i></td>"
            + "".join(
                f"<td>{format_sig(truth.get(n), 5) if n in truth else ''}</td>" for n in names
            )
            + "<td></td>"
            + "".join(
                f"<td>{format_sig(truth['alpha'], 5) if h == 'α' and 'alpha' in truth else ''}</td>"
                for h, _ in extra
            )
            + "".join(
                f"<td>{format_sig(tx0[i], 5) if i < len(tx0) else ''}</td>" for i in range(n_x0)
            )
            + "<td></td></tr>"
        )
    for method, est in doc.estimates.items():
        cells = "".join(
            f"<td>{_est(r['value'], r['std'])}</td>" for r in rows if r["method"] == method
        )
        fp = "—" if est.fit_percent is None else f"{est.fit_percent:.3f}"
        more = ""
        for h, cell in extra:
            c = str(cell(est))
            if h == "val. fit %" and est.validation_fit_percent is not None:
                c = f"{est.validation_fit_percent:.3f}"
            cls = (
                " class='pass'"
                if h == "residuals" and c == "pass"
                else " class='fail'"
                if h == "residuals" and c.startswith("FAIL")
                else ""
            )
            if h == "α" and est.alpha is not None:
                more += f"<td>{_est(est.alpha, est.std_alpha)}</td>"
            else:
                more += f"<td{cls}>{html.escape(c).replace(' ± ', _PM)}</td>"
        x0 = est.x0 or ()
        sx = est.std_x0 or (None,) * len(x0)
        more += "".join(
            f"<td>{_est(x0[i], sx[i]) if i < len(x0) else '—'}</td>" for i in range(n_x0)
        )
        sel = " class='sel'" if method == doc.selected else ""
        body.append(
            f"<tr{sel}><td>{html.escape(method)}</td>{cells}<td>{fp}</td>{more}"
            f"<td>{'yes' if est.converged else 'no'}</td></tr>"
        )
    return (
        f"<div class='wide'><table class='estimates'><tr><th>method</th>{head}"
        "<th>converged</th></tr>" + "".join(body) + "</table></div>"
    )


def _source(doc: FitRecord) -> str:
    """Where u, y and t came from: MCAP topics, fields, encodings and the time source; the
    columns of a table."""
    inp = doc.input
    sel = inp.selection or {}
    if inp.format == "mcap" and isinstance(sel.get("u"), Mapping):
        parts = []
        for k in ("u", "y"):
            c = sel.get(k) or {}
            parts.append(
                f"{k} = <code>{html.escape(str(c.get('topic')))}</code> field "
                f"<code>{html.escape(str(c.get('field')))}</code> "
                f"({html.escape(str(c.get('encoding')))}, "
                f"{html.escape(str(c.get('schema')))})"
            )
        time = {"log": "log time", "publish": "publish time", "header": "header stamp"}
        t = str(sel.get("time", "log"))
        extra = f"; aligned by {html.escape(str(sel['align']))}" if sel.get("align") else ""
        if sel.get("resample"):
            extra += f", resampled at {html.escape(str(sel['resample']))}"
        return (
            f"<p><b>Signals</b> {'; '.join(parts)}; time from the "
            f"{html.escape(time.get(t, t))}{extra}</p>"
        )
    cols = dict(inp.columns or {})
    inputs = doc.model.inputs if doc.model is not None else ()
    if cols and len(inputs) > 1:  # several inputs: name every input column
        cols["u"] = ", ".join(i.name for i in inputs)
    if cols:
        named = ", ".join(
            f"{k} = <code>{html.escape(str(v))}</code>" for k, v in cols.items() if v is not None
        )
        return f"<p><b>Signals</b> columns {named}</p>"
    return ""


def _m_text(doc: FitRecord) -> str:
    """m, or one m per input (``2,1``) when there are several."""
    inputs = doc.model.inputs if doc.model is not None else ()
    if len(inputs) > 1:
        return ",".join(str(len(i.num)) for i in inputs) + direct_term_text(doc)
    return str(doc.structure.m) + direct_term_text(doc)


def _observer_line(doc: FitRecord) -> str:
    """The observer's mode, a_o and innovation RMS, or why none ran."""
    obs = doc.observer
    if not obs and doc.joint:
        return "<p><b>Observer</b> each log's own, in its section</p>"
    if not obs:
        several = doc.model is not None and len(doc.model.inputs) > 1
        why = " (the observers are single-input)" if several else ""
        return f"<p><b>Observer</b> not run{why}</p>"
    return (
        f"<p><b>Observer</b> {html.escape(obs.mode or '—')}, "
        f"a_o = {_round(obs.ao)}, innovation RMS {_round(obs.innovation_rms)}</p>"
    )


def _validation_section(doc: FitRecord) -> str:
    if not knows_validation(doc):
        return ""
    parts = ["<h2 id='validation'>Validation</h2>"]
    parts.append(f"<p><b>Data</b> {_md_code(validation_text(doc))}</p>")
    mt = doc.metrics or MetricsRecord()
    sel = doc.selected
    if mt.validation_fit_percent is not None:
        parts.append(
            f"<p><b>Validation fit</b> of {html.escape(str(sel))}: "
            f"<b>{mt.validation_fit_percent:.3f} %</b> (on the estimation data "
            f"{mt.fit_percent:.3f} %)</p>"
            if mt.fit_percent is not None
            else f"<p><b>Validation fit</b> {mt.validation_fit_percent:.3f} %</p>"
        )
    if doc.selection_reason:
        parts.append(f"<p><b>Selection</b> {html.escape(doc.selection_reason)}</p>")
    rs = residual_summary(doc)
    if rs:
        method, rt = rs
        ok = rt.passed
        parts.append(
            f"<p class='{'pass' if ok else 'fail'}'><b>Residual test "
            f"{'PASSED' if ok else 'FAILED'}</b> ({html.escape(str(method))}, on the "
            f"{html.escape(rt.on)} data): "
            f"{html.escape(rt.summary)}</p>"
        )
        others = [
            f"<li><b>{html.escape(m)}</b>: {html.escape(e.residual_test.summary or '')}</li>"
            for m, e in doc.estimates.items()
            if m != method and e.residual_test
        ]
        if others:
            parts.append("<ul class='others'>" + "".join(others) + "</ul>")
        png = residual_panel(doc)
        if png:
            title = f"Residual autocorrelation and cross-correlation with {tested_input(doc)}"
            parts.append(_img(title, png))
    else:
        parts.append("<p>No residual test in this run.</p>")
    return "\n".join(parts)


def _md_code(text: str) -> str:
    """Escape text, turning `code` spans into <code>."""
    out = html.escape(text).split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(out))


def _levels_txt(model: ModelRecord) -> str:
    """ ", rest levels u0 = …, y0 = …" when any is not 0: ŷ = y0 + G(p)[u − u0] (with several
    inputs every input's u0, in order: ŷ = y0 + Σ G_i(p)[u_i − u0_i])."""
    y0 = model.y0 or 0.0
    u0s = [(i.u0 or 0.0) for i in model.inputs] or [0.0]
    if not (y0 or any(u0s)):
        return ""
    if len(u0s) == 1:
        return f"; rest levels u0 = {u0s[0]:.6g}, y0 = {y0:.6g} (ŷ = y0 + G(p)[u − u0])"
    listed = ", ".join(f"{v:.6g}" for v in u0s)
    return f"; rest levels u0 = ({listed}), y0 = {y0:.6g} (ŷ = y0 + Σ G_i(p)[u_i − u0_i])"


def _initial_state(doc: FitRecord) -> str:
    txt = initial_state_text(doc)
    return f"<p><b>Initial state</b> {html.escape(txt)}</p>" if txt else ""


def _alpha_section(doc: FitRecord, key: str = "alpha") -> str:
    """The section of a search (``key``: ``alpha`` or ``delay``): its line, note, warning and
    profile panel."""
    txt = search_text(doc, key)
    if not txt:
        return ""
    a = search_info(doc, key)
    sym = SEARCHES[key][0]
    parts = [f"<h2 id='{key}'>{sym} search</h2>", f"<p><b>{html.escape(txt)}</b></p>"]
    if a.note:
        parts.append(f"<p><small>{html.escape(a.note)}</small></p>")
    w = search_warning(doc, key)
    if w:
        parts.append(f"<p class='warn'><b>Warning</b> {html.escape(w)}</p>")
    png = profile_panel(doc, key)
    if png:
        parts.append(_img(f"{sym} profile", png))
    return "\n".join(parts)


def _order_section(doc: FitRecord) -> str:
    search = doc.structure_search
    if not search or not search.table:
        return ""
    ch = search.chosen or {}
    head = "".join(f"<th>{html.escape(h)}</th>" for h, _, _ in ORDER_COLUMNS) + "<th></th>"
    body = []
    for row in search.table:
        chosen = is_chosen(doc, row)
        cells = "".join(f"<td>{html.escape(c)}</td>" for c in order_columns(row))
        mark, cls = ("← chosen", " class='sel'") if chosen else ("", "")
        body.append(f"<tr{cls}>{cells}<td>{mark}</td></tr>")
    return (
        "<h2 id='order'>Order search</h2>"
        f"<p>chose <b>n = {ch.get('n')}, m = {ch.get('m')}</b></p>"
        f"<table class='order'><tr>{head}</tr>{''.join(body)}</table>"
        + (f"<p><small>{html.escape(search.rule)}</small></p>" if search.rule else "")
    )


def _input_line(doc: FitRecord) -> str:
    """The log fitted (a joint run: how many, and their samples)."""
    sha = f"sha256 <code>{doc.input.sha256[:16]}…</code>"
    if doc.joint:
        return (
            f"<p><b>Input</b> {len(doc.logs)} logs (<a href='#logs'>below</a>), "
            f"{doc.input.n_samples} samples in all; {sha} of the set</p>"
        )
    return (
        f"<p><b>Input</b> <code>{html.escape(doc.input.path)}</code> — "
        f"{doc.input.n_samples} samples, dt = {doc.input.dt} s, {sha}</p>"
    )


def _logs_table(doc: FitRecord) -> str:
    """A joint run's logs: one row each, linked to its section."""
    if not doc.joint:
        return ""
    from ._joint_text import LOG_HEADS, log_rows

    head = "".join(f"<th>{html.escape(h)}</th>" for h in LOG_HEADS)
    body = []
    for k, row in enumerate(log_rows(doc), start=1):
        cells = [f"<td><a href='#log-{k}'>{html.escape(row[0])}</a></td>"]
        for h, c in zip(LOG_HEADS[1:], row[1:], strict=True):
            cls = ""
            if h == "resid.":
                cls = " class='pass'" if c == "pass" else " class='fail'" if c != "—" else ""
            cells.append(f"<td{cls}>{html.escape(c)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return (
        f"<h2 id='logs'>The {len(doc.logs)} logs</h2><p>One model fitted to every log "
        "jointly; each log keeps its own rest levels, start (x(0), or a held past input before "
        "t0), dead time and noise level (docs/joint.md). <i>alone</i>: the log's own best fit "
        "by itself.</p><div class='wide'><table class='estimates'><tr>"
        + head
        + "</tr>"
        + "".join(body)
        + "</table></div>"
    )


def _joint_validation(doc: FitRecord) -> str:
    mt = doc.metrics or MetricsRecord()
    rt = mt.residual_test
    parts = ["<h2 id='validation'>Residuals</h2>"]
    if rt is not None:
        ok = bool(rt.passed)
        parts.append(
            f"<p class='{'pass' if ok else 'fail'}'><b>Residual test "
            f"{'PASSED' if ok else 'FAILED'}</b> (the common model on each log's data): "
            f"{html.escape(rt.summary)}</p>"
        )
    parts.append(
        "<p>No data was held out: validate the common model on another log with "
        "<code>fid predict RUN LOG</code>.</p>"
    )
    return "\n".join(parts)


def _log_sections(doc: FitRecord, cols: dict, zoom) -> str:
    """Each log's section: how it starts, its warnings and its time panels (the common model
    and the log's own fits on its data)."""
    from ._joint_run import log_columns
    from ._joint_text import log_labels_of, log_rows

    out = []
    for k, (label, d, row) in enumerate(zip(log_labels_of(doc), doc.logs, log_rows(doc),
                                            strict=True), start=1):  # fmt: skip
        part = log_columns(cols, k)
        win = None
        if zoom is not None:
            import numpy as np

            t = np.asarray(part["t"], dtype=float)
            win = zoom if t[0] <= zoom[0] < zoom[1] <= t[-1] else None
        panels = time_panels(d, part, zoom=win)
        warn = "".join(f"<li>{html.escape(w)}</li>" for w in d.warnings)
        out.append(
            f"<h2 id='log-{k}'>Log {k}: {html.escape(label)}</h2>"
            f"<p><code>{html.escape(d.input.path)}</code> — {d.input.n_samples} samples; "
            f"start: {html.escape(row[4])}; fit {html.escape(row[5])} %; residual test "
            f"{html.escape(row[7])}</p>"
            + (f"<ul class='warn'>{warn}</ul>" if warn else "")
            + "".join(
                f"<h3>{html.escape(title)}</h3>{_img(f'{label}: {title}', png)}"
                for title, png in panels
            )  # fmt: skip
        )
    return "".join(out)


def write_html(
    path: Path,
    doc: FitRecord,
    cols: dict,
    *,
    force: bool,
    progress=None,
    zoom: tuple[float, float] | None = None,
) -> Path:
    """Write RUN_DIR/report.html (self-contained: no external files or scripts).

    ``progress(done, total)`` is called once the figures are drawn; ``zoom`` (START, END) in
    seconds sets the time panels' zoomed window (default: the last few time constants)."""
    tick = progress or (lambda done, total: None)
    st = doc.structure
    warn = "".join(f"<li>{html.escape(w)}</li>" for w in doc.warnings)
    if doc.joint:  # several logs: a section each, after the common model
        figs = _log_sections(doc, cols, zoom)
        win = None
    else:
        panels = time_panels(doc, cols, zoom=zoom)
        figs = "".join(f"<h2>{html.escape(title)}</h2>{_img(title, png)}" for title, png in panels)
        import numpy as np

        win = zoom_window(doc, np.asarray(cols["t"], dtype=float), zoom)
    tick(3, 4)
    if win is not None:
        why = "set by --zoom" if zoom is not None else "the last 25 time constants of the model"
        figs = (
            f"<p class='zoom'>The output plot shows the whole record and, on the "
            f"right, t = {win[0]:g} … {win[1]:g} s ({why}).</p>" + figs
        )
    t_split = split_time(doc)
    if t_split is not None:
        figs = (
            f"<p class='split'>In the plots below, the shaded part from t = {t_split:g} s (after "
            "the dash-dotted line) is the validation data: the models were estimated on the part "
            "before it and simulated from u over the whole record.</p>" + figs
        )
    model = doc.model
    model_txt = (
        ""
        if not model
        else (
            f"<p><b>Model</b> ({html.escape(str(doc.selected))}): num = "
            f"{rounded(model.num)}, den = {rounded(model.den)}"
            f" in powers of s^{model.alpha:g}"
            + (f", x(0) = {rounded(model.x0)}" if model.x0 is not None else "")
            + _levels_txt(model)
            + "</p>"
        )
    )
    alpha_mode = (
        " (estimated: see <a href='#alpha'>α search</a>)"
        if alpha_info(doc).mode == "auto"
        else " (given)"
    )
    order_note = (
        " (chosen by the <a href='#order'>order search</a>)" if doc.structure_search else ""
    )
    note = sampling_note(doc)
    sampling = (
        f"<p class='warn'><b>Sampling</b> not uniform: {html.escape(note)}</p>" if note else ""
    )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1"><title>fid report — {
        html.escape(doc.input.path)
    }</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222;
  padding: 0 1em; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #ccc; padding: 4px 10px; text-align: right; }}
table.estimates {{ font-size: 0.9em; }}
table.estimates td, table.estimates th {{ padding: 3px 6px; white-space: nowrap; }}
table.estimates th, table.estimates td.pass, table.estimates td.fail {{ white-space: normal; }}
table.estimates td.fail {{ min-width: 4em; max-width: 7em; }}
table.estimates small {{ color: #555; }}
img {{ height: auto; }}
div.wide {{ overflow-x: auto; }}
td:first-child, th:first-child {{ text-align: left; }}
tr.sel {{ background: #eef6ee; font-weight: 600; }}
img {{ max-width: 100%; }} code {{ background: #f4f4f4; padding: 1px 4px; }}
.warn {{ color: #8a5a00; }}
.pass {{ color: #1a7a1a; }} .fail {{ color: #b00020; }}
td.pass, td.fail {{ text-align: left; font-weight: 600; }}
table.order td:last-child {{ text-align: left; }}
ul.others {{ font-size: 0.9em; color: #444; }}
</style></head><body>
<h1>fid report</h1>
{_input_line(doc)}
{_source(doc)}
{sampling}
<p><b>Structure</b> α = {st.alpha:g}{alpha_mode}, n = {st.n}, m = {_m_text(doc)}{order_note};
prefilter <code>{html.escape(doc.prefilter.spec)}</code>; u {doc.intersample.u}, y
linear; selected <b>{html.escape(str(doc.selected))}</b>
({html.escape(doc.selection_rule)})</p>
{model_txt}
{_table(doc)}
{_logs_table(doc)}
{_initial_state(doc)}
{_observer_line(doc)}
{"<h2>Warnings</h2><ul class='warn'>" + warn + "</ul>" if warn else ""}
{_joint_validation(doc) if doc.joint else _validation_section(doc)}
{_alpha_section(doc)}
{_alpha_section(doc, "delay")}
{_order_section(doc)}
{bode_section(doc)}
{figs}
<p><small>fid {html.escape(doc.fid_version)} — schema {html.escape(doc.schema)}</small></p>
</body></html>
"""
    with atomic_file(Path(path), force=force, kind="report") as tmp:
        Path(tmp).write_text(page, encoding="utf-8")
    return Path(path)
