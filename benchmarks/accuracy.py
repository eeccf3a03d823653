"""fid accuracy study: `make bench-accuracy` runs Monte Carlo fits of the paper's example.

Plant (Wei et al. 2015, section 4): G(s) = (s^0.6 + 2) / (s^1.2 + 5 s^0.6 + 10), α = 0.6, so
a = [5, 10], b = [1, 2]. Each seed simulates a multisine record with the exact simulator behind
`fid simulate` (``fid.pipeline.simulate_run``, dt = 0.01 s, x(0) = 0) plus white output noise σ,
and fits it with ``fid.pipeline.fit_run`` (n = m = 2, prefilter svf:4,4). SNR = 10·log10(var(
y_clean)/σ²). For every case × method × parameter the table gives the mean error (estimate −
truth), its std over seeds, |mean|/std, the mean reported standard error and the coverage of the
95 % interval ±1.96·(reported std). Targets are checked and printed as PASS/FAIL; a seed that
raises is counted, not fatal. Seeds are 0..N-1; fits run on 2 worker processes. With α unknown,
srivc's a, b SE come from the α search's joint (θ, α) Gauss–Newton covariance, as oe's do.
Cases 1 and 2 share seeds, so inputs and noise shapes (σ only scales it): their ratios agree.
They run 4× the seeds (200 by default): the input is the same multisine in every seed, and the
spread of 50 noise draws is itself uncertain by ±10 % (seeds 0–49 happen to scatter 0.7–0.9× the
Cramér–Rao bound, seeds 100–199 1.2×), which decides a 90–98 % coverage check. The CRB column is
σ(JᵀJ)^{-1/2}, J = ∂ŷ/∂θ at the truth for this input: the best any unbiased estimator can do.

    python benchmarks/accuracy.py [--seeds 50] [--quick] [--out bench_out/accuracy.json]
                                  [--fleet-seeds 20] [--only-fleet]
                                  [--masking-seeds 10] [--only-masking]
                                  [--delay-seeds 60] [--only-delay]
                                  [--miso-seeds 200] [--only-miso]
                                  [--offsets-seeds 100] [--only-offsets]
                                  [--real] [--real-timeout 300]

The dead-time study (``benchmarks/accuracy_delay.py``, after the band study) fits the plant
with a transport delay τ = 0.37 s and 0.437 s, given and estimated, and α and τ together.

The several-input study (benchmarks/accuracy_miso.py, before the real logs) fits a two-input
plant with a common denominator at 30 dB with srivc and oe and checks bias and 95 % coverage.

The operating-point study (``benchmarks/accuracy_offsets.py``, after the fleet study): a step
test from rest with y0 estimated and a log far from rest fitted with the default ``--ic auto``.

The real-log study (benchmarks/real_logs.py, last; ``--real`` runs only it) fits the measured
logs of benchmarks/data/real/ with fid's fully automatic command as a whole process and with
an integer-order reference (ARX → OE, orders by BIC), on the same split with the same fit %.

The masking study (``masking_study``, ``--only-masking``; issue 20) draws the issue's fleet at
each seed: 30 units of the paper's plant, one log each (60 s at dt 0.01, multisine, noise
0.01: std a2 ≈ 0.18), a2 with a 1 % unit-to-unit spread (≈ 0.1) and units U05, U12, U19 with
a2 + 2 (~9σ), every log fitted (ls, srivc) by the batch task and the fleet flagged at 0.01.
Before the robust start (median/MAD) fid batch flagged none of the three (p 0.88, 0.10, 0.50);
the table gives the shifted units found and the other units flagged, per seed.

The fleet study (``fleet_study``, after the Monte Carlo above) draws the fleet demo of
``make fleet-demo`` (fid/batch/_demo.py: 30 logs, 3 units shifted, 1 drifting) at each seed,
fits every log with the batch task (``fid.batch.run_log``) and counts, at the stated
false-alarm rate 0.01: the shifted units found, the drifting unit found, and the false alarms
(any other unit flagged) — the fraction of fleets with a false alarm should be ≤ 0.01.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

PLANT = dict(num=[1, 2], den=[1, 5, 10], alpha=0.6, x0=None, input="multisine", dt=0.01)
TRUTH = {"a1": 5.0, "a2": 10.0, "b1": 1.0, "b2": 2.0, "alpha": 0.6}
ALL = "ls,nc-ls,rls,srivc,oe"
# name, σ, N, α given (or "auto"), methods, max seeds (None: all)
CASES = [
    ("31 dB", 0.01, 10**4, 0.6, ALL, None),
    ("21 dB", 0.03, 10**4, 0.6, ALL, None),
    ("alpha unknown, 31 dB, N=1e4", 0.01, 10**4, "auto", "srivc,oe", None),
    ("alpha unknown, 31 dB, N=1e5", 0.01, 10**5, "auto", "srivc", 6),
]


def plant_signals(N: int, sigma: float, seed: int):
    """The paper's plant (PLANT, dt = 0.01 s) over N samples with noise σ, as Signals, and the
    simulated columns (y_clean among them)."""
    from fid.pipeline import simulate_run
    from fid.types import Signals, Source

    c = simulate_run(**PLANT, duration=(N - 1) * 0.01, noise_std=sigma, seed=seed).columns
    names = {"t": "t", "u": "u", "y": "y"}
    return Signals(c["t"], c["u"], c["y"], names, Source("mc", "", "csv"), 0.01), c


def run_one(case: tuple, seed: int) -> dict:
    """Simulate and fit one seed; returns plain numbers (or the error) for the parent."""
    from fid.pipeline import fit_run
    from fid.spec import build_spec

    name, sigma, N, alpha, methods, _ = case
    try:
        sig, c = plant_signals(N, sigma, seed)
        spec = build_spec(None, alpha=alpha, n=2, m=2, methods=methods, prefilter="svf:4,4")
        t0 = time.perf_counter()
        rec = fit_run(sig, spec)
        fit_s = time.perf_counter() - t0
    except Exception as exc:  # counted and reported, never fatal
        return {"case": name, "seed": seed, "error": f"{type(exc).__name__}: {exc}"}
    snr = float(10 * np.log10(np.var(c["y_clean"]) / sigma**2))
    out = {"case": name, "seed": seed, "fit_s": fit_s, "snr_db": snr, "methods": {}}
    for m, res in rec.results.items():
        e = res.estimate
        est = dict(zip(("a1", "a2", "b1", "b2"), [*e.a, *e.b], strict=True))
        se = dict(zip(("a1", "a2", "b1", "b2"), [*e.std_a, *e.std_b], strict=True))
        r = {"est": est, "se": se, "converged": bool(e.converged), "corr_alpha_a1": None}
        if alpha == "auto" and m == "srivc" and rec.alpha_search is not None:
            s = rec.alpha_search
            est["alpha"], se["alpha"], r["corr_alpha_a1"] = s.alpha, s.std, s.corr_a1
        elif alpha == "auto" and e.alpha_estimated:
            est["alpha"], se["alpha"] = e.structure.alpha, e.std_alpha
            r["corr_alpha_a1"] = e.correlation("alpha", "a1")
        r["est"] = {k: float(v) for k, v in est.items()}
        r["se"] = {k: (None if v is None else float(v)) for k, v in se.items()}
        out["methods"][m] = r
    return out


def outcome(fut, case: str, seed: int) -> dict:
    """A job's result; a worker that died (e.g. out of memory) counts as a failed seed."""
    try:
        return fut.result()
    except Exception as exc:
        return {"case": case, "seed": seed, "error": f"{type(exc).__name__}: {exc}"}


