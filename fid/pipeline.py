"""The one module that knows the order of the stages.

``simulate_run`` builds a model, an input and a noisy output; later stages add ``fit_run``
(io → prefilter → estimate → observe) with the report written by ``fid.report``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .errors import FidError, SpecError
from .estimate import COND_WARN, predict

__all__ = ["SimulationRun", "simulate_run"]


@dataclass(frozen=True)
class SimulationRun:
    """A simulated record: the columns to write and how they were made."""

    columns: dict
    model: object  # CommensurateTF
    meta: dict


def _check_nonneg(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise SpecError(f"{name} must be a finite number ≥ 0, got {value}")
    return v


def simulate_run(
    *,
    num,
    den,
    alpha: float,
    x0=None,
    input: str = "multisine",
    dt: float | None = None,
    duration: float | None = None,
    noise_std: float = 0.0,
    seed: int = 0,
    intersample: str = "zoh",
) -> SimulationRun:
    """Simulate ``fid simulate``'s record: t, u, y, y_clean, x1…xn.

    ``input`` is one of :data:`fid.excitation.KINDS` or a CSV/Parquet file with columns t, u
    (uniformly sampled; its grid replaces ``dt``/``duration``). The input and the noise draw
    from independent streams of ``numpy.random.SeedSequence(seed)``.
    """
    from .excitation import KINDS, check_finite_output, check_sample_count, excitation
    from .fractional import CommensurateTF, check_grid, simulate

    G = CommensurateTF(num, den, alpha).check_stable()
    noise_std = _check_nonneg(noise_std, "noise-std")
    if int(seed) != seed or seed < 0:
        raise SpecError(f"seed must be a non-negative integer, got {seed}")
    input_seed, noise_seed = np.random.SeedSequence(int(seed)).spawn(2)
    meta = {"model": {"num": G.num.tolist(), "den": G.den.tolist(), "alpha": G.alpha}}
    if input in KINDS:
        dt = 0.01 if dt is None else dt
        duration = 100.0 if duration is None else float(duration)
        dt = check_grid(dt, 2)
        if not (math.isfinite(duration) and duration >= dt):
            raise SpecError(
                f"duration must span at least two samples (≥ dt={dt:g} s), got {duration:g}"
            )
        n = int(math.floor(duration / dt + 1e-9)) + 1
        check_sample_count(n, dt=dt, duration=duration)
        t = dt * np.arange(n)
        wb = G.bandwidth()
        u = excitation(input, t, wb, seed=int(np.random.default_rng(input_seed).integers(2**63)))
        meta["input"] = {"kind": input, "bandwidth_rad_s": wb}
    else:
        from .io import load_input

        if dt is not None or duration is not None:
            raise SpecError(
                "--dt and --duration cannot be combined with an input file: "
                "the file's t sets the grid"
            )
        sig = load_input(input)
        if sig.dt is None:
            raise SpecError(f"input file {input!r} must be uniformly sampled (t = k·dt)")
        dt, t, u = sig.dt, np.asarray(sig.t), np.asarray(sig.u)
        meta["input"] = {"kind": "file", "path": input, "sha256": sig.source.sha256}
    r = simulate(G, u, dt, x0=x0, intersample=intersample)
    noise = np.random.default_rng(noise_seed).standard_normal(t.size) * noise_std
    columns = {"t": t, "u": u, "y": r.y + noise, "y_clean": r.y}
    for i in range(G.n):
        columns[f"x{i + 1}"] = r.x[:, i]
    check_finite_output(columns)
    meta.update(
        {
            "dt": dt,
            "n_samples": int(t.size),
            "x0": None if x0 is None else [float(v) for v in x0],
            "noise_std": noise_std,
            "seed": int(seed),
            "intersample": intersample,
        }
    )
    return SimulationRun(columns=columns, model=G, meta=meta)


SELECTION_RULE = (
    "among stable estimates whose iteration converged (all stable ones if none did), the one "
    "with the highest validation fit_percent (the model simulated from u alone on the held-out "
    "data) when the run is validated, else the highest fit_percent on the estimation data; "
    "ties keep the order ls, nc-ls, rls, srivc, oe"
)


def fit_percent(y: np.ndarray, y_hat: np.ndarray) -> float:
    """100·(1 - ‖y - ŷ‖/‖y - ȳ‖), the convention of MATLAB's compare, FOMCON and CONTSID."""
    den = np.linalg.norm(y - np.mean(y))
    if den == 0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / den))


