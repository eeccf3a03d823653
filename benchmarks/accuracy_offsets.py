"""Monte Carlo rows for operating points and the initial state (issue 10, items 1-2), run by
``make bench-accuracy`` (``python benchmarks/accuracy.py --only-offsets`` runs only these).

Two studies, seeds 0..K-1, fits on 2 worker processes:

- **step test from rest with y0 ≠ 0**: G = 1/(s^0.8 + 1), u = 1 from t0 (u0 = 0), y0 = 20,
  30 dB (noise std = std(y − y0)/10^1.5), N = 1000 (dt = 0.01 s), ``--y0 estimate``, srivc and
  oe: mean error, spread, mean reported SE and the coverage of ±1.96 SE for a1, b1 and y0 (the
  issue: within 2σ);
- **a log far from rest, default options**: G = 1/(s^0.5 + 1), x(0) = 0.5, a PRBS, 35 dB,
  N = 2000, ``fid fit`` defaults (``--ic auto``): the selected model's largest relative
  parameter error (the issue: ≤ 1 %), how often auto kept x(0), and the same fits with
  ``--ic off`` for comparison.
"""

from __future__ import annotations

import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

Z95 = 1.959963984540054


def _signals(cols, y):
    from fid.types import Signals, Source

    t = cols["t"]
    return Signals(t=t, u=cols["u"], y=y, names={"t": "t", "u": "u", "y": "y"},
                   source=Source("mem", "", "csv"), dt=float(t[1] - t[0]))  # fmt: skip


def _noisy(run, snr_db, seed):
    c = run.columns
    sd = np.std(c["y_clean"]) / 10 ** (snr_db / 20)
    return c["y_clean"] + np.random.default_rng(10_000 + seed).standard_normal(c["t"].size) * sd


def step_trial(seed: int) -> dict:
    """One step test: each method's (estimate, SE) of a1, b1, y0 and the fit's wall time."""
    from fid import build_spec
    from fid.pipeline import fit_run
    from fid.pipeline.simulate import simulate_run

    run = simulate_run(num=[1.0], den=[1.0, 1.0], alpha=0.8, input="step", dt=0.01,
                       duration=9.99, y0=20.0)  # fmt: skip
    s = _signals(run.columns, _noisy(run, 30, seed))
    t0 = time.perf_counter()
    rec = fit_run(s, build_spec(alpha=0.8, n=1, m=1, y0="estimate", methods="srivc,oe"))
    out: dict = {"seed": seed, "wall": time.perf_counter() - t0}
    for m, r in rec.results.items():
        e = r.estimate
        out[m] = {"a1": (e.a[0] - 1.0, e.std_a[0]), "b1": (e.b[0] - 1.0, e.std_b[0]),
                  "y0": (e.y0 - 20.0, e.std_y0)}  # fmt: skip
    return out


def x0_trial(seed: int) -> dict:
    """One log far from rest: the selected model's largest relative error, auto and off."""
    from fid import build_spec
    from fid.pipeline import fit_run
    from fid.pipeline.simulate import simulate_run

    run = simulate_run(num=[1.0], den=[1.0, 1.0], alpha=0.5, x0=[0.5], input="prbs", dt=0.01,
                       duration=19.99, seed=seed)  # fmt: skip
    s = _signals(run.columns, _noisy(run, 35, seed))
    out: dict = {"seed": seed}
    for ic in ("auto", "off"):
        t0 = time.perf_counter()
        rec = fit_run(s, build_spec(alpha=0.5, n=1, m=1, ic=ic))
        e = rec.results[rec.selected].estimate
        out[ic] = {
            "err": float(max(abs(e.a[0] - 1.0), abs(e.b[0] - 1.0))),
            "kept": bool(rec.initial_state and rec.initial_state.estimated),
            "selected": rec.selected,
            "wall": time.perf_counter() - t0,
        }
    return out


