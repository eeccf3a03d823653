"""The run summary as rows, markdown and a rich table — shared by every report."""

from __future__ import annotations

import math

__all__ = ["param_rows", "summary_markdown", "print_summary"]


def _fmt(x, digits=4):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}"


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


def summary_markdown(doc: dict) -> str:
    """Structure, estimates ± std, fit %, warnings — the report's text panel."""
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
    head = "| method | " + " | ".join(names) + " | fit % | converged |"
    lines += [head, "|" + "---|" * (len(names) + 3)]
    if truth:
        lines.append("| *truth* | " + " | ".join(_fmt(truth.get(n)) for n in names) + " | | |")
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
        )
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
    """A rich table of the estimates on the terminal."""
    from rich.console import Console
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
    truth = doc.get("truth") or {}
    if truth:
        table.add_row("truth", *[_fmt(truth.get(n)) for n in names], "")
    for method, est in doc["estimates"].items():
        cells = [f"{_fmt(r['value'])} ± {_fmt(r['std'], 2)}" for r in rows if r["method"] == method]
        label = method + (" *" if method == doc["selected"] else "")
        table.add_row(label, *cells, _fmt(est["fit_percent"]))
    console.print(table)
    for w in doc["warnings"]:
        console.print(f"[yellow]warning[/yellow]: {w}")