def fnum(x, spec=".3g"):
    return "-" if x is None or not np.isfinite(x) else format(x, spec)


def stats(runs: list, method: str, p: str) -> dict | None:
    """Error statistics of parameter p over the seeds where method estimated it."""
    rows = [r["methods"][method] for r in runs if p in r["methods"].get(method, {}).get("est", {})]
    if not rows:
        return None
    err = np.array([r["est"][p] - TRUTH[p] for r in rows])
    se = np.array([np.nan if r["se"][p] is None else r["se"][p] for r in rows])
    mean, std = float(err.mean()), float(err.std(ddof=1)) if len(err) > 1 else float("nan")
    corr = [r["corr_alpha_a1"] for r in rows if r["corr_alpha_a1"] is not None]
    return {
        "n": len(err),
        "mean_err": mean,
        "std": std,
        "ratio": abs(mean) / std,
        "mean_se": float(np.nanmean(se)) if np.isfinite(se).any() else None,
        "coverage": float(np.mean(np.abs(err) <= 1.96 * se)),  # NaN SE counts as a miss
        "mean_abs_err": float(np.abs(err).mean()),
        "mean_corr_a1": float(np.mean(corr)) if corr and p == "alpha" else None,
    }


def print_table(title: str, header: list, rows: list, left: int = 1) -> None:
    """Plain aligned text; the first `left` columns left-aligned, the rest right-aligned."""
    w = [max([len(str(h))] + [len(str(r[i])) for r in rows]) for i, h in enumerate(header)]

    def line(cells):
        return "  ".join(
            str(c).ljust(x) if i < left else str(c).rjust(x)
            for i, (c, x) in enumerate(zip(cells, w, strict=True))
        )

    print(f"\n{title}\n{line(header)}\n{'  '.join('-' * x for x in w)}")
    for r in rows:
        print(line(r))


