"""A static, self-contained HTML report: the same panels as the Rerun recording, plots embedded
as PNG, and the summary table."""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

import numpy as np

from ._atomic import atomic_file
from ._summary import (
    ORDER_COLUMNS,
    alpha_info,
    alpha_text,
    alpha_warning,
    is_chosen,
    knows_validation,
    method_columns,
    order_columns,
    param_rows,
    residual_summary,
    sampling_note,
    validated,
    validation_text,
)

__all__ = ["write_html"]

_PM = " ±\u00a0"  # a line may break before "± std", not after "±"
_MAX_POINTS = 4000  # per line; longer signals are min/max-decimated so peaks survive


def _decimate(t, y):
    n = t.size
    if n <= _MAX_POINTS:
        return t, y
    k = int(np.ceil(n / (_MAX_POINTS // 2)))
    m = (n // k) * k
    tt = t[:m].reshape(-1, k)
    yy = y[:m].reshape(-1, k)
    lo, hi = yy.argmin(axis=1), yy.argmax(axis=1)
    rows = np.arange(tt.shape[0])
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    ti = np.column_stack([tt[rows, first], tt[rows, second]]).ravel()
    yi = np.column_stack([yy[rows, first], yy[rows, second]]).ravel()
    return ti, yi


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return base64.b64encode(buf.getvalue()).decode()


def _panels(doc: dict, cols: dict) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(cols["t"])
    out = []
    t_split = _split_time(doc)

    def mark_split(ax, label=True):
        # the estimation / validation split of --validate FRACTION
        if t_split is None:
            return
        ax.axvspan(t_split, t[-1], color="C4", alpha=0.07, lw=0, zorder=0)
        ax.axvline(t_split, color="C4", lw=1.2, ls="-.", label="validation from here")
        if label:
            for text, ha in (("estimation ← ", "right"), (" → validation", "left")):
                ax.text(
                    t_split,
                    0.04,
                    text,
                    transform=ax.get_xaxis_transform(),
                    ha=ha,
                    va="bottom",
                    fontsize=8,
                    color="C4",
                    bbox={"facecolor": "white", "alpha": 0.7, "lw": 0, "pad": 1},
                )

    def panel(title, series, ylabel=""):
        fig, ax = plt.subplots(figsize=(10, 3.2))
        for label, y, style in series:
            ax.plot(*_decimate(t, np.asarray(y, dtype=float)), style, label=label, lw=1)
        mark_split(ax)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=4)
        ax.set_title(title)
        out.append((title, _png(fig)))
        plt.close(fig)

    panel("Input", [("u", cols["u"], "-")], "u")
    fits = [("y (measured)", cols["y"], "-")]
    fits += [
        (f"ŷ {m}", cols[f"y_hat_{m.replace('-', '_')}"], "--")
        for m in doc["estimates"]
        if f"y_hat_{m.replace('-', '_')}" in cols
    ]
    panel("Output and model fits (simulated from u)", fits, "y")
    rows = param_rows(doc)
    names = sorted({r["name"] for r in rows}, key=lambda s: (s[0], int(s[1:])))
    if any(f"theta_{n}" in cols for n in names):
        fig, axes = plt.subplots(1, len(names), figsize=(10, 2.8), squeeze=False)
        for ax, name in zip(axes[0], names, strict=True):
            if f"theta_{name}" in cols:
                ax.plot(*_decimate(t, cols[f"theta_{name}"]), lw=1, label="rls")
            for r in rows:
                if r["name"] == name and r["method"] != "rls":
                    ax.axhline(
                        r["value"],
                        ls="--",
                        lw=1,
                        label=r["method"],
                        color="C1" if r["method"] == "ls" else "C2",
                    )
                if (
                    r["name"] == name
                    and r["truth"] is not None
                    and r["method"] == rows[0]["method"]
                ):
                    ax.axhline(r["truth"], color="k", lw=1, alpha=0.5, label="truth")
            mark_split(ax, label=False)
            ax.set_title(name)
            ax.grid(alpha=0.3)
            ax.set_xlabel("t [s]")
            lo, hi = np.percentile(cols.get(f"theta_{name}", [0.0]), [5, 100])
            ref = [r["value"] for r in rows if r["name"] == name]
            span = max(abs(max(ref)), 1e-3)
            ax.set_ylim(min(lo, min(ref)) - 0.5 * span, max(hi, max(ref)) + 0.5 * span)
        axes[0][0].legend(fontsize=7)
        fig.tight_layout()
        out.append(("Parameter convergence", _png(fig)))
        plt.close(fig)
    states = [(f"x̂{i}", cols[f"x_hat{i}"], "-") for i in range(1, 10) if f"x_hat{i}" in cols]
    if states:
        obs = doc.get("observer") or {}
        mode = (
            "adaptive observer, rls trajectory"
            if obs.get("mode") == "adaptive"
            else f"observer with the fixed {obs.get('parameters_from', '')} estimate"
        )
        panel(f"Reconstructed pseudo-state ({mode})", states, "x̂")
    res = [
        (f"y − ŷ {m}", cols["y"] - cols[f"y_hat_{m.replace('-', '_')}"], "-")
        for m in doc["estimates"]
        if f"y_hat_{m.replace('-', '_')}" in cols
    ]
    if "innovation" in cols:
        res.append(("innovation y − Cx̂", cols["innovation"], "-"))
    if res:
        panel("Residuals and innovation", res, "")
    return out


def _split_time(doc: dict) -> float | None:
    v = doc.get("validation") or {}
    if v.get("kind") == "fraction" and v.get("t_start") is not None:
        return float(v["t_start"])
    return None


def _residual_panel(doc: dict) -> str | None:
    """Autocorrelation of the selected estimate's residuals (lags 0..M) and their
    cross-correlation with u (−M..M), with the per-lag (solid) and peak (dashed) bounds."""
    rs = residual_summary(doc)
    sel = doc.get("selected")
    rt = ((doc["estimates"].get(sel) or {}).get("residual_test")) if sel else None
    if not rs or not rt or not rt.get("auto") or not rt.get("cross"):
        return None
    import matplotlib.pyplot as plt

    on = rs[1].get("on", "estimation")
    auto = np.asarray([np.nan if v is None else v for v in rt["auto"]], dtype=float)
    cross = np.asarray([np.nan if v is None else v for v in rt["cross"]], dtype=float)
    lags = np.arange(auto.size)
    xl = np.asarray(rt.get("cross_lags") or np.arange(cross.size) - (cross.size - 1) // 2)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), gridspec_kw={"width_ratios": [1, 1.6]})
    for ax, x, y, bound, peak, ok, title, outside, total, skip0 in (
        (
            axes[0],
            lags,
            auto,
            rt.get("auto_bound"),
            rt.get("auto_peak_bound"),
            rt.get("white"),
            "autocorrelation of e = y − ŷ",
            rt.get("auto_outside"),
            auto.size - 1,
            True,
        ),
        (
            axes[1],
            xl,
            cross,
            rt.get("cross_bound"),
            rt.get("cross_peak_bound"),
            rt.get("independent"),
            "cross-correlation of e with u",
            rt.get("cross_outside"),
            cross.size,
            False,
        ),
    ):
        body = y[1:] if skip0 else y
        out = np.abs(y) > (bound if bound is not None else np.inf)
        if skip0:
            out[0] = False
        colors = np.where(out, "C3", "C0")
        ax.vlines(x, 0, y, colors=colors, lw=1.5)
        ax.scatter(x, y, s=12, c=colors, zorder=3)
        ax.axhline(0, color="k", lw=0.6)
        if bound is not None:
            for sgn in (1, -1):
                ax.axhline(
                    sgn * bound,
                    color="C2",
                    lw=1,
                    label=f"±{100 * rt.get('level', 0.99):g} % bound" if sgn > 0 else None,
                )
        if peak is not None:
            for sgn in (1, -1):
                ax.axhline(
                    sgn * peak,
                    color="C1",
                    lw=1,
                    ls="--",
                    label="± peak bound (Bonferroni)" if sgn > 0 else None,
                )
        lim = max(
            1.5 * max(v for v in (peak, bound, 1e-12) if v is not None),
            1.15 * float(np.nanmax(np.abs(body))) if body.size else 0.0,
        )
        ax.set_ylim(-lim, lim)
        if skip0 and lim < 1:
            ax.annotate(
                "ρ(0) = 1",
                (0, lim),
                xytext=(4, -12),
                textcoords="offset points",
                fontsize=8,
                arrowprops={"arrowstyle": "-"},
            )
        verdict = "PASS" if ok else "FAIL"
        what = "white" if skip0 else "independent of u"
        ax.set_title(
            f"{title}\n{what}: {verdict} ({outside} of {total} lags outside)",
            color="C2" if ok else "C3",
            fontsize=10,
        )
        ax.set_xlabel("lag [samples]" + ("" if skip0 else "  (> 0: e lags u)"))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    passed = rs[1].get("passed")
    fig.suptitle(
        f"Residual test of {sel} on the {on} data ({rt.get('n_samples', '?')} samples): "
        + ("PASSED" if passed else "FAILED"),
        color="C2" if passed else "C3",
        fontweight="bold",
    )
    fig.tight_layout()
    png = _png(fig)
    plt.close(fig)
    return png


def _alpha_panel(doc: dict) -> str | None:
    """The α search's profile: output-error mean square vs α (log y), α̂ and its 95 % interval;
    the right panel zooms on α̂."""
    a = alpha_info(doc)
    prof = [p for p in a.get("profile") or [] if p and len(p) == 2]
    if a.get("mode") != "auto" or not prof:
        return None
    import matplotlib.pyplot as plt

    al = np.asarray([p[0] for p in prof], dtype=float)
    cost = np.asarray([np.nan if p[1] is None else p[1] for p in prof], dtype=float)
    order = np.argsort(al)
    al, cost = al[order], cost[order]
    ok = np.isfinite(cost) & (cost > 0)
    est, std, ci = a.get("estimate"), a.get("std"), a.get("ci95")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    span = None
    if est is not None:
        w = max(5 * std if std else 0.0, 0.02)
        span = (est - w, est + w)
    for k, ax in enumerate(axes):
        sub = ok if k == 0 else ok & (al >= span[0]) & (al <= span[1]) if span else ok
        if k == 1 and (span is None or sub.sum() < 2):
            ax.set_axis_off()
            ax.text(0.5, 0.5, "too few evaluations near α̂ to zoom", ha="center", va="center")
            continue
        ax.plot(al[sub], cost[sub], "-", color="C0", lw=1, alpha=0.6)
        conv = a.get("profile_converged") or []
        done = (
            np.asarray(conv, dtype=bool)[order]
            if len(conv) == len(prof)
            else np.ones(al.size, dtype=bool)
        )
        ax.plot(
            al[sub & done], cost[sub & done], "o", color="C0", ms=4, label="srivc at α, converged"
        )
        if (sub & ~done).any():
            ax.plot(
                al[sub & ~done],
                cost[sub & ~done],
                "o",
                mfc="none",
                color="C0",
                ms=4,
                label="scan point (a few iterations: ranks only)",
            )
        bad = ~ok if k == 0 else np.zeros_like(ok)
        if bad.any():
            top = np.nanmax(cost[ok]) if ok.any() else 1.0
            ax.plot(al[bad], [top] * int(bad.sum()), "x", color="C3", label="failed")
        if ci:
            ax.axvspan(ci[0], ci[1], color="C3", alpha=0.12, lw=0, label="95 % interval")
        if est is not None:
            ax.axvline(est, color="C3", lw=1.2, label=f"α̂ = {est:.4f}")
        if k == 0:
            ax.set_yscale("log")
            ax.set_title("output-error mean square vs α (log scale)", fontsize=10)
        else:
            ax.set_xlim(*span)
            ax.set_yscale("log")
            ax.set_title(f"zoom on α̂ ± {span[1] - est:.3g}", fontsize=10)
        ax.set_xlabel("α")
        ax.set_ylabel("mean square of y − ŷ")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    title = "α profile"
    if a.get("hit_bound"):
        title += f" — the search hit the {a['hit_bound']} bound"
    fig.suptitle(title, color="C3" if a.get("hit_bound") else "k")
    fig.tight_layout()
    png = _png(fig)
    plt.close(fig)
    return png


def _round(x, digits=5):
    if isinstance(x, list):
        return [_round(v, digits) for v in x]
    return float(f"{x:.{digits}g}") if isinstance(x, int | float) else x


def _img(title: str, png: str) -> str:
    return f"<img alt='{html.escape(title)}' src='data:image/png;base64,{png}'>"


def _table(doc: dict) -> str:
    rows = param_rows(doc)
    names = sorted({r["name"] for r in rows}, key=lambda s: (s[0], int(s[1:])))
    extra = method_columns(doc)
    fit_head = "fit % (estimation)" if validated(doc) else "fit %"
    head = "".join(f"<th>{html.escape(n)}</th>" for n in names)
    head += f"<th>{fit_head}</th>" + "".join(f"<th>{html.escape(h)}</th>" for h, _ in extra)
    body = []
    truth = doc.get("truth") or {}
    if truth:
        body.append(
            "<tr><td><i>truth</i></td>"
            + "".join(f"<td>{truth.get(n, '')}</td>" for n in names)
            + "<td></td>"
            + "".join(f"<td>{truth.get('alpha', '') if h == 'α' else ''}</td>" for h, _ in extra)
            + "<td></td></tr>"
        )
    for method, est in doc["estimates"].items():
        cells = "".join(
            f"<td>{r['value']:.5g} ±\u00a0{r['std']:.2g}</td>"
            if r["std"] is not None
            else f"<td>{r['value']:.5g}</td>"
            for r in rows
            if r["method"] == method
        )
        fp = "—" if est["fit_percent"] is None else f"{est['fit_percent']:.3f}"
        more = ""
        for h, cell in extra:
            c = str(cell(est))
            if h == "val. fit %" and est.get("validation_fit_percent") is not None:
                c = f"{est['validation_fit_percent']:.3f}"
            cls = (
                " class='pass'"
                if h == "residuals" and c == "pass"
                else " class='fail'"
                if h == "residuals" and c.startswith("FAIL")
                else ""
            )
            more += f"<td{cls}>{html.escape(c).replace(' ± ', _PM)}</td>"
        sel = " class='sel'" if method == doc["selected"] else ""
        body.append(
            f"<tr{sel}><td>{html.escape(method)}</td>{cells}<td>{fp}</td>{more}"
            f"<td>{'yes' if est['converged'] else 'no'}</td></tr>"
        )
    return (
        f"<div class='wide'><table class='estimates'><tr><th>method</th>{head}"
        "<th>converged</th></tr>" + "".join(body) + "</table></div>"
    )


def _validation_section(doc: dict) -> str:
    if not knows_validation(doc):
        return ""
    parts = ["<h2 id='validation'>Validation</h2>"]
    parts.append(f"<p><b>Data</b> {_md_code(validation_text(doc))}</p>")
    mt = doc.get("metrics") or {}
    sel = doc.get("selected")
    if mt.get("validation_fit_percent") is not None:
        parts.append(
            f"<p><b>Validation fit</b> of {html.escape(str(sel))}: "
            f"<b>{mt['validation_fit_percent']:.3f} %</b> (on the estimation data "
            f"{mt['fit_percent']:.3f} %)</p>"
            if mt.get("fit_percent") is not None
            else f"<p><b>Validation fit</b> {mt['validation_fit_percent']:.3f} %</p>"
        )
    if doc.get("selection_reason"):
        parts.append(f"<p><b>Selection</b> {html.escape(doc['selection_reason'])}</p>")
    rs = residual_summary(doc)
    if rs:
        method, rt = rs
        ok = rt.get("passed")
        parts.append(
            f"<p class='{'pass' if ok else 'fail'}'><b>Residual test "
            f"{'PASSED' if ok else 'FAILED'}</b> ({html.escape(str(method))}, on the "
            f"{html.escape(str(rt.get('on', 'estimation')))} data): "
            f"{html.escape(rt.get('summary', ''))}</p>"
        )
        others = [
            f"<li><b>{html.escape(m)}</b>: {html.escape(e['residual_test'].get('summary', ''))}"
            "</li>"
            for m, e in doc["estimates"].items()
            if m != method and e.get("residual_test")
        ]
        if others:
            parts.append("<ul class='others'>" + "".join(others) + "</ul>")
        png = _residual_panel(doc)
        if png:
            parts.append(_img("Residual autocorrelation and cross-correlation with u", png))
    else:
        parts.append("<p>No residual test in this run.</p>")
    return "\n".join(parts)


def _md_code(text: str) -> str:
    """Escape text, turning `code` spans into <code>."""
    out = html.escape(text).split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(out))


def _alpha_section(doc: dict) -> str:
    txt = alpha_text(doc)
    if not txt:
        return ""
    a = alpha_info(doc)
    parts = ["<h2 id='alpha'>α search</h2>", f"<p><b>{html.escape(txt)}</b></p>"]
    if a.get("note"):
        parts.append(f"<p><small>{html.escape(a['note'])}</small></p>")
    w = alpha_warning(doc)
    if w:
        parts.append(f"<p class='warn'><b>Warning</b> {html.escape(w)}</p>")
    png = _alpha_panel(doc)
    if png:
        parts.append(_img("α profile", png))
    return "\n".join(parts)


def _order_section(doc: dict) -> str:
    search = doc.get("structure_search")
    if not search or not search.get("table"):
        return ""
    ch = search.get("chosen") or {}
    head = "".join(f"<th>{html.escape(h)}</th>" for h, _, _ in ORDER_COLUMNS) + "<th></th>"
    body = []
    for row in search["table"]:
        chosen = is_chosen(doc, row)
        cells = "".join(f"<td>{html.escape(c)}</td>" for c in order_columns(row))
        mark, cls = ("← chosen", " class='sel'") if chosen else ("", "")
        body.append(f"<tr{cls}>{cells}<td>{mark}</td></tr>")
    return (
        "<h2 id='order'>Order search</h2>"
        f"<p>chose <b>n = {ch.get('n')}, m = {ch.get('m')}</b></p>"
        f"<table class='order'><tr>{head}</tr>{''.join(body)}</table>"
        + (f"<p><small>{html.escape(search['rule'])}</small></p>" if search.get("rule") else "")
    )


def write_html(path: Path, doc: dict, cols: dict, *, force: bool) -> Path:
    """Write RUN_DIR/report.html (self-contained: no external files or scripts)."""
    st = doc["structure"]
    warn = "".join(f"<li>{html.escape(w)}</li>" for w in doc["warnings"])
    obs = doc.get("observer") or {}
    figs = "".join(
        f"<h2>{html.escape(title)}</h2>{_img(title, png)}" for title, png in _panels(doc, cols)
    )
    t_split = _split_time(doc)
    if t_split is not None:
        figs = (
            f"<p class='split'>In the plots below, the shaded part from t = {t_split:g} s (after "
            "the dash-dotted line) is the validation data: the models were estimated on the part "
            "before it and simulated from u over the whole record.</p>" + figs
        )
    model = doc.get("model")
    model_txt = (
        ""
        if not model
        else (
            f"<p><b>Model</b> ({html.escape(str(doc['selected']))}): num = "
            f"{[round(v, 5) for v in model['num']]}, den = {[round(v, 5) for v in model['den']]}"
            f" in powers of s^{model.get('alpha', st['alpha']):g}"
            + (
                f", x(0) = {[round(v, 5) for v in model['x0']]}"
                if model.get("x0") is not None
                else ""
            )
            + "</p>"
        )
    )
    alpha_mode = (
        " (estimated: see <a href='#alpha'>α search</a>)"
        if alpha_info(doc).get("mode") == "auto"
        else " (given)"
    )
    order_note = (
        " (chosen by the <a href='#order'>order search</a>)" if doc.get("structure_search") else ""
    )
    note = sampling_note(doc)
    sampling = (
        f"<p class='warn'><b>Sampling</b> not uniform: {html.escape(note)}</p>" if note else ""
    )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>fid report — {
        html.escape(doc["input"]["path"])
    }</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #ccc; padding: 4px 10px; text-align: right; }}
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
<p><b>Input</b> <code>{html.escape(doc["input"]["path"])}</code> —
{doc["input"]["n_samples"]} samples, dt = {doc["input"]["dt"]} s, sha256
<code>{doc["input"]["sha256"][:16]}…</code></p>
{sampling}
<p><b>Structure</b> α = {st["alpha"]:g}{alpha_mode}, n = {st["n"]}, m = {st["m"]}{order_note};
prefilter <code>{html.escape(doc["prefilter"]["spec"])}</code>; u {doc["intersample"]["u"]}, y
linear; selected <b>{html.escape(str(doc["selected"]))}</b>
({html.escape(doc["selection_rule"])})</p>
{model_txt}
{_table(doc)}
<p><b>Observer</b> {html.escape(str(obs.get("mode", "—")))}, a_o = {_round(obs.get("ao"))},
innovation RMS {_round(obs.get("innovation_rms"))}</p>
{"<h2>Warnings</h2><ul class='warn'>" + warn + "</ul>" if warn else ""}
{_validation_section(doc)}
{_alpha_section(doc)}
{_order_section(doc)}
{figs}
<p><small>fid {html.escape(doc["fid_version"])} — schema {html.escape(doc["schema"])}</small></p>
</body></html>
"""
    with atomic_file(Path(path), force=force, kind="report") as tmp:
        Path(tmp).write_text(page, encoding="utf-8")
    return Path(path)
