"""The summary CSV of a batch of runs (``make batch``)."""

from __future__ import annotations

from pathlib import Path

from ._tables import write_table

__all__ = ["write_summary"]


def write_summary(path: Path, runs: list[dict], *, force: bool) -> Path:
    """One row per log: log, status, input, method, α, a…, b…, std…, fit %, warnings, error."""
    import numpy as np

    names: list[str] = []
    for r in runs:
        d = r["doc"]
        if d:
            st = d["structure"]
            for nm in [f"a{i + 1}" for i in range(st["n"])] + [f"b{j + 1}" for j in range(st["m"])]:
                if nm not in names:
                    names.append(nm)
    cols: dict[str, list] = {k: [] for k in ("log", "status", "input", "method", "alpha")}
    for nm in names:
        cols[nm], cols[f"std_{nm}"] = [], []
    cols.update({"fit_percent": [], "warnings": [], "error": []})
    for r in runs:
        d = r["doc"]
        cols["log"].append(r["log"])
        cols["status"].append("ok" if d else "failed")
        cols["input"].append(d["input"]["path"] if d else "")
        sel = d["selected"] if d else None
        est = d["estimates"].get(sel) if d and sel else None
        cols["method"].append(sel or "")
        cols["alpha"].append(d["structure"]["alpha"] if d else np.nan)
        values = (
            dict(
                zip(
                    [f"a{i + 1}" for i in range(len(est["a"]))]
                    + [f"b{j + 1}" for j in range(len(est["b"]))],
                    zip(est["a"] + est["b"], est["std_a"] + est["std_b"], strict=True),
                    strict=True,
                )
            )
            if est
            else {}
        )
        for nm in names:
            v, s = values.get(nm, (np.nan, np.nan))
            cols[nm].append(v)
            cols[f"std_{nm}"].append(s)
        fp = d["metrics"]["fit_percent"] if d else None
        cols["fit_percent"].append(np.nan if fp is None else fp)
        cols["warnings"].append(" | ".join(d["warnings"]) if d else "")
        cols["error"].append(r["error"] or "")
    arrays = {
        k: np.asarray(
            v,
            dtype=object
            if k in ("log", "status", "input", "method", "warnings", "error")
            else float,
        )
        for k, v in cols.items()
    }
    return write_table(Path(path), arrays, force=force)