def offsets_study(seeds: int, print_table) -> tuple[dict, list]:
    """Both studies over ``seeds`` seeds; prints their tables, returns (results, checks)."""
    ctx = multiprocessing.get_context("spawn")
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        steps = list(pool.map(step_trial, range(seeds)))
        far = list(pool.map(x0_trial, range(seeds)))
    wall = time.perf_counter() - t0
    rows, checks, res = [], [], {"seeds": seeds, "wall_s": wall, "step": {}, "x0": {}}
    for m in ("srivc", "oe"):
        for p in ("a1", "b1", "y0"):
            got = [t[m][p] for t in steps if m in t]
            err = np.array([g[0] for g in got])
            se = np.array([g[1] for g in got])
            cover = float(np.mean(np.abs(err) <= Z95 * se))
            within2 = float(np.mean(np.abs(err) <= 2 * se))
            mean, sd = float(err.mean()), float(err.std(ddof=1))
            res["step"][f"{m}.{p}"] = dict(
                mean=mean, std=sd, mean_se=float(se.mean()), cover95=cover, within_2se=within2,
                n=len(got),
            )  # fmt: skip
            rows.append([m, p, f"{mean:+.2e}", f"{sd:.2e}", f"{abs(mean) / sd:.2f}",
                         f"{se.mean():.2e}", f"{sd / se.mean():.2f}", f"{cover:.0%}",
                         f"{within2:.0%}"])  # fmt: skip
            checks.append((f"step test {m} {p}: 95 % interval covers 90–98 %", f"{cover:.0%}",
                           0.90 <= cover <= 0.98))  # fmt: skip
            checks.append((f"step test {m} {p}: unbiased, |mean| < 3·std/√K",
                           f"{abs(mean) / sd * np.sqrt(len(got)):.1f}σ of the mean",
                           abs(mean) / sd * np.sqrt(len(got)) < 3))  # fmt: skip
    print_table(
        f"step test from rest, y0 = 20 estimated (α = 0.8, G = 1/(s^0.8+1), 30 dB, N = 1000), "
        f"{seeds} seeds: error = estimate − truth, SE = reported standard error",
        [
            "method",
            "param",
            "mean err",
            "std",
            "|mean|/std",
            "mean SE",
            "std/SE",
            "cover95",
            "within 2 SE",
        ],  # fmt: skip
        rows,
        left=2,
    )
    rows = []
    for ic in ("auto", "off"):
        err = np.array([t[ic]["err"] for t in far])
        kept = float(np.mean([t[ic]["kept"] for t in far]))
        le1 = float(np.mean(err <= 0.01))
        wall_med = float(np.median([t[ic]["wall"] for t in far]))
        p95 = float(np.quantile(err, 0.95))
        res["x0"][ic] = dict(
            median_err=float(np.median(err)), p95_err=p95, max_err=float(err.max()),
            share_le_1pct=le1, x0_kept=kept, median_wall_s=wall_med,
        )  # fmt: skip
        rows.append([ic, f"{np.median(err):.2%}", f"{p95:.2%}", f"{err.max():.2%}",
                     f"{le1:.0%}", f"{kept:.0%}", f"{wall_med:.2f}"])  # fmt: skip
    print_table(
        f"log far from rest (α = 0.5, x(0) = 0.5, 35 dB, N = 2000), fid fit defaults vs "
        f"--ic off, {seeds} seeds: the selected model's max |Δa1|, |Δb1| (truth 1)",
        ["--ic", "median err", "95th pct", "max", "≤ 1 %", "x(0) kept", "median fit s"],
        rows,
    )
    a = res["x0"]["auto"]
    checks.append(("far from rest, defaults: 95th percentile error ≤ 1 %", f"{a['p95_err']:.2%}",
                   a["p95_err"] <= 0.01))  # fmt: skip
    checks.append(("far from rest, defaults: --ic auto keeps x(0) in every seed",
                   f"{a['x0_kept']:.0%}", a["x0_kept"] == 1.0))  # fmt: skip
    return res, checks
