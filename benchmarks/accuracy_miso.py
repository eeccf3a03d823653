"""Several inputs (MISO) accuracy: the section "Several inputs" of `make bench-accuracy`.

Plant: y = (s^0.7 + 2)/D u1 + 0.5/D u2, D = s^1.4 + 3 s^0.7 + 2.5 (α = 0.7; a = [3, 2.5],
b = [1, 2], b_u2 = [0.5]); u1 a PRBS held between samples (zoh), u2 a multisine linear between
samples (foh), both from ``fid simulate``'s generators (``fid.pipeline.simulate_run``, seed s:
the PRBS and the noise change with the seed), dt = 0.01 s, N = 1e4, white output noise at
30 dB SNR (σ = std(y_clean)/10^1.5 per seed). Each seed is fitted with ``fid.pipeline.fit_run``
(n = 2, m = 2,1, α given, methods srivc and oe). Per method and parameter: the mean error, its
std over seeds, |mean|/std, the mean reported standard error and the coverage of ±1.96·SE.
Targets (the issue's): unbiased within noise (|mean| < 0.3·std, a 0.3·√K σ test) and 95 %
intervals covering 90–98 %.

    python benchmarks/accuracy.py --only-miso [--miso-seeds 200] [--quick]
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

ALPHA, DEN, NUMS = 0.7, [1.0, 3.0, 2.5], [[1.0, 2.0], [0.5]]
TRUTH = {"a1": 3.0, "a2": 2.5, "b1": 1.0, "b2": 2.0, "b1_u2": 0.5}
N, DT, SNR_DB = 10**4, 0.01, 30.0
METHODS = ("srivc", "oe")


def miso_signals(seed: int):
    """The two-input record of ``seed`` at 30 dB, as Signals, and its SNR."""
    from fid.pipeline import simulate_run
    from fid.types import Signals, Source

    run = simulate_run(
        num=NUMS, den=DEN, alpha=ALPHA, input=["prbs", "multisine"], dt=DT,
        duration=DT * (N - 1), seed=seed, intersample="zoh,foh",
    )  # fmt: skip
    c = run.columns
    sigma = float(np.std(c["y_clean"])) / 10 ** (SNR_DB / 20)
    noise = np.random.default_rng([seed, 7]).standard_normal(c["t"].size) * sigma
    sig = Signals(
        t=c["t"],
        u=(c["u1"], c["u2"]),
        y=c["y_clean"] + noise,
        names={"t": "t", "u": "u1", "y": "y"},
        source=Source("miso", "", "parquet"),
        dt=DT,
        input_names=("u1", "u2"),
    )
    snr = 10 * np.log10(np.var(c["y_clean"]) / sigma**2)
    return sig, float(snr)


def miso_one(seed: int) -> dict:
    from fid.pipeline import fit_run
    from fid.spec import build_spec

    sig, snr = miso_signals(seed)
    spec = build_spec(alpha=ALPHA, n=2, m="2,1", intersample="zoh,foh", methods=",".join(METHODS))
    t0 = time.perf_counter()
    rec = fit_run(sig, spec)
    out = {"seed": seed, "snr_db": snr, "fit_s": time.perf_counter() - t0, "methods": {}}
    for m, r in rec.results.items():
        e = r.estimate
        est = np.concatenate([e.a, *e.numerators])
        se = np.concatenate([e.std_a, *e.std_numerators])
        out["methods"][m] = {
            "est": dict(zip(TRUTH, est.tolist(), strict=True)),
            "se": dict(zip(TRUTH, se.tolist(), strict=True)),
            "converged": bool(e.converged),
        }
    return out


def miso_study(seeds: int) -> dict:
    """Run the study over seeds 0..seeds-1 on 2 worker processes; print its table and checks."""
    from accuracy import fnum, print_table

    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    t0 = time.perf_counter()
    runs, failed = [], {}
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        futs = {pool.submit(miso_one, s): s for s in range(seeds)}
        for i, f in enumerate(as_completed(futs), 1):
            try:
                runs.append(f.result())
            except Exception as exc:  # a failed seed is counted, not fatal
                failed[futs[f]] = f"{type(exc).__name__}: {exc}"
            if i % max(seeds // 5, 1) == 0 or i == seeds:
                print(f"  miso {i}/{seeds} fits, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    wall = time.perf_counter() - t0
    rows, checks, res = [], [], {"seeds": seeds, "failed": failed, "wall_s": wall, "methods": {}}
    snr = float(np.mean([r["snr_db"] for r in runs])) if runs else float("nan")
    med = float(np.median([r["fit_s"] for r in runs])) if runs else float("nan")
    for m in METHODS:
        got = [r["methods"][m] for r in runs if m in r["methods"]]
        nc = sum(not g["converged"] for g in got)
        res["methods"][m] = {"n": len(got), "non_converged": nc}
        for p, true in TRUTH.items():
            err = np.array([g["est"][p] - true for g in got])
            se = np.array([g["se"][p] for g in got])
            if err.size < 2:
                checks.append((f"miso {m} {p}: estimated", "no estimates", False))
                continue
            mean, std = float(err.mean()), float(err.std(ddof=1))
            cover = float(np.mean(np.abs(err) <= 1.96 * se))
            res["methods"][m][p] = dict(
                mean_err=mean, std=std, mean_se=float(se.mean()), coverage=cover
            )
            rows.append(
                [m, p, fnum(mean, "+.3g"), fnum(std), f"{abs(mean) / std:.2f}",
                 fnum(float(se.mean())), f"{100 * cover:.0f}%", f"{nc}/{len(got)}"]
            )  # fmt: skip
            checks.append(
                (f"miso {m} {p}: |mean| < 0.3·std", f"{abs(mean) / std:.3f}", abs(mean) < 0.3 * std)
            )
            checks.append(
                (f"miso {m} {p}: 95% coverage in 90–98%", f"{100 * cover:.0f}%",
                 0.90 <= cover <= 0.98)
            )  # fmt: skip
    print(
        "\nSeveral inputs (MISO): y = (s^0.7+2)/D u1 + 0.5/D u2, D = s^1.4+3s^0.7+2.5, u1 PRBS "
        f"(zoh), u2 multisine (foh), N = {N:.0e}, dt = {DT} s, SNR {fnum(snr, '.1f')} dB; "
        f"{len(runs)} seeds ok, {len(failed)} failed; median fit {fnum(med, '.2f')} s "
        f"(srivc + oe), wall {wall:.0f} s"
    )
    print_table(
        "MISO parameters: error = estimate − truth over seeds; SE = reported standard error",
        ["method", "param", "mean err", "std", "|mean|/std", "mean SE", "cover95", "nc"],
        rows,
        left=2,
    )
    w = max((len(c[0]) for c in checks), default=0)
    for desc, val, passed in checks:
        print(f"  {'PASS' if passed else 'FAIL'}  {desc.ljust(w)}  {val}")
    print(f"{sum(c[2] for c in checks)}/{len(checks)} MISO checks pass")
    res["checks"] = [{"check": d, "value": v, "pass": bool(p)} for d, v, p in checks]
    res.update(snr_db=snr, median_fit_s=med)
    return res