def crb(sigma: float, N: int) -> dict:
    """Cramér–Rao standard deviations of a1, a2, b1, b2 for white output noise σ on this
    input (the same multisine in every seed)."""
    from fid.estimate._output_error import OutputErrorModel
    from fid.prefilter import make_grid
    from fid.types import ModelStructure

    sig, _ = plant_signals(N, 0.0, 0)
    model = OutputErrorModel(
        make_grid(sig, "zoh"), ModelStructure(0.6, 2, 2), ic=False, alpha_free=False
    )
    _, J = model.jacobian(np.array([5.0, 10.0, 1.0, 2.0]))
    sd = sigma * np.sqrt(np.diag(np.linalg.inv(J.T @ J)))
    return dict(zip(("a1", "a2", "b1", "b2"), sd.tolist(), strict=True))


def summarize(case: tuple, runs: list, tables: dict, checks: list) -> dict:
    """One case: its rows of the three tables, its target checks and its JSON record."""
    name, sigma, N, alpha, methods, _ = case
    bound = crb(sigma, N) if alpha != "auto" else {}
    ok = [r for r in runs if "error" not in r]
    failed = {r["seed"]: r["error"] for r in runs if "error" in r}
    snr = float(np.mean([r["snr_db"] for r in ok])) if ok else float("nan")
    med = float(np.median([r["fit_s"] for r in ok])) if ok else float("nan")
    row = [name, sigma, f"{N:.0e}", alpha, len(ok), len(failed), fnum(snr, ".1f"), fnum(med, ".2f")]
    tables["cases"].append(row)
    rec = dict(sigma=sigma, N=N, alpha=alpha, n_ok=len(ok), failed=failed, snr_db=snr)
    rec.update(median_fit_s=med, methods={}, runs=ok)

    def check(what: str, value: str, passed: bool) -> None:
        checks.append((f"{name} {what}", value, bool(passed)))

    for m in methods.split(","):
        got = [r["methods"][m] for r in ok if m in r["methods"]]
        nc = sum(not g["converged"] for g in got)
        mres = rec["methods"][m] = {"n": len(got), "non_converged": nc}
        for p in ("a1", "a2", "b1", "b2", "alpha"):
            st = mres[p] = stats(ok, m, p)
            if st is None:
                del mres[p]
                if (p == "alpha") == (alpha == "auto") and m in ("srivc", "oe"):
                    check(f"{m} {p}: estimated in some seed", "no estimates", False)
                continue
            cover, ratio = f"{100 * st['coverage']:.0f}%", f"{st['ratio']:.3f}"
            fmt = (("mean_err", "+.3g"), ("std", ".3g"), ("ratio", ".2f"), ("mean_se", ".3g"))
            cr = bound.get(p)
            st["crb"] = cr
            crb_cells = [fnum(cr, ".3g"), "-" if cr is None else f"{st['std'] / cr:.2f}"]
            row = [
                name,
                m,
                p,
                *(fnum(st[key], f) for key, f in fmt),
                *crb_cells,
                cover,
                f"{nc}/{len(got)}",
            ]
            tables["params"].append(row)
            if alpha != "auto" and m in ("srivc", "oe"):
                check(f"{m} {p}: |mean| < 0.3·std", ratio, st["ratio"] < 0.3)
                check(f"{m} {p}: 95% coverage in 90–98%", cover, 0.90 <= st["coverage"] <= 0.98)
            if p != "alpha":
                continue
            mean_sd = f"{0.6 + st['mean_err']:.4f} ± {st['std']:.4f}"
            abs_err = f"{st['mean_abs_err']:.4f}"
            corr = fnum(st["mean_corr_a1"], ".3f")
            tables["alpha"].append(
                [name, m, mean_sd, fnum(st["mean_se"], ".4f"), corr, abs_err, cover]
            )
            if N == 10**4:
                check(f"{m} α: std ≤ 0.02", f"{st['std']:.4f}", st["std"] <= 0.02)
                check(f"{m} α: |mean−0.6| < 0.3·std", ratio, st["ratio"] < 0.3)
            else:
                check(f"{m} α: mean |α̂−0.6| < 0.005", abs_err, st["mean_abs_err"] < 0.005)
    return rec


