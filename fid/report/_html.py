"""A static, self-contained HTML report: the same panels as the Rerun recording, plots embedded
as PNG, and the summary table."""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

import numpy as np

from ._atomic import atomic_file
from ._summary import param_rows

__all__ = ["write_html"]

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

    def panel(title, series, ylabel=""):
        fig, ax = plt.subplots(figsize=(10, 3.2))
        for label, y, style in series:
            ax.plot(*_decimate(t, np.asarray(y, dtype=float)), style, label=label, lw=1)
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
        panel("Reconstructed pseudo-state (adaptive observer)", states, "x̂")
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


def _table(doc: dict) -> str:
    rows = param_rows(doc)
    names = sorted({r["name"] for r in rows}, key=lambda s: (s[0], int(s[1:])))
    head = "".join(f"<th>{html.escape(n)}</th>" for n in names)
    body = []
    truth = doc.get("truth") or {}
    if truth:
        body.append(
            "<tr><td><i>truth</i></td>"
            + "".join(f"<td>{truth.get(n, '')}</td>" for n in names)
            + "<td></td><td></td></tr>"
        )
    for method, est in doc["estimates"].items():
        cells = "".join(
            f"<td>{r['value']:.5g} ± {r['std']:.2g}</td>"
            if r["std"] is not None
            else f"<td>{r['value']:.5g}</td>"
            for r in rows
            if r["method"] == method
        )
        fp = "—" if est["fit_percent"] is None else f"{est['fit_percent']:.3f}"
        sel = " class='sel'" if method == doc["selected"] else ""
        body.append(
            f"<tr{sel}><td>{html.escape(method)}</td>{cells}<td>{fp}</td>"
            f"<td>{'yes' if est['converged'] else 'no'}</td></tr>"
        )
    return (
        f"<table><tr><th>method</th>{head}<th>fit %</th><th>converged</th></tr>"
        + "".join(body)
        + "</table>"
    )


def write_html(path: Path, doc: dict, cols: dict, *, force: bool) -> Path:
    """Write RUN_DIR/report.html (self-contained: no external files or scripts)."""
    st = doc["structure"]
    warn = "".join(f"<li>{html.escape(w)}</li>" for w in doc["warnings"])
    obs = doc.get("observer") or {}
    figs = "".join(
        f"<h2>{html.escape(title)}</h2><img alt='{html.escape(title)}' "
        f"src='data:image/png;base64,{png}'>"
        for title, png in _panels(doc, cols)
    )
    model = doc.get("model")
    model_txt = (
        ""
        if not model
        else (
            f"<p><b>Model</b> ({html.escape(str(doc['selected']))}): num = "
            f"{[round(v, 5) for v in model['num']]}, den = {[round(v, 5) for v in model['den']]}"
            f" in powers of s^{st['alpha']:g}</p>"
        )
    )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>fid report — {
        html.escape(doc["input"]["path"])
    }</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #ccc; padding: 4px 10px; text-align: right; }}
td:first-child, th:first-child {{ text-align: left; }}
tr.sel {{ background: #eef6ee; font-weight: 600; }}
img {{ max-width: 100%; }} code {{ background: #f4f4f4; padding: 1px 4px; }}
.warn {{ color: #8a5a00; }}
</style></head><body>
<h1>fid report</h1>
<p><b>Input</b> <code>{html.escape(doc["input"]["path"])}</code> —
{doc["input"]["n_samples"]} samples, dt = {doc["input"]["dt"]} s, sha256
<code>{doc["input"]["sha256"][:16]}…</code></p>
<p><b>Structure</b> α = {st["alpha"]:g}, n = {st["n"]}, m = {st["m"]}; prefilter
<code>{html.escape(doc["prefilter"]["spec"])}</code>; u {doc["intersample"]["u"]}, y linear;
selected <b>{html.escape(str(doc["selected"]))}</b> ({html.escape(doc["selection_rule"])})</p>
{model_txt}
{_table(doc)}
<p><b>Observer</b> {html.escape(str(obs.get("mode", "—")))}, a_o = {obs.get("ao")},
innovation RMS {obs.get("innovation_rms")}</p>
{"<h2>Warnings</h2><ul class='warn'>" + warn + "</ul>" if warn else ""}
{figs}
<p><small>fid {html.escape(doc["fid_version"])} — schema {html.escape(doc["schema"])}</small></p>
</body></html>
"""
    with atomic_file(Path(path), force=force, kind="report") as tmp:
        Path(tmp).write_text(page, encoding="utf-8")
    return Path(path)
