"""Coloured noise and feedback: the section "Noise and feedback" of `make bench-accuracy`.

The held-out cases of issue 22 from the exact generator tests/reference/closed_loop.py: the
plant G(s) = 2/(s^1.2 + 1.5 s^0.6 + 1) (α = 0.6 given, n = 2, m = 1), dt = 0.01 s, N = 1e4,
25 dB, a multisine reference r; open loop (u = r) or closed by a discrete PI controller
(kp 0.8, ki 0.5) on the measured output; output noise white or white through 0.5/(s + 0.5).
Each seed draws a new reference and noise. Every method runs from the library (the same
estimators ``fid fit`` runs): the paper's ls, nc-ls, rls on the svf:2,1 prefilter, srivc and
oe with white noise (their standard errors the coloured-noise sandwich where the residuals
are not white), srivc and oe with ``--noise auto`` (RIVC and Box–Jenkins), and in closed
loop srivc with the reference (``--r``: instruments from r), without and with the noise model.

Per case, method and parameter: the mean error and rms error in % of the truth, the mean
stated standard error, the coverage of ±1.96·SE, and the Cramér–Rao bound of the true
Box–Jenkins model (σ_e²(J_wᵀJ_w)⁻¹ with J the output sensitivity at the truth on the logged u,
whitened by the true noise filter): no unbiased estimator's rms is below it.

    python benchmarks/accuracy.py --only-noise [--noise-seeds 20] [--quick]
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

N = 10_000
NAMES = ("a1", "a2", "b1")
CASES = (  # (name, noise, closed loop)
    ("open, white", "white", False),
    ("open, coloured", "coloured", False),
    ("closed, white", "white", True),
    ("closed, coloured", "coloured", True),
)
METHODS = ("ls", "nc-ls", "rls", "srivc", "oe", "srivc noise", "oe noise", "srivc r",
           "srivc r noise")  # fmt: skip


def _fits(case_noise: str, loop: bool, seed: int) -> dict:
    """Every method's (θ[:3], SE[:3], covariance label) on one seed, and the CRB's SE."""
    from scipy.signal import lfilter

    from fid.estimate import (
        least_squares,
        noise_compensated_ls,
        output_error,
        recursive_ls,
        srivc,
    )
    from fid.estimate._output_error import OutputErrorModel
    from fid.prefilter import make_grid, prefilter
    from fid.types import FilterSpec, ModelStructure, Signals, Source
    from tests.reference.closed_loop import DT, TRUTH, case

    st = ModelStructure(0.6, 2, 1)
    c = case(N, seed, noise=case_noise, loop=loop)
    src = Source("sim", "", "csv")
    plain = make_grid(Signals(c.t, c.u, c.y, {"u": "u"}, src, DT), "zoh")
    with_r = make_grid(Signals(c.t, c.u, c.y, {"u": "u", "r": "r"}, src, DT, reference=c.r), "zoh")
    f = prefilter(plain, st, FilterSpec("svf", coefficients=(2.0, 1.0)))
    out: dict = {}

    def keep(name, e):
        se = np.sqrt(np.maximum(np.diag(e.cov)[:3], 0))
        out[name] = (np.asarray(e.a.tolist() + e.b.tolist()), se, e.covariance)

    ls = least_squares(f)
    keep("ls", ls)
    keep("nc-ls", noise_compensated_ls(f, start=ls))
    keep("rls", recursive_ls(f).final)
    sr = srivc(plain, st, ls.a, ls.b)
    keep("srivc", sr)
    keep("oe", output_error(plain, st, sr.a, sr.b))
    srn = srivc(plain, st, ls.a, ls.b, noise="auto")
    keep("srivc noise", srn)
    keep("oe noise", output_error(plain, st, srn.a, srn.b, noise="auto"))
    if loop:
        keep("srivc r", srivc(with_r, st, ls.a, ls.b))
        keep("srivc r noise", srivc(with_r, st, ls.a, ls.b, noise="auto"))
    # the Cramér–Rao bound of the true model: J at the truth on the logged u, whitened
    model = OutputErrorModel(plain, st, ic=False, alpha_free=False, delay_free=False)
    _, J = model.jacobian(np.array(TRUTH))
    if case_noise == "coloured":
        a = math.exp(-0.5 * DT)
        Jw, vw = lfilter([1, -a], [1], J, axis=0), lfilter([1, -a], [1], c.noise)
    else:
        Jw, vw = J, c.noise
    crb = float(np.var(vw)) * np.linalg.inv(Jw.T @ Jw)
    out["crb"] = np.sqrt(np.diag(crb))
    return out


def _job(args):
    name, noise, loop, seed = args
    try:
        return name, seed, _fits(noise, loop, seed), None
    except Exception as exc:  # one failed seed is reported, not fatal
        return name, seed, None, f"{type(exc).__name__}: {exc}"


def noise_study(seeds: int = 20) -> dict:
    """Run every case and method over ``seeds`` seeds; print the table; return the results."""
    from tests.reference.closed_loop import TRUTH

    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    jobs = [(c[0], c[1], c[2], s) for c in CASES for s in range(seeds)]
    print(
        "\nnoise and feedback — G = 2/(s^1.2 + 1.5 s^0.6 + 1), α = 0.6 given, n = 2, m = 1, "
        f"N = {N}, 25 dB, {seeds} seeds per case; PI loop kp 0.8 ki 0.5 at dt 0.01; coloured = "
        "white through 0.5/(s+0.5)"
    )
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        done = list(pool.map(_job, jobs))
    wall = time.perf_counter() - t0
    result: dict = {"seeds": seeds, "N": N, "wall_s": wall, "cases": {}}
    header = ["case", "method", "param", "bias %", "rms %", "SE %", "CRB %", "cover95", "cov"]
    rows = []
    for cname, *_ in CASES:
        runs = [d for n, _, d, err in done if n == cname and d is not None]
        failed = {s: err for n, s, d, err in done if n == cname and err is not None}
        case_res: dict = {"failed": failed, "methods": {}}
        crb = np.mean([r["crb"] for r in runs], axis=0) / TRUTH * 100
        for m in METHODS:
            got = [r[m] for r in runs if m in r]
            if not got:
                continue
            th = np.array([g[0] for g in got])
            se = np.array([g[1] for g in got])
            err = (th - TRUTH) / TRUTH * 100
            cover = np.mean(np.abs(th - TRUTH) <= 1.96 * se, axis=0) * 100
            labels = sorted({g[2] for g in got})
            per = {}
            for j, p in enumerate(NAMES):
                per[p] = {
                    "bias_pct": float(err[:, j].mean()),
                    "rms_pct": float(np.sqrt(np.mean(err[:, j] ** 2))),
                    "se_pct": float(np.mean(se[:, j]) / TRUTH[j] * 100),
                    "crb_pct": float(crb[j]),
                    "cover95": float(cover[j]),
                }
                rows.append([
                    cname if j == 0 and m == METHODS[0] else "", m if j == 0 else "", p,
                    f"{per[p]['bias_pct']:+.2f}", f"{per[p]['rms_pct']:.2f}",
                    f"{per[p]['se_pct']:.2f}", f"{crb[j]:.2f}", f"{cover[j]:.0f}",
                    (labels[0] if len(labels) == 1 else f"{labels[0]} …") if j == 0 else "",
                ])  # fmt: skip
            case_res["methods"][m] = {"params": per, "covariance": labels, "seeds": len(got)}
        result["cases"][cname] = case_res
        for s, e in failed.items():
            print(f"  {cname}: seed {s} failed: {e}")
    from accuracy import print_table

    print_table("per case, method and parameter", header, rows, left=3)
    print(
        f"cover95 = share of seeds with |error| ≤ 1.96·SE (binomial SE ≈ "
        f"{100 * math.sqrt(0.95 * 0.05 / seeds):.0f} points at {seeds} seeds); CRB = the "
        f"Cramér–Rao bound of the true Box–Jenkins model; wall {wall:.0f} s"
    )
    return result