def run_band(seed: int, sigma: float = 0.01, N: int = 10**4) -> dict:
    """One seed of the frequency-band study: srivc's G(jω) and its delta-method σ on the grid
    of the excited band (the input is the same multisine in every seed, so is the grid)."""
    from fid.pipeline import fit_run
    from fid.spec import build_spec

    try:
        sig, _ = plant_signals(N, sigma, seed)
        spec = build_spec(None, alpha=0.6, n=2, m=2, methods="srivc", prefilter="svf:4,4")
        fr = fit_run(sig, spec).frequency
        r = fr.methods["srivc"]
    except Exception as exc:  # counted and reported, never fatal
        return {"seed": seed, "error": f"{type(exc).__name__}: {exc}"}
    inb = fr.grid.in_band
    return {
        "seed": seed,
        "omega": fr.grid.omega[inb].tolist(),
        "mag": r.magnitude_db[inb].tolist(),
        "phase": r.phase_deg[inb].tolist(),
        "std_db": r.std_db[inb].tolist(),
        "std_deg": r.std_deg[inb].tolist(),
    }


def band_study(seeds: int) -> tuple[list, list]:
    """Monte Carlo check of the 95 % Bode band (issue 11): its width (±1.96 σ of the delta
    method) against ±1.96 × the spread of G(jω) over noise seeds, srivc at 31 dB, N = 1e4.
    Returns the table rows and the checks (target: within 20 %, median over the band)."""
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        runs = list(pool.map(run_band, range(seeds)))
    ok = [r for r in runs if "error" not in r]
    rows, checks = [], []
    if len(ok) < 3:
        return rows, [("frequency band: too few seeds", f"{len(ok)} ok", False)]
    for what, key, std in (("magnitude dB", "mag", "std_db"), ("phase deg", "phase", "std_deg")):
        vals = np.array([r[key] for r in ok])
        spread = vals.std(axis=0, ddof=1)
        reported = np.mean([r[std] for r in ok], axis=0)
        ratio = reported / spread
        rows.append(
            [
                what,
                str(len(ok)),
                fnum(np.median(2 * Z95 * spread)),
                fnum(np.median(2 * Z95 * reported)),
            ]
            + [fnum(np.median(ratio)), fnum(ratio.min()), fnum(ratio.max())]
        )
        checks.append(
            (
                f"frequency band width / Monte Carlo, {what} (median over the band, within 20 %)",
                f"{np.median(ratio):.3f} (range {ratio.min():.2f}…{ratio.max():.2f})",
                bool(abs(np.median(ratio) - 1) <= 0.2),
            )
        )
    return rows, checks


Z95 = 1.959963984540054


def print_band(rows: list, checks: list) -> None:
    print_table(
        "frequency response band (srivc, 31 dB, N = 1e4, over the excited band): 95 % width "
        "from the seeds' spread vs the delta method's, ratio = reported σ / spread",
        ["quantity", "seeds", "MC width", "band width", "ratio median", "min", "max"],
        rows,
    )
    for desc, val, passed in checks:
        print(f"  {'PASS' if passed else 'FAIL'}  {desc}  {val}")


