"""What a run directory holds: fit.json's document (schema in docs/formats.md) and
signals.parquet's columns (:mod:`._write` writes them)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..record import SCHEMA, FitRecord, MetricsRecord
from ._bode import frequency_json
from ._json import estimate_inputs, model_inputs
from ._json import json_num as _num

if TYPE_CHECKING:
    from ..pipeline.record import RunRecord
    from ..record import FitRecord

__all__ = ["SCHEMA", "column_name", "fit_json", "fit_summary_line", "signals_columns"]


def column_name(method: str) -> str:
    """Column-safe method name: nc-ls -> nc_ls."""
    return method.replace("-", "_")


def _estimate_dict(res, spec, rec=None) -> dict:
    e = res.estimate
    d = {
        "a": _num(e.a),
        "b": _num(e.b),
        "std_a": _num(e.std_a),
        "std_b": _num(e.std_b),
        "c": _num(e.c),
        "std_c": _num(e.std_c),
        "sigma2": _num(e.sigma2),
        "cond": _num(e.cond),
        "theta": _num(e.theta),
        "theta_names": list(e.theta_names),
        "cov_ab": _num(e.cov_ab),
        "cov": _num(e.cov),
        "covariance": e.covariance,
        "noise": _noise_dict(e.noise),
        "iterations": e.n_iter,
        "converged": bool(e.converged),
        "stable": res.fit_percent is not None,
        "stability_margin": _num(res.stability_margin),
        "fit_percent": _num(res.fit_percent),
        "residual_rms": _num(res.residual_rms),
        "validation_fit_percent": _num(res.validation_fit_percent),
        "alpha": e.structure.alpha,
        "std_alpha": _num(e.std_alpha),
        "corr_alpha_a1": _num(e.correlation("alpha", "a1")),
        "x0": _num(e.x0),
        "std_x0": _num(e.std_x0),
        "delay": _num(e.delay),
        "std_delay": _num(e.std_delay),
        "corr_delay_a1": _num(e.correlation("delay", "a1")),
        "y0": _num(e.y0),
        "std_y0": _num(e.std_y0),
        "u0": _num(e.u0),
        "std_u0": _num(e.std_u0),
        "residual_test": None if res.residual_test is None else res.residual_test.to_dict(),
        "notes": list(e.notes),
    }
    if rec is not None:
        d["inputs"] = estimate_inputs(rec, e)
    if res.recursive is not None:
        d.update(
            {
                "forgetting": res.recursive.forgetting,
                "theta0": _num(spec.theta0),
                "p0": spec.p0,
                "v0": spec.v0,
            }
        )
    return d


def _noise_dict(noise) -> dict | None:
    """``estimates.<method>.noise`` (None: white noise, no model)."""
    if noise is None:
        return None
    return {
        "model": noise.label,
        "ar": _num(noise.d),
        "ma": _num(noise.c),
        "sigma2": _num(noise.sigma2),
        "chosen": noise.chosen,
    }


def fit_json(rec, *, version: str) -> dict:
    """The machine-readable record of a run (schema ``fid.fit/1``, see docs/formats.md)."""
    s = rec.signals
    st = rec.structure
    sel = rec.results.get(rec.selected) if rec.selected else None
    model = None
    if sel is not None:
        G = sel.estimate.tf()
        model = {
            "alpha": sel.estimate.structure.alpha,
            "num": _num(G.num),
            "den": _num(G.den),
            "x0": _num(sel.estimate.x0),
            "y0": _num(0.0 if sel.estimate.y0 is None else sel.estimate.y0),
            "inputs": model_inputs(rec, sel.estimate),
        }
    obs = rec.observer or rec.observer_fixed
    out = {
        "schema": SCHEMA,
        "fid_version": version,
        "input": {
            "path": s.source.path,
            "sha256": s.source.sha256,
            "format": s.source.format,
            "n_samples": s.n_samples,
            "dt": s.dt,
            "t0": s.t0,
            "columns": dict(s.names),
            "selection": dict(s.source.selection),
            "notes": list(s.notes),
        },
        # direct_term: some input has m = n + 1 (its feedthrough is model.inputs[i].direct)
        "structure": {"alpha": st.alpha, "n": st.n, "m": st.m, "direct_term": st.biproper},
        "alpha": rec.alpha_search.to_dict() if rec.alpha_search is not None else _given_alpha(rec),
        "delay": rec.delay_search.to_dict()
        if rec.delay_search is not None
        else _given_delay(rec.spec.delay, rec),
        "structure_search": None if rec.order_search is None else rec.order_search.to_dict(),
        "sampling": {
            "uniform": rec.grid_note is None,
            "note": rec.grid_note,
        },
        "validation": None if rec.validation is None else rec.validation.to_dict(),
        "prefilter": {
            **rec.filter_spec.to_dict(),
            "chosen": "auto" if rec.filter_note else "given",
            "note": rec.filter_note,
        },
        "intersample": {"u": rec.spec.intersample, "y": "foh"},
        "operating_point": _section(rec.operating_point),
        "initial_state": _section(rec.initial_state),
        "estimates": {m: _estimate_dict(r, rec.spec, rec) for m, r in rec.results.items()},
        "selected": rec.selected,
        "selection_rule": rec.selection_rule,
        "selection_reason": rec.selection_reason,
        "model": model,
        "metrics": {
            "fit_percent": _num(sel.fit_percent) if sel else None,
            "residual_rms": _num(sel.residual_rms) if sel else None,
            "validation_fit_percent": _num(sel.validation_fit_percent) if sel else None,
            "residual_test": None
            if sel is None or sel.residual_test is None
            else {
                "passed": sel.residual_test.passed,
                "white": sel.residual_test.white,
                "independent": sel.residual_test.independent,
                "on": "validation" if rec.validation else "estimation",
                "summary": sel.residual_test.summary(),
            },
        },
        "observer": None
        if obs is None
        else {
            "mode": "adaptive" if obs.adaptive else "fixed",
            "parameters_from": _recursive_method(rec) if obs.adaptive else rec.observer_source,
            "ao": _num(obs.ao),
            "roots": [
                [float(r.real), float(r.imag) if abs(r.imag) > 1e-6 * abs(r) else 0.0]
                for r in np.roots(np.concatenate([[1.0], obs.ao]))
            ],
            "note": rec.observer_note,
            "innovation_rms": _num(np.sqrt(np.mean(obs.innovation**2))),
        },
        "truth": _truth(rec),
        "frequency_response": frequency_json(rec.frequency),
        "pipeline": {k: v for k, v in rec.spec.to_dict().items()},
        "warnings": list(rec.warnings),
        "timings_s": rec.timings,
    }
    return out


def _section(part) -> dict | None:
    return None if part is None else part.to_json()


def _recursive_method(rec) -> str | None:
    """The method whose trajectory drives the adaptive observer."""
    return next((m for m, r in rec.results.items() if r.recursive is not None), None)


def _truth(rec) -> dict | None:
    """a_i, b_j (and x0, when given) of the model that simulated the input, when the log says so
    (fid simulate's metadata: Signals.truth) and it has the fitted structure; else None."""
    truth = rec.signals.truth
    st = rec.structure
    searched = rec.alpha_search is not None
    if truth is None or (not searched and abs(truth.alpha - st.alpha) > 1e-12):
        return None
    model = truth.to_dict()
    den, num = model["den"], model["num"]
    if len(den) != st.n + 1 or len(num) > st.m:
        return None
    num = [0.0] * (st.m - len(num)) + list(num)
    out: dict[str, float | list[float]] = {"alpha": float(model["alpha"])} if searched else {}
    out.update({f"a{i + 1}": float(v) for i, v in enumerate(den[1:])})
    out.update({f"b{j + 1}": float(v) for j, v in enumerate(num)})
    for i, (b, m) in enumerate(zip(truth.nums[1:], st.ms[1:], strict=False), start=2):
        if len(b) <= m:  # several inputs: b1_u2 …, zero-padded to the fitted m like b
            out.update(
                {f"b{j + 1}_u{i}": float(v) for j, v in enumerate([0.0] * (m - len(b)) + list(b))}
            )
    x0 = model.get("x0")
    if isinstance(x0, list) and len(x0) == st.n:
        out["x0"] = [float(v) for v in x0]
    if rec.delay_search is not None:
        out["delay"] = float(truth.delay)
    return out


def signals_columns(rec) -> dict:
    """The columns of signals.parquet (documented in docs/formats.md)."""
    s = rec.signals
    cols = {"t": np.asarray(s.t), "u": np.asarray(s.u), "y": np.asarray(s.y)}
    for i, v in enumerate(s.inputs[1:], start=2):  # several inputs: u is the first
        cols[f"u{i}"] = np.asarray(v)
    for m, r in rec.results.items():
        if r.y_hat is not None:
            cols[f"y_hat_{column_name(m)}"] = r.y_hat
        for i, c in enumerate(r.contributions, start=1):  # N_i/D u_i, several inputs only
            cols[f"y_u{i}_{column_name(m)}"] = c
    rls = next((r.recursive for r in rec.results.values() if r.recursive is not None), None)
    if rls is not None:
        e = rls
        N = s.n_samples

        def held(a):  # rls runs on the estimation part; its last value is held after it
            a = np.asarray(a)
            return np.concatenate([a, np.repeat(a[-1:], N - a.shape[0], axis=0)])

        st = e.final.structure  # its own (a log of a joint run: its own order search's)
        names = st.param_names()
        for i, name in enumerate(names):
            cols[f"theta_{name}"] = held(e.trajectory_ab[:, i])
        if e.trajectory_c is not None:
            for i in range(st.n):
                cols[f"theta_c{i + 1}"] = held(e.trajectory_c[:, i])
        cols["v_hat"] = np.concatenate([e.v_hat, np.zeros(N - e.v_hat.size)])
    obs = rec.observer or rec.observer_fixed
    if obs is not None:
        for i in range(obs.x_hat.shape[1]):
            cols[f"x_hat{i + 1}"] = obs.x_hat[:, i]
        cols["y_hat_observer"] = obs.y_hat
        cols["innovation"] = obs.innovation
    if rec.observer is not None and rec.observer_fixed is not None:
        for i in range(rec.observer_fixed.x_hat.shape[1]):
            cols[f"x_hat_fixed{i + 1}"] = rec.observer_fixed.x_hat[:, i]
        cols["innovation_fixed"] = rec.observer_fixed.innovation
    return cols


def fit_summary_line(doc: FitRecord, run_dir) -> str:
    """The line ``fid fit`` ends with: what was written, the selected method, its fit and the
    residual test's verdict.

    Parameters
    ----------
    doc : FitRecord
        The run's record.
    run_dir : str or Path
        The run directory written.

    Returns
    -------
    str
    """
    sel = doc.selected
    mt = doc.metrics or MetricsRecord()
    fp, vfp = mt.fit_percent, mt.validation_fit_percent
    rt = mt.residual_test
    if doc.joint:
        sel = f"{sel}, one model of {len(doc.logs)} logs,"
    return (
        f"wrote {run_dir}/fit.json and signals.parquet; selected {sel}"
        + (f" (fit {fp:.2f} %" if fp is not None else "")
        + (f", validation {vfp:.2f} %" if vfp is not None else "")
        + (")" if fp is not None else "")
        + (f"; {rt.summary}" if rt else "")
    )


def _given_alpha(rec: RunRecord) -> dict:
    """fit.json ``alpha`` without an α search: given, or (``--alpha auto`` where srivc's α
    search found no stable model and oe refined α jointly from other starts) oe's α with its
    standard error."""
    st = rec.structure
    if rec.spec.alpha != "auto":
        return {"mode": "given", "estimate": st.alpha}
    std = None
    for r in rec.results.values():
        e = r.estimate
        if "alpha" in e.theta_names:
            i = e.theta_names.index("alpha")
            std = float(np.sqrt(max(e.cov[i, i], 0.0)))
            break
    return {
        "mode": "auto",
        "estimate": st.alpha,
        "std": std,
        "note": "srivc's α search found no stable model: α refined jointly by oe (rescued)",
    }


def _given_delay(delay, rec: RunRecord) -> dict:
    """fit.json ``delay`` of a given dead time: the first input's, and ``delays`` (one per
    input) when several were given; with ``--delay auto`` and no search result (the search
    failed: its warning says why), the whole-sample lag the run fitted with."""
    if isinstance(delay, tuple):
        return {"mode": "given", "estimate": delay[0], "delays": list(delay)}
    if delay == "auto":
        used = next((r.estimate.delays for r in rec.results.values()), (0.0,))
        return {
            "mode": "auto",
            "estimate": float(used[0]),
            "std": None,
            "note": "the delay search failed (see warnings): the lag scan's whole-sample lag",
        }
    return {"mode": "given", "estimate": delay}