# the smallest held-out part worth a fit percentage and a residual test
MIN_VALIDATION = 60


def fit_run(signals, spec, *, validation=None, progress=None):
    """io → prefilter → estimate → observe for one record; returns a :class:`RunRecord`.

    ``validation`` (Signals, optional) is a separate record to validate on (``--validate-data``);
    ``spec.validate`` holds out the end of ``signals`` instead. ``progress(stage)`` (optional)
    is called as each stage starts — the CLI draws a bar from it.
    """
    import time

    from .errors import IdentifiabilityError, SpecError
    from .prefilter import describe_grid, make_grid, parse_filter, resolve_filter
    from .prefilter import prefilter as run_prefilter
    from .types import ModelStructure, RunRecord

    step = progress or (lambda stage: None)
    timings: dict[str, float] = {}
    warnings: list[str] = []

    def timed(name, fn, *a, **k):
        step(name)
        t0 = time.perf_counter()
        out = fn(*a, **k)
        timings[name] = round(time.perf_counter() - t0, 4)
        return out

    if np.ptp(np.asarray(signals.u)) == 0:
        raise IdentifiabilityError(
            f"input {signals.names.get('u')!r} is constant: it does not excite the model"
        )
    methods = list(spec.methods)
    grid = make_grid(signals, spec.intersample)
    grid_note = describe_grid(signals, grid)
    if grid.rows is not None:
        skipped = [m for m in methods if m in ("nc-ls", "rls")]
        if skipped and len(skipped) == len(methods):
            raise SpecError(
                f"{', '.join(skipped)} need uniform sampling (v̂ is filtered sample by sample); "
                "this log is non-uniform: use ls, srivc or oe, or pass --resample DT"
            )
        for m in skipped:
            methods.remove(m)
            warnings.append(
                f"{m}: skipped — it needs uniform sampling and this log is non-uniform "
                "(ls, srivc and oe fit it exactly; --resample DT would allow all methods)"
            )
    N = signals.n_samples
    k_est, val_info = N, None
    if spec.validate is not None:
        k_est = int(round(N * (1 - spec.validate)))
        if N - k_est < MIN_VALIDATION or k_est < MIN_VALIDATION:
            raise SpecError(
                f"--validate {spec.validate:g} leaves {k_est} estimation and {N - k_est} "
                f"validation samples; each part needs at least {MIN_VALIDATION}"
            )
        val_info = {
            "kind": "fraction",
            "fraction": spec.validate,
            "n_estimation": k_est,
            "n_validation": N - k_est,
            "t_start": float(signals.t[k_est]),
        }
    est_grid = grid.head(k_est) if k_est < N else grid
    val_grid = None
    if validation is not None:
        val_grid = make_grid(validation, spec.intersample)
        if validation.n_samples < MIN_VALIDATION:
            raise SpecError(
                f"validation data has {validation.n_samples} samples; it needs at least "
                f"{MIN_VALIDATION}"
            )
        val_info = {
            "kind": "data",
            "path": validation.source.path,
            "sha256": validation.source.sha256,
            "n_estimation": N,
            "n_validation": validation.n_samples,
            "note": "simulated from rest (x(0) = 0): the file's initial state is unknown",
        }
    ic = bool(spec.ic)
    if ic:
        no_ic = [m for m in methods if m not in ("ls", "srivc", "oe")]
        if no_ic:
            warnings.append(
                f"{', '.join(no_ic)}: x(0) is not estimated by "
                f"{'these methods' if len(no_ic) > 1 else 'this method'} (--ic applies to ls, "
                "srivc and oe)"
            )

    def score(est):
        """fit % on the estimation part, on the validation part (or None), σ̂² (estimation
        part), and the model's output at the samples and on the validation data (or None) —
        each simulation once. ``est`` must be stable."""
        ys = grid.at_samples(predict(est, grid))
        y = np.asarray(signals.y)
        fp = fit_percent(y[:k_est], ys[:k_est])
        s2 = float(np.mean((y[:k_est] - ys[:k_est]) ** 2))
        vfp = yv = None
        if val_info is not None and val_info["kind"] == "fraction":
            vfp = fit_percent(y[k_est:], ys[k_est:])
        elif val_grid is not None:  # another record: its initial state is unknown
            yv = val_grid.at_samples(predict(replace(est, x0=None), val_grid))
            vfp = fit_percent(np.asarray(validation.y), yv)
        return fp, vfp, s2, ys, yv

    from .search import search_alpha, search_order

    order_search = alpha_search = None
    prior = None  # a srivc estimate of the chosen structure that a search already made
    n, m, alpha = spec.n, spec.m, spec.alpha
    if "auto" in (n, m):
        n_values = range(1, spec.max_order + 1) if n == "auto" else [n]
        m_values = range(1, spec.max_order + 1) if m == "auto" else [m]
        order_search = timed(
            "order search",
            search_order,
            est_grid,
            alpha=alpha,
            n_values=n_values,
            m_values=m_values,
            ic=ic,
            prefilter=spec.prefilter,
            score=score,
            tol=spec.srivc_tol,
            max_iter=spec.srivc_max_iter,
            progress=step,
        )
        n, m = order_search.chosen
        alpha_search = order_search.alpha_searches.get((n, m))
        prior = order_search.estimates.get((n, m))
    if alpha == "auto" and alpha_search is None:
        alpha_search = timed(
            "alpha search",
            search_alpha,
            est_grid,
            n,
            m,
            ic=ic,
            prefilter=spec.prefilter,
            tol=spec.srivc_tol,
            max_iter=spec.srivc_max_iter,
            progress=step,
        )
    if alpha_search is not None:
        alpha = alpha_search.alpha
        prior = alpha_search.estimate  # with the joint (θ, α) covariance
        if alpha_search.hit_bound:
            warnings.append(f"alpha: {alpha_search.note.split('; ')[-1]}")
    structure = ModelStructure(alpha, n, m)
    n_par = structure.n_params + (structure.n if ("nc-ls" in methods or "rls" in methods) else 0)
    if k_est <= n_par:
        raise IdentifiabilityError(
            f"need more samples than parameters: {k_est} samples for {n_par} parameters"
        )
    if spec.ao is not None and len(spec.ao) != structure.n:
        raise SpecError(f"ao must have n={structure.n} coefficients, got {len(spec.ao)}")
    fspec, note = resolve_filter(parse_filter(spec.prefilter), est_grid, structure)
    need_ic = ic and any(mm in methods for mm in ("ls", "srivc", "oe"))
    filt = timed(
        "prefilter",
        run_prefilter,
        est_grid,
        structure,
        fspec,
        intersample=spec.intersample,
        ic=need_ic,
    )
    results: dict = {}
    failures: dict = {}
    estimates: dict = {}
    for method in methods:
        try:
            est = timed(
                method,
                _estimate,
                method,
                filt,
                est_grid,
                structure,
                spec,
                estimates,
                ic=ic,
                prior=prior,
                alpha_free=alpha_search is not None,
            )
        except IdentifiabilityError as exc:
            if len(methods) == 1:
                raise
            failures[method] = str(exc)
            warnings.append(f"{method}: failed — {exc}")
            continue
        estimates[method] = est
        warnings.extend(w if w.startswith(method) else f"{method}: {w}" for w in est.notes)
        if est.cond >= COND_WARN and method not in ("oe",):
            warnings.append(
                f"{method}: the input barely excites the model (condition number "
                f"{est.cond:.2g} ≥ {COND_WARN:.0e}); the estimates are poorly determined — "
                "see their standard errors, or use a richer input"
            )
        results[method] = timed(
            f"simulate {method}",
            _method_result,
            est,
            signals,
            k_est,
            score,
            validation,
            warnings,
        )
    if not results:
        raise IdentifiabilityError(
            "every method failed: " + "; ".join(f"{k}: {v}" for k, v in failures.items())
        )
    selected, reason = _select(results, methods, validated=val_info is not None)
    if selected is None:
        warnings.append("no method gave a stable model; nothing is selected")
    observer, observer_fixed, obs_note = _observers(
        results, selected, grid, structure, spec, k_est, timed
    )
    return RunRecord(
        spec=spec,
        signals=signals,
        structure=structure,
        filter_spec=fspec,
        filter_note=note,
        results=results,
        selected=selected,
        selection_rule=SELECTION_RULE,
        observer=observer,
        observer_fixed=observer_fixed,
        observer_note=obs_note,
        warnings=tuple(warnings),
        timings=timings,
        selection_reason=reason,
        n_estimation=k_est,
        validation=val_info,
        grid_note=grid_note,
        alpha_search=alpha_search,
        order_search=order_search,
    )


