"""The summary CSV of a batch of runs (``make batch``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..record import MetricsRecord
from ._doc import alpha_info, extra_input_params
from ._tables import write_table

if TYPE_CHECKING:
    from ..record import RunEntry

__all__ = ["write_summary"]

_APPENDED = (
    "validation_fit_percent",
    "residual_test",
    "alpha_mode",
    "std_alpha",
    "n",
    "m",
    "selection_reason",
)
_TEXT = (
    "log",
    "status",
    "input",
    "method",
    "warnings",
    "error",
    "residual_test",
    "alpha_mode",
    "selection_reason",
)


def write_summary(
    path: Path, runs: list[RunEntry], *, force: bool, extra: dict | None = None
) -> Path:
    """One row per log: log, status, input, method, α, a…, b…, std…, fit %, warnings, error,
    then (added later, so appended) validation fit %, the residual test of the selected estimate
    (pass / fail / empty), the α mode (given / auto) and std, n, m and the selection reason;
    then the ``extra`` columns (the fleet flags)."""
    import numpy as np

    names: list[str] = []
    for r in runs:
        d = r.doc
        if d:
            st = d.structure
            more = [
                nm for e in d.estimates.values() for nm, _, _ in extra_input_params(e)
            ]  # the numerators of a several-input run's second, third … inputs
            for nm in (
                [f"a{i + 1}" for i in range(st.n)] + [f"b{j + 1}" for j in range(st.m)] + more
            ):
                if nm not in names:
                    names.append(nm)
    cols: dict[str, list] = {k: [] for k in ("log", "status", "input", "method", "alpha")}
    for nm in names:
        cols[nm], cols[f"std_{nm}"] = [], []
    cols.update({"fit_percent": [], "warnings": [], "error": []})
    cols.update({k: [] for k in _APPENDED})
    for r in runs:
        d = r.doc
        cols["log"].append(r.log)
        cols["status"].append("ok" if d else "failed")
        cols["input"].append(d.input.path if d else "")
        sel = d.selected if d else None
        est = d.estimates.get(sel) if d and sel else None
        cols["method"].append(sel or "")
        cols["alpha"].append(d.structure.alpha if d else np.nan)
        values = (
            dict(
                zip(
                    [f"a{i + 1}" for i in range(len(est.a))]
                    + [f"b{j + 1}" for j in range(len(est.b))],
                    zip(
                        est.a + est.b,
                        (est.std_a or (None,) * len(est.a)) + (est.std_b or (None,) * len(est.b)),
                        strict=True,
                    ),
                    strict=True,
                )
            )
            if est
            else {}
        )
        values |= {nm: (v, sd) for nm, v, sd in (extra_input_params(est) if est else [])}
        for nm in names:
            v, s = values.get(nm, (np.nan, np.nan))
            cols[nm].append(v)
            cols[f"std_{nm}"].append(s)
        mt = (d.metrics if d else None) or MetricsRecord()
        fp = mt.fit_percent
        cols["fit_percent"].append(np.nan if fp is None else fp)
        cols["warnings"].append(" | ".join(d.warnings) if d else "")
        cols["error"].append(r.error or "")
        vfp = mt.validation_fit_percent
        cols["validation_fit_percent"].append(np.nan if vfp is None else vfp)
        rt = mt.residual_test or (est.residual_test if est is not None else None)
        cols["residual_test"].append("" if not rt else "pass" if rt.passed else "fail")
        a = alpha_info(d) if d else None
        cols["alpha_mode"].append(a.mode if a is not None else "")
        s_a = est.std_alpha if est is not None else None
        s_a = (a.std if a is not None else None) if s_a is None else s_a
        cols["std_alpha"].append(np.nan if s_a is None else s_a)
        cols["n"].append(d.structure.n if d else np.nan)
        cols["m"].append(d.structure.m if d else np.nan)
        cols["selection_reason"].append((d.selection_reason or "") if d else "")
    arrays = {
        k: np.asarray(
            v,
            dtype=object if k in _TEXT else float,
        )
        for k, v in cols.items()
    }
    arrays.update(extra or {})  # fid batch's fleet columns (fid/fleet/_table.py), typed there
    return write_table(Path(path), arrays, force=force)
