"""The one module that knows the order of the stages.

``simulate_run`` builds a model, an input and a noisy output; later stages add ``fit_run``
(io → prefilter → estimate → observe) with the report written by ``fid.report``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SpecError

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
    from .excitation import KINDS, excitation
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
    "among stable estimates whose iteration converged (all of them if none did), the one with "
    "the highest fit_percent (output of the model simulated from u alone); ties keep the order "
    "ls, nc-ls, rls"
)


def fit_percent(y: np.ndarray, y_hat: np.ndarray) -> float:
    """100·(1 - ‖y - ŷ‖/‖y - ȳ‖), the convention of MATLAB's compare, FOMCON and CONTSID."""
    den = np.linalg.norm(y - np.mean(y))
    if den == 0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / den))


def fit_run(signals, spec, *, progress=None):
    """io → prefilter → estimate → observe for one record; returns a :class:`RunRecord`.

    ``progress(stage)`` (optional) is called as each stage starts — the CLI draws a bar from it.
    """
    import time

    from .errors import IdentifiabilityError
    from .estimate import COND_WARN, least_squares, noise_compensated_ls, recursive_ls
    from .fractional import simulate
    from .observe import default_ao, observer_bank, run_observer
    from .prefilter import parse_filter, prefilter, resolve_filter
    from .types import MethodResult, ModelStructure, RunRecord

    step = progress or (lambda stage: None)
    timings: dict[str, float] = {}
    # what loading did (rows dropped, alignment, rates) is in fit.json's input.notes
    warnings: list[str] = []

    def timed(name, fn, *a, **k):
        step(name)
        t0 = time.perf_counter()
        out = fn(*a, **k)
        timings[name] = round(time.perf_counter() - t0, 4)
        return out

    structure = ModelStructure(spec.alpha, spec.n, spec.m)
    n_par = structure.n_params + (
        structure.n if ("nc-ls" in spec.methods or "rls" in spec.methods) else 0
    )
    if signals.n_samples <= n_par:
        raise IdentifiabilityError(
            f"need more samples than parameters: {signals.n_samples} samples for {n_par} parameters"
        )
    if np.ptp(np.asarray(signals.u)) == 0:
        raise IdentifiabilityError(
            f"input {signals.names.get('u')!r} is constant: it does not excite the model"
        )
    fspec, note = resolve_filter(parse_filter(spec.prefilter), signals, structure)
    filt = timed("prefilter", prefilter, signals, structure, fspec, intersample=spec.intersample)

    estimators = {
        "ls": lambda: least_squares(filt),
        "nc-ls": lambda: noise_compensated_ls(filt, tol=spec.nc_tol, max_iter=spec.nc_max_iter),
        "rls": lambda: recursive_ls(
            filt, theta0=spec.theta0, p0=spec.p0, v0=spec.v0, forgetting=spec.forgetting
        ),
    }
    u, y, t = np.asarray(signals.u), np.asarray(signals.y), np.asarray(signals.t)
    results = {}
    for method in spec.methods:
        est = timed(method, estimators[method])
        warnings.extend(f"{method}: {w}" for w in est.notes)
        if est.cond >= COND_WARN:
            warnings.append(
                f"{method}: the input barely excites the model (condition number of ΦᵀΦ "
                f"{est.cond:.2g} ≥ {COND_WARN:.0e}); the estimates are poorly determined — "
                "see their standard errors, or use a richer input"
            )
        G = est.tf()
        margin = G.stability_margin()
        if margin > 0:
            y_hat = timed(
                f"simulate {method}",
                lambda G=G: simulate(G, u, signals.dt, intersample=spec.intersample).y,
            )
            fp = fit_percent(y, y_hat)
            rms = float(np.sqrt(np.mean((y - y_hat) ** 2)))
        else:
            y_hat, fp, rms = None, None, None
            warnings.append(
                f"{method}: the estimated model is unstable (Matignon margin "
                f"{margin:.3g} rad); it is not simulated"
            )
        results[method] = MethodResult(est, y_hat, fp, rms, float(margin))

    stable = [
        m
        for m in spec.methods
        if results[m].fit_percent is not None and np.isfinite(results[m].fit_percent)
    ]
    pool = [m for m in stable if results[m].estimate.converged] or stable
    selected = max(pool, key=lambda m: results[m].fit_percent) if pool else None
    if selected is None:
        warnings.append("no method gave a stable model; nothing is selected")

    # observer: a_o given, or every root at -ω_o from the selected (else first) estimate
    ref = results[selected or spec.methods[0]].estimate
    if spec.ao is not None:
        ao, obs_note = np.asarray(spec.ao, dtype=float), "a_o given"
    else:
        ao, w = default_ao(ref.a)
        obs_note = (
            f"a_o places every observer root at -{w:.4g} (largest |λ| of the "
            f"{ref.method} estimate's denominator)"
        )
    bank = observer_bank(ao, structure.alpha, signals.dt, signals.n_samples)
    fixed_src = (
        selected
        if selected in ("ls", "nc-ls")
        else (next((m for m in ("ls", "nc-ls") if m in results), None))
    )
    observer_fixed = None
    if fixed_src is not None:
        e = results[fixed_src].estimate
        observer_fixed = timed(
            "observer (fixed)",
            run_observer,
            t,
            u,
            y,
            alpha=structure.alpha,
            ao=ao,
            a_traj=e.a,
            b_traj=e.b,
            intersample=spec.intersample,
            adaptive=False,
            bank=bank,
        )
    observer = None
    if "rls" in results:
        r = results["rls"].estimate
        n = structure.n
        observer = timed(
            "observer (adaptive)",
            run_observer,
            t,
            u,
            y,
            alpha=structure.alpha,
            ao=ao,
            a_traj=r.trajectory_ab[:, :n],
            b_traj=r.trajectory_ab[:, n:],
            intersample=spec.intersample,
            adaptive=True,
            bank=bank,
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
    )