def _estimate(method, filt, grid, structure, spec, done, *, ic, prior, alpha_free):
    """One estimator; srivc starts from ls (run here if not requested), oe from srivc.

    ``prior`` is a srivc estimate of this structure a search already made; srivc returns it
    when it converged rather than fitting again; ``alpha_free``: α was searched, so oe refines
    it jointly."""
    from .estimate import (
        least_squares,
        noise_compensated_ls,
        output_error,
        recursive_ls,
        srivc,
        stabilise,
    )

    if method == "ls":
        return least_squares(filt, ic=ic)
    if method == "nc-ls":
        return noise_compensated_ls(filt, tol=spec.nc_tol, max_iter=spec.nc_max_iter)
    if method == "rls":
        return recursive_ls(
            filt, theta0=spec.theta0, p0=spec.p0, v0=spec.v0, forgetting=spec.forgetting
        )
    if method == "srivc":
        if prior is not None and prior.structure == structure and prior.converged:
            return prior
        start = done.get("ls") or least_squares(filt, ic=ic)
        return srivc(
            grid,
            structure,
            start.a,
            start.b,
            x00=start.x0,
            ic=ic,
            tol=spec.srivc_tol,
            max_iter=spec.srivc_max_iter,
        )
    if method == "oe":
        start = done.get("srivc") or _estimate(
            "srivc", filt, grid, structure, spec, done, ic=ic, prior=prior, alpha_free=alpha_free
        )
        a0, _ = stabilise(start.a, structure.alpha)  # oe needs a stable start
        return output_error(
            grid,
            structure,
            a0,
            start.b,
            x00=start.x0,
            ic=ic,
            alpha_free=alpha_free,
        )
    raise ValueError(method)  # pragma: no cover - methods are validated by PipelineSpec


