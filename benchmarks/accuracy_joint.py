"""One model from several logs: the section "Several logs" of `make bench-accuracy`.

Issue 23's held-out case from the exact generator (tests/reference/closed_loop.py): the plant
G(s) = 2/(s^1.2 + 1.5 s^0.6 + 1), α = 0.6 given, n = 2, m = 1; three logs of 3000 samples at
30 dB (tests/reference/test_joint.py's ``three_logs``): a multisine at rest (y0 20, dt 0.02),
a PRBS at rest (y0 21.5, dt 0.01), and held random steps beginning 15 s after the plant was
stepped to 0.8 from rest (y0 19.2, dt 0.05: not at rest). Per seed: each log alone (ls →
srivc → oe, its own y0; log 3 with x(0)), the three single fits pooled by inverse covariance,
and the joint fit (``fid.estimate.joint_output_error``) with log 3's start taken by x(0), by a
held past input of the true 15 s, and with the past's length searched (``past="auto"``).
Per row: bias and rms error of a1, a2, b1 in %, coverage of ±1.96·SE, and for the joint fits
the share of seeds on which their largest relative error is at most the best single log's.

    python benchmarks/accuracy.py --only-joint [--joint-seeds 20] [--quick]
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

ROWS = ("log 1 alone", "log 2 alone", "log 3 alone (x(0))", "pooled by inverse covariance",
        "joint, log 3 by x(0)", "joint, log 3 past 15 s", "joint, log 3 past auto")  # fmt: skip


def _single(g, st, ic):
    from fid.estimate import least_squares, output_error, srivc
    from fid.prefilter import prefilter
    from fid.types import FilterSpec

    f = prefilter(g, st, FilterSpec("svf", coefficients=(2.0, 1.0)), ic=ic, offsets=True)
    ls = least_squares(f, ic=ic, y0=True)
    s = srivc(g, st, ls.a, ls.b, ic=ic, y0=True, x0_start=ls.x0, offsets_start=(None, ls.y0))
    return output_error(g, st, s.a, s.b, ic=ic, y0=True, x0_start=s.x0,
                        offsets_start=(None, s.y0))  # fmt: skip


def _seed(seed: int) -> dict:
    from fid.estimate import joint_output_error
    from tests.reference.test_joint import ST, three_logs

    logs = three_logs(seed, noise_db=30.0)
    out: dict = {}
    singles = [_single(g, ST, ic) for g, ic in zip(logs, (False, False, True), strict=True)]
    for name, e in zip(ROWS[:3], singles, strict=True):
        out[name] = (e.theta[:3], np.sqrt(np.diag(e.cov)[:3]))
    info = [np.linalg.inv(e.cov[:3, :3]) for e in singles]
    cov = np.linalg.inv(sum(info))
    out[ROWS[3]] = (cov @ sum(i @ e.theta[:3] for i, e in zip(info, singles, strict=True)),
                    np.sqrt(np.diag(cov)))  # fmt: skip
    start = (singles[0].a, singles[0].b)
    t0 = time.perf_counter()
    for name, kw in ((ROWS[4], dict(ic=(False, False, True))),
                     (ROWS[5], dict(past=(None, None, 15.0))),
                     (ROWS[6], dict(past=(None, None, "auto")))):  # fmt: skip
        j = joint_output_error(logs, ST, *start, y0=True, **kw)
        out[name] = (j.estimate.theta, np.sqrt(np.diag(j.estimate.cov)))
        if name == ROWS[6]:
            out["past"] = j.logs[2].past
    out["auto_s"] = time.perf_counter() - t0
    return out


def joint_study(seeds: int = 20) -> dict:
    """Run the case over ``seeds`` seeds; print the table; return the results."""
    from tests.reference.closed_loop import TRUTH

    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    print(
        "\nseveral logs — G = 2/(s^1.2 + 1.5 s^0.6 + 1), α = 0.6 given, n = 2, m = 1; three "
        f"logs of 3000 samples at 30 dB (dt 0.02 / 0.01 / 0.05; y0 20 / 21.5 / 19.2; log 3 "
        f"starting 15 s after a step); {seeds} seeds"
    )
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        runs = list(pool.map(_seed, range(seeds)))
    wall = time.perf_counter() - t0

    def worst(theta):
        return float(np.max(np.abs(theta - TRUTH) / TRUTH))

    best_single = [min(worst(r[n][0]) for n in ROWS[:3]) for r in runs]
    header = ["fit", "bias a1/a2/b1 %", "rms a1/a2/b1 %", "cover95 a1/a2/b1", "≤ best single"]
    rows, result = [], {"seeds": seeds, "wall_s": wall, "rows": {}}
    for name in ROWS:
        th = np.array([r[name][0] for r in runs])
        se = np.array([r[name][1] for r in runs])
        err = (th - TRUTH) / TRUTH * 100
        bias, rms = err.mean(axis=0), np.sqrt(np.mean(err**2, axis=0))
        cover = np.mean(np.abs(th - TRUTH) <= 1.96 * se, axis=0) * 100
        wins = (
            f"{sum(worst(r[name][0]) <= b for r, b in zip(runs, best_single, strict=True))}/{seeds}"
            if name.startswith("joint")
            else ""
        )
        rows.append([name, "/".join(f"{v:+.2f}" for v in bias), "/".join(f"{v:.2f}" for v in rms),
                     "/".join(f"{v:.0f}" for v in cover), wins])  # fmt: skip
        result["rows"][name] = {"bias_pct": bias.tolist(), "rms_pct": rms.tolist(),
                                "cover95": cover.tolist(), "wins": wins}  # fmt: skip
    pasts = [r["past"] for r in runs]
    from accuracy import print_table

    print_table("per fit", header, rows, left=1)
    print(
        f"past auto: T̂ = {np.mean(pasts):.2f} ± {np.std(pasts):.2f} s (true 15); its three joint "
        f"fits {np.median([r['auto_s'] for r in runs]):.1f} s a seed (median); cover95's binomial "
        f"SE ≈ {100 * math.sqrt(0.95 * 0.05 / seeds):.0f} points; wall {wall:.0f} s"
    )
    result["past"] = {"mean": float(np.mean(pasts)), "std": float(np.std(pasts))}
    return result
