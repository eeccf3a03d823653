"""One model from several logs: the section "Several logs" of `make bench-accuracy`.

Issue 23's held-out case from the exact generator (tests/reference/closed_loop.py): the plant
G(s) = 2/(s^1.2 + 1.5 s^0.6 + 1), α = 0.6 given, n = 2, m = 1; three logs of 3000 samples at
30 dB (tests/reference/test_joint.py's ``three_logs``): a multisine at rest (y0 20, dt 0.02),
a PRBS at rest (y0 21.5, dt 0.01), and held random steps beginning 15 s after the plant was
stepped to 0.8 from rest (y0 19.2, dt 0.05: not at rest). Per seed: each log alone (ls →
srivc → oe, its own y0; log 3 with x(0)), the three single fits pooled by inverse covariance,
and the joint fit (``fid.estimate.joint_output_error``) with log 3's start taken by x(0), by a
held past input of the true 15 s, and with the past's length searched (``past="auto"``); then
the same logs through ``fid fit a b c`` (fid.fit_run: each log's own decisions, with and
without ``--past auto``) and the logs concatenated and re-stamped as one log.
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
        "joint, log 3 by x(0)", "joint, log 3 past 15 s", "joint, log 3 past auto",
        "fid fit a b c --past auto", "fid fit a b c", "concatenated, re-stamped")  # fmt: skip
#: the rows that are a joint fit (their "≤ best single" column is filled)
JOINT_ROWS = ROWS[4:8]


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
    out.update(_pipeline(seed))
    return out


def _pipeline(seed: int) -> dict:
    """The same logs through ``fid fit`` (fid.fit_run, every default but α, n, m and the
    methods): the three logs jointly with ``--past auto`` and without (each log's start as its
    own run decides: x(0) or not), and what a user does without a joint fit — the logs
    concatenated and re-stamped at dt 0.02 as one log."""
    import fid
    from fid.types import Signals, Source
    from tests.reference.test_joint import three_arrays

    arrays = three_arrays(seed, noise_db=30.0)
    names = {"t": "t", "u": "u", "y": "y"}
    logs = [Signals(t, u, y, names, Source(f"{k}.csv", "0" * 64, "csv"), dt)
            for k, (t, u, y, dt) in zip("abc", arrays, strict=True)]  # fmt: skip
    out: dict = {}
    base = dict(alpha=0.6, n=2, m=1, methods="srivc,oe")
    for name, kw in ((ROWS[7], dict(past="auto")), (ROWS[8], {})):
        t0 = time.perf_counter()
        run = fid.fit_run(logs, fid.build_spec(**base, **kw))
        e = run.joint.estimate
        out[name] = (e.theta, np.sqrt(np.diag(e.cov)))
        out[f"{name} s"] = time.perf_counter() - t0
    u = np.concatenate([a[1] for a in arrays])
    y = np.concatenate([a[2] for a in arrays])
    one = Signals(0.02 * np.arange(u.size), u, y, names, Source("abc.csv", "0" * 64, "csv"), 0.02)
    try:
        rec = fid.fit_run(one, fid.build_spec(**base))
        e = rec.results[rec.selected].estimate
        out[ROWS[9]] = (e.theta[:3], np.sqrt(np.diag(e.cov)[:3]))
    except fid.FidError:  # no model: counted as a miss at its start
        out[ROWS[9]] = (np.full(3, np.nan), np.full(3, np.nan))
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
        bias, rms = np.nanmean(err, axis=0), np.sqrt(np.nanmean(err**2, axis=0))
        cover = np.mean(np.abs(th - TRUTH) <= 1.96 * se, axis=0) * 100
        wins = (
            f"{sum(worst(r[name][0]) <= b for r, b in zip(runs, best_single, strict=True))}/{seeds}"
            if name in JOINT_ROWS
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
    secs = {n: float(np.median([r[f"{n} s"] for r in runs])) for n in ROWS[7:9]}
    failed = sum(bool(np.isnan(r[ROWS[9]][0]).any()) for r in runs)
    print("fid fit, median s a seed: " + ", ".join(f"{n}: {v:.1f}" for n, v in secs.items())
          + f"; the re-stamped log gave no model on {failed}/{seeds} seeds")  # fmt: skip
    result["pipeline_s"] = secs
    return result