def _method_result(est, signals, k_est, score, validation, warnings):
    from .types import MethodResult
    from .validation import residual_test

    margin = est.tf().stability_margin()
    if not margin > 0:
        warnings.append(
            f"{est.method}: the estimated model is unstable (Matignon margin {margin:.3g} rad); "
            "it is not simulated"
        )
        return MethodResult(est, None, None, None, float(margin))
    y = np.asarray(signals.y)
    fp, vfp, s2, ys, yv = score(est)
    rms = float(np.sqrt(s2))
    # residual analysis on the held-out data when there is some, else on the estimation data
    if yv is not None:
        e, u = np.asarray(validation.y) - yv, np.asarray(validation.u)
    elif k_est < y.size:
        e, u = y[k_est:] - ys[k_est:], np.asarray(signals.u)[k_est:]
    else:
        e, u = y - ys, np.asarray(signals.u)
    try:
        rt = residual_test(e, u)
    except FidError as exc:
        rt = None
        warnings.append(f"{est.method}: no residual test — {exc}")
    return MethodResult(est, ys, fp, rms, float(margin), vfp, rt)


def _select(results, methods, *, validated):
    stable = [
        m
        for m in methods
        if m in results
        and results[m].fit_percent is not None
        and np.isfinite(results[m].fit_percent)
    ]
    pool = [m for m in stable if results[m].estimate.converged] or stable
    if not pool:
        return None, "no method gave a stable model"

    def key(m):
        r = results[m]
        v = r.validation_fit_percent if validated else r.fit_percent
        return v if v is not None and np.isfinite(v) else -np.inf

    sel = max(pool, key=key)
    what = "validation fit" if validated else "fit on the estimation data"
    others = ", ".join(f"{m} {key(m):.2f} %" for m in pool if m != sel)
    reason = f"{sel}: highest {what} ({key(sel):.2f} %)" + (f"; {others}" if others else "")
    left = [m for m in stable if m not in pool]
    if left:
        reason += f"; not converged: {', '.join(left)}"
    return sel, reason