def fleet_trial(seed: int) -> dict:
    """One fleet of the demo at ``seed``: what the fleet report flagged against the truth."""
    import shutil
    import tempfile

    from fid import build_spec
    from fid.app.commands import summarise_dir
    from fid.batch import pipeline_hash, run_log
    from fid.batch._demo import make_fleet, write_pipeline

    d = Path(tempfile.mkdtemp(prefix="fid-fleet-"))
    try:
        truth = make_fleet(d / "logs", seed=seed)
        spec = build_spec(write_pipeline(d / "fleet.toml"))
        ph = pipeline_hash(spec, reports=None)
        (d / "runs").mkdir()
        failed = 0
        for f in truth["files"]:
            r = run_log(f, Path(f).stem, str(d / "runs"), spec, pipeline_sha256=ph, reports=None)
            failed += r["status"] != "ok"
        rows = summarise_dir(
            d / "runs", d / "summary.csv", time_pattern=truth["time_pattern"],
            unit_pattern=truth["unit_pattern"], false_alarm=0.01,
        )  # fmt: skip
    finally:
        shutil.rmtree(d, ignore_errors=True)
    flagged = {r.fleet["unit"]: r.fleet["outlier_params"] for r in rows if r.fleet["outlier"]}
    drifting = {r.fleet["unit"] for r in rows if r.fleet["drift"]}
    want, drift_unit = truth["outliers"], truth["drifting"][0]
    return {
        "seed": seed,
        "failed_logs": failed,
        "shifted_found": sum(flagged.get(u) == p for u, p in want.items()),
        "shifted_found_any_param": sum(u in flagged for u in want),
        "drift_found": drift_unit in drifting,
        "false_outliers": sorted(u for u in flagged if u not in want),
        "false_drift": sorted(u for u in drifting if u != drift_unit),
    }


MASK_SHIFTED = ("U05", "U12", "U19")


def masking_trial(seed: int) -> dict:
    """One issue-20 fleet at ``seed`` (module doc): what the outlier test flagged."""
    import shutil
    import tempfile

    from fid import build_spec
    from fid.app.commands import simulate_to_file, summarise_dir
    from fid.batch import pipeline_hash, run_log

    rng = np.random.default_rng(seed)
    d = Path(tempfile.mkdtemp(prefix="fid-mask-"))
    try:
        (d / "logs").mkdir()
        (d / "runs").mkdir()
        spec = build_spec(alpha=0.6, n=2, m=2, methods="ls,srivc")
        ph = pipeline_hash(spec, reports=None)
        for u in range(1, 31):
            unit = f"U{u:02d}"
            a2 = 10.0 * (1 + 0.01 * rng.standard_normal()) + (2.0 if unit in MASK_SHIFTED else 0)
            f = d / "logs" / f"{unit}_log.csv"
            simulate_to_file(
                f, num=[1.0, 2.0], den=[1.0, 5.0, a2], alpha=0.6, dt=0.01, duration=60.0,
                noise_std=0.01, input="multisine", seed=seed * 100 + u, force=True,
            )  # fmt: skip
            run_log(str(f), f.stem, str(d / "runs"), spec, pipeline_sha256=ph, reports=None)
        rows = summarise_dir(
            d / "runs", d / "summary.csv", unit_pattern=r"^(?P<unit>U\d+)_", false_alarm=0.01
        )
    finally:
        shutil.rmtree(d, ignore_errors=True)
    fleet = [r.fleet for r in rows]
    flagged = sorted(f["unit"] for f in fleet if f["outlier"])
    return {
        "seed": seed,
        "found": sum(u in flagged for u in MASK_SHIFTED),
        "false": [u for u in flagged if u not in MASK_SHIFTED],
        "p": {f["unit"]: f["outlier_p"] for f in fleet if f["unit"] in MASK_SHIFTED},
        "moved": {f["unit"]: f["outlier_params"] for f in fleet if f["outlier"]},
    }


def _trials(trial, seeds: int) -> tuple[list[dict], float]:
    """``trial(seed)`` for seeds 0..seeds-1 on 2 worker processes: the results by seed, and the
    wall time."""
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        trials = sorted(pool.map(trial, range(seeds)), key=lambda r: r["seed"])
    return trials, time.perf_counter() - t0


def masking_study(seeds: int) -> dict:
    """The issue-20 fleet over seeds 0..seeds-1 on 2 worker processes (see the module doc)."""
    trials, wall = _trials(masking_trial, seeds)
    k = len(trials)
    res = {
        "seeds": k,
        "wall_s": wall,
        "shifted_detected": sum(t["found"] for t in trials) / (3 * k),
        "every_seed_all_three": all(t["found"] == 3 for t in trials),
        "fleets_with_a_false_alarm": sum(bool(t["false"]) for t in trials) / k,
        "trials": trials,
    }
    print_table(
        f"issue-20 fleet over {k} seeds (30 units, a2 spread 1 %, U05/U12/U19 a2 + 2; "
        "false-alarm rate 0.01)",
        ["seed", "shifted found", "others flagged", "p of U05, U12, U19"],
        [
            [
                t["seed"],
                f"{t['found']}/3",
                ", ".join(t["false"]) or "-",
                ", ".join(f"{t['p'][u]:.1e}" for u in MASK_SHIFTED),
            ]
            for t in trials
        ],  # fmt: skip
    )
    print(
        f"  {'PASS' if res['every_seed_all_three'] else 'FAIL'}  all three flagged at every "
        f"seed ({res['shifted_detected']:.0%}); fleets with a false alarm "
        f"{res['fleets_with_a_false_alarm']:.0%}; wall {res['wall_s']:.0f} s"
    )
    return res


def fleet_study(seeds: int) -> dict:
    """The fleet demo over seeds 0..seeds-1 on 2 worker processes (see the module doc)."""
    trials, wall = _trials(fleet_trial, seeds)
    k = len(trials)
    false_fleets = sum(bool(t["false_outliers"] or t["false_drift"]) for t in trials)
    res = {
        "seeds": k,
        "wall_s": wall,
        "shifted_detected": sum(t["shifted_found"] for t in trials) / (3 * k),
        "shifted_detected_any_param": sum(t["shifted_found_any_param"] for t in trials) / (3 * k),
        "drift_detected": sum(t["drift_found"] for t in trials) / k,
        "fleets_with_a_false_alarm": false_fleets / k,
        "exactly_right": sum(
            t["shifted_found"] == 3
            and t["drift_found"]
            and not t["false_outliers"]
            and not t["false_drift"]
            for t in trials
        )
        / k,  # fmt: skip
        "trials": trials,
    }
    import inspect

    from fid.batch._demo import make_fleet

    dflt = {k: v.default for k, v in inspect.signature(make_fleet).parameters.items()}
    print_table(
        f"fleet demo over {k} seeds (30 logs: 3 units shifted {dflt['shift']:g} SE, 1 drifting "
        f"{dflt['drift']:g} SE, spread {dflt['spread']:g} SE; false-alarm rate 0.01 per test)",
        ["quantity", "value"],
        [
            ["shifted units flagged, right parameter", f"{res['shifted_detected']:.1%}"],
            ["shifted units flagged", f"{res['shifted_detected_any_param']:.1%}"],
            ["drifting unit flagged", f"{res['drift_detected']:.1%}"],
            ["fleets with any false alarm", f"{res['fleets_with_a_false_alarm']:.1%}"],
            ["fleets flagged exactly right", f"{res['exactly_right']:.1%}"],
            ["wall", f"{res['wall_s']:.0f} s"],
        ],
    )
    return res