def _observers(results, selected, grid, structure, spec, k_est, timed):
    """The fixed observer (selected batch estimate) and the adaptive one (rls trajectory, held
    after the estimation part), on the grid, returned at the samples."""
    from .observe import default_ao, observer_bank, run_observer

    batch = ("ls", "nc-ls", "srivc", "oe")
    ref = results[selected].estimate if selected else next(iter(results.values())).estimate
    if spec.ao is not None:
        ao, obs_note = np.asarray(spec.ao, dtype=float), "a_o given"
    else:
        ao, w = default_ao(ref.a)
        obs_note = (
            f"a_o places every observer root at -{w:.4g} (largest |λ| of the "
            f"{ref.method} estimate's denominator)"
        )
    tg = grid.dt * np.arange(grid.n_grid)
    fixed_src = selected if selected in batch else next((m for m in batch if m in results), None)
    observer_fixed = observer = None
    banks: dict = {}

    def bank_for(alpha):
        if alpha not in banks:
            banks[alpha] = observer_bank(ao, alpha, grid.dt, grid.n_grid)
        return banks[alpha]

    def at_samples(o):
        if grid.rows is None:
            return o
        r = grid.rows
        return replace(
            o, x_hat=o.x_hat[r], y_hat=o.y_hat[r], innovation=o.innovation[r], gains=o.gains[r]
        )

    if fixed_src is not None:
        e = results[fixed_src].estimate
        observer_fixed = at_samples(
            timed(
                "observer (fixed)",
                run_observer,
                tg,
                grid.u,
                grid.y,
                alpha=e.structure.alpha,
                ao=ao,
                a_traj=e.a,
                b_traj=e.b,
                intersample=spec.intersample,
                adaptive=False,
                bank=bank_for(e.structure.alpha),
            )
        )
    if "rls" in results:
        r = results["rls"].estimate
        n = structure.n
        traj = r.trajectory_ab
        if traj.shape[0] < grid.n_grid:  # held after the estimation part
            traj = np.vstack([traj, np.repeat(traj[-1:], grid.n_grid - traj.shape[0], axis=0)])
        observer = at_samples(
            timed(
                "observer (adaptive)",
                run_observer,
                tg,
                grid.u,
                grid.y,
                alpha=structure.alpha,
                ao=ao,
                a_traj=traj[:, :n],
                b_traj=traj[:, n:],
                intersample=spec.intersample,
                adaptive=True,
                bank=bank_for(structure.alpha),
            )
        )
        if k_est < grid.n_grid:
            obs_note += (
                "; the adaptive observer holds the last rls estimate after the estimation part"
            )
    return observer, observer_fixed, obs_note