def delay_section(seeds: int) -> tuple[dict, list]:
    """The dead-time study (benchmarks/accuracy_delay.py) on 2 worker processes."""
    from accuracy_delay import delay_jobs, run_delay, summarize_delay

    jobs = delay_jobs(seeds)
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        futs = {pool.submit(run_delay, c, s): (c[0], s) for c, s in jobs}
        for i, _ in enumerate(as_completed(futs), 1):
            if i % max(len(jobs) // 10, 1) == 0 or i == len(jobs):
                print(
                    f"  {i}/{len(jobs)} delay fits, {time.perf_counter() - t0:.0f} s",
                    file=sys.stderr,
                )
    runs = [outcome(f, *futs[f]) for f in futs]
    rec, checks = summarize_delay(runs, print_table, fnum)
    for name, c in rec.items():
        for seed, err in c["failed"].items():
            print(f"  {name}: seed {seed} failed: {err}")
    rec["wall_s"] = time.perf_counter() - t0
    return rec, checks


def offsets(seeds: int) -> tuple[dict, list]:
    """The operating-point / x(0) study with its PASS/FAIL lines printed."""
    from accuracy_offsets import offsets_study

    res, checks = offsets_study(seeds, print_table)
    w = max((len(c[0]) for c in checks), default=0)
    for desc, val, passed in checks:
        print(f"  {'PASS' if passed else 'FAIL'}  {desc.ljust(w)}  {val}")
    return res, [{"check": d, "value": v, "pass": bool(p)} for d, v, p in checks]


def _save(a, name: str, doc) -> None:
    """Write one study's results as JSON beside ``--out`` and say where."""
    out = Path(a.out).with_name(name)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1, default=float))
    print(f"results: {out}")


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--seeds", type=int, default=50, help="seeds per case (default 50)")
    ap.add_argument("--quick", action="store_true", help="smoke run: 8 seeds (2 for N=1e5)")
    ap.add_argument("--out", default="bench_out/accuracy.json", help="JSON results path")
    ap.add_argument("--band-only", action="store_true", help="only the frequency-band study")
    ap.add_argument("--fleet-seeds", type=int, default=20, help="fleet demo seeds (default 20)")
    ap.add_argument("--only-fleet", action="store_true", help="only the fleet study")
    ap.add_argument("--masking-seeds", type=int, default=10, help="issue-20 fleets (10)")
    ap.add_argument("--only-masking", action="store_true", help="only the masking study")
    ap.add_argument("--delay-seeds", type=int, default=60, help="dead-time seeds (default 60)")
    ap.add_argument("--only-delay", action="store_true", help="only the dead-time study")
    ap.add_argument(
        "--offsets-seeds", type=int, default=100, help="operating-point seeds (default 100)"
    )
    ap.add_argument(
        "--only-offsets", action="store_true", help="only the operating-point / x(0) study"
    )
    ap.add_argument("--miso-seeds", type=int, default=200, help="several-input seeds (200)")
    ap.add_argument("--only-miso", action="store_true", help="only the several-input study")
    ap.add_argument("--noise-seeds", type=int, default=20, help="noise/feedback seeds (20)")
    ap.add_argument("--only-noise", action="store_true", help="only the noise/feedback study")
    ap.add_argument("--joint-seeds", type=int, default=20, help="several-log seeds (20)")
    ap.add_argument("--only-joint", action="store_true", help="only the several-log study")
    ap.add_argument("--real", action="store_true", help="only the real-log study")
    ap.add_argument(
        "--real-timeout", type=float, default=300.0, help="s per fid run on a real log (300)"
    )
    a = ap.parse_args()
    real_argv = ["--timeout", f"{a.real_timeout:g}", "--out"]
    real_argv.append(str(Path(a.out).with_name("real_logs.json")))
    if a.real:
        from real_logs import main as real_main

        real_main(real_argv)
        return
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # one BLAS thread per worker: 2 workers on 2 cores
    if a.only_delay:
        rec, dchecks = delay_section(6 if a.quick else a.delay_seeds)
        w = max((len(c[0]) for c in dchecks), default=0)
        for desc, val, passed in dchecks:
            print(f"  {'PASS' if passed else 'FAIL'}  {desc.ljust(w)}  {val}")
        print(f"{sum(c[2] for c in dchecks)}/{len(dchecks)} checks pass")
        rec["checks"] = [{"check": d, "value": v, "pass": bool(p)} for d, v, p in dchecks]
        _save(a, "delay_accuracy.json", rec)
        return
    if a.only_joint:
        from accuracy_joint import joint_study

        _save(a, "joint.json", joint_study(4 if a.quick else a.joint_seeds))
        return
    if a.only_noise:
        from accuracy_noise import noise_study

        _save(a, "noise.json", noise_study(4 if a.quick else a.noise_seeds))
        return
    if a.only_miso:
        from accuracy_miso import miso_study

        res = miso_study(8 if a.quick else a.miso_seeds)
        _save(a, "miso.json", res)
        return
    if a.only_offsets:
        res, ochecks = offsets(8 if a.quick else a.offsets_seeds)
        _save(a, "offsets.json", {**res, "checks": ochecks})
        return
    if a.band_only:
        rows, bchecks = band_study(8 if a.quick else a.seeds)
        print_band(rows, bchecks)
        return
    if a.only_masking:
        res = masking_study(2 if a.quick else a.masking_seeds)
        _save(a, "masking.json", res)
        return
    if a.only_fleet:
        res = fleet_study(4 if a.quick else a.fleet_seeds)
        _save(a, "fleet.json", res)
        return
    k = 8 if a.quick else a.seeds
    caps = {
        c[0]: (k if a.quick or c[3] == "auto" else 4 * k)
        if c[5] is None
        else min(k, 2 if a.quick else c[5])
        for c in CASES
    }
    jobs = sorted(((c, s) for c in CASES for s in range(caps[c[0]])), key=lambda j: -j[0][2])
    print(
        "fid accuracy — Monte Carlo on the paper example G = (s^0.6+2)/(s^1.2+5s^0.6+10), α = 0.6, "
        f"multisine, dt = 0.01 s, n = m = 2, prefilter svf:4,4\nseeds 0..N-1 per case; "
        f"SNR = 10·log10(var(y_clean)/σ²); {len(jobs)} fits on 2 worker processes"
    )
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # one BLAS thread per worker: 2 workers on 2 cores
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")  # fresh workers that see the variables above
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:  # long N=1e5 fits first
        futs = {pool.submit(run_one, c, s): (c[0], s) for c, s in jobs}
        for i, _ in enumerate(as_completed(futs), 1):  # progress on stderr
            if i % max(len(jobs) // 10, 1) == 0 or i == len(jobs):
                print(f"  {i}/{len(jobs)} fits, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    runs = [outcome(f, *futs[f]) for f in futs]
    wall = time.perf_counter() - t0

    tables, checks = {"cases": [], "params": [], "alpha": []}, []
    by_case = {c[0]: [r for r in runs if r["case"] == c[0]] for c in CASES}
    cases = {c[0]: summarize(c, by_case[c[0]], tables, checks) for c in CASES}
    result = {"wall_s": wall, "seeds": k, "cases": cases}
    print_table(
        "cases (median fit = fid.pipeline.fit_run wall time, simulation excluded)",
        ["case", "σ", "N", "α", "seeds ok", "failed", "SNR dB", "median fit s"],
        tables["cases"],
    )
    for name, c in result["cases"].items():
        for seed, err in c["failed"].items():
            print(f"  {name}: seed {seed} failed: {err}")
    print_table(
        "parameters: error = estimate − truth; std over seeds; SE = reported standard error; "
        "cover95 = share of seeds with |error| ≤ 1.96·SE; nc = fits not converged",
        [
            "case",
            "method",
            "param",
            "mean err",
            "std",
            "|mean|/std",
            "mean SE",
            "CRB",
            "std/CRB",
            "cover95",
            "nc",
        ],
        tables["params"],
        left=3,
    )
    print_table(
        "α estimated (srivc: the α search, fid.search.alpha_order; oe: α as a parameter)",
        ["case", "method", "α̂ mean ± std", "mean SE", "corr(α,a1)", "mean |α̂−0.6|", "cover95"],
        tables["alpha"],
        left=2,
    )
    print(
        f"\ntargets — with K seeds the SE of a mean is std/√K, so |mean| < 0.3·std is a "
        f"0.3·√K σ test (~{0.3 * np.sqrt(4 * k):.1f}σ at K = {4 * k}, "
        f"~{0.3 * np.sqrt(k):.1f}σ at K = {k}); a 95%-coverage share has binomial SE "
        f"≈ {100 * np.sqrt(0.95 * 0.05 / (4 * k)):.1f} points at K = {4 * k}"
    )
    band_rows, band_checks = band_study(k)
    print_band(band_rows, [])
    checks += band_checks
    result["delay"], delay_checks = delay_section(6 if a.quick else a.delay_seeds)
    checks += delay_checks
    w = max((len(c[0]) for c in checks), default=0)
    for desc, val, passed in checks:
        print(f"  {'PASS' if passed else 'FAIL'}  {desc.ljust(w)}  {val}")
    n_failed = sum(len(c["failed"]) for c in result["cases"].values())
    n_pass = sum(c[2] for c in checks)
    print(f"{n_pass}/{len(checks)} checks pass; {n_failed} seeds failed; wall {wall:.0f} s")
    result["checks"] = [{"check": d, "value": v, "pass": bool(p)} for d, v, p in checks]
    result["fleet"] = fleet_study(4 if a.quick else a.fleet_seeds)
    result["masking"] = masking_study(2 if a.quick else a.masking_seeds)
    result["offsets"], result["offsets"]["checks"] = offsets(8 if a.quick else a.offsets_seeds)
    from accuracy_miso import miso_study  # the several-input section (benchmarks/accuracy_miso.py)

    result["miso"] = miso_study(8 if a.quick else a.miso_seeds)
    from accuracy_noise import noise_study  # coloured noise and feedback (accuracy_noise.py)

    result["noise"] = noise_study(4 if a.quick else a.noise_seeds)
    from accuracy_joint import joint_study  # one model from several logs (accuracy_joint.py)

    result["joint"] = joint_study(4 if a.quick else a.joint_seeds)
    from real_logs import main as real_main  # the real-log section (benchmarks/real_logs.py)

    result["real_logs"] = real_main(real_argv)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, default=float))
    print(f"results: {out}")


if __name__ == "__main__":
    main()
