"""The dead-time section of `make bench-accuracy` (``python benchmarks/accuracy.py
--only-delay``): Monte Carlo fits of the paper's plant with a transport delay.

Plant G(s)e^{-τs}, G = (s^0.6 + 2)/(s^1.2 + 5 s^0.6 + 10) (α = 0.6), multisine held between
samples, dt = 0.01 s, N = 1e4, σ = 0.01 (31 dB), srivc and oe, prefilter svf:4,4. Cases:

- τ = 0.37 s given (the baseline a, b accuracy) and estimated (``--delay auto``): 0.37 s is
  37 samples — a held input and a relative degree d = 1 with dα < 1 make ŷ a cusp in τ there
  (∂ŷ/∂τ is infinite from below), so τ̂ sticks to the grid point from below: the estimator is
  not regular there, and the table shows what that does to the mean and the coverage;
- τ = 0.437 s (between samples: the regular case) estimated;
- α and τ both unknown (τ = 0.437 s), fewer seeds: they still converge (the joint cost has a
  second valley near α ≈ 0.42 that is, in about one seed in 20 at N = 1e4, the deeper one:
  the median error is checked, and the mean shows those seeds).

For each case × method × parameter: the mean error, its std over seeds, |mean|/std, the mean
reported standard error and the coverage of ±1.96·SE. The targets (issue 10) are printed as
PASS/FAIL: τ̂ unbiased within noise (|mean| < 0.3·std) with 95 % intervals covering 90–98 %,
a and b as accurate as the data allow with τ unknown (std ≤ 1.25 × the Cramér–Rao bound with τ
a parameter, which exceeds the bound with τ known by up to 1.6× for b1: τ̂ correlates with
the gains), α and τ unknown converging.
"""

from __future__ import annotations

import time

import numpy as np

PLANT = dict(num=[1, 2], den=[1, 5, 10], alpha=0.6, x0=None, input="multisine", dt=0.01)
TRUTH = {"a1": 5.0, "a2": 10.0, "b1": 1.0, "b2": 2.0, "alpha": 0.6}
SIGMA, N = 0.01, 10**4
# name, true τ, delay setting, α setting, share of the seeds (1: all)
CASES = [
    ("τ=0.37 given", 0.37, 0.37, 0.6, 1.0),
    ("τ=0.37 auto", 0.37, "auto", 0.6, 1.0),
    ("τ=0.437 given", 0.437, 0.437, 0.6, 1.0),
    ("τ=0.437 auto", 0.437, "auto", 0.6, 1.0),
    ("α, τ=0.437 auto", 0.437, "auto", "auto", 1 / 3),
]
PARAMS = ("a1", "a2", "b1", "b2", "alpha", "delay")


def run_delay(case: tuple, seed: int) -> dict:
    """Simulate and fit one seed of a delay case; plain numbers (or the error) for the parent."""
    from fid.pipeline import fit_run, simulate_run
    from fid.spec import build_spec
    from fid.types import Signals, Source

    name, tau, delay, alpha, _ = case
    try:
        c = simulate_run(
            **PLANT, duration=(N - 1) * 0.01, noise_std=SIGMA, seed=seed, delay=tau
        ).columns
        names = {"t": "t", "u": "u", "y": "y"}
        sig = Signals(c["t"], c["u"], c["y"], names, Source("mc", "", "csv"), 0.01)
        spec = build_spec(
            None, alpha=alpha, n=2, m=2, methods="srivc,oe", prefilter="svf:4,4", delay=delay
        )
        t0 = time.perf_counter()
        rec = fit_run(sig, spec)
        fit_s = time.perf_counter() - t0
    except Exception as exc:  # counted and reported, never fatal
        return {"case": name, "seed": seed, "error": f"{type(exc).__name__}: {exc}"}
    out: dict = {"case": name, "seed": seed, "fit_s": fit_s, "methods": {}}
    for m, res in rec.results.items():
        e = res.estimate
        est = dict(zip(("a1", "a2", "b1", "b2"), [*e.a, *e.b], strict=True))
        se = dict(zip(("a1", "a2", "b1", "b2"), [*e.std_a, *e.std_b], strict=True))
        if e.alpha_estimated:
            est["alpha"], se["alpha"] = e.structure.alpha, e.std_alpha
        if delay == "auto":
            est["delay"], se["delay"] = e.delay, e.std_delay
        out["methods"][m] = {
            "est": {k: float(v) for k, v in est.items()},
            "se": {k: (None if v is None else float(v)) for k, v in se.items()},
            "converged": bool(e.converged),
        }
    return out


def crb_delay(tau: float, delay_free: bool) -> dict:
    """Cramér–Rao standard deviations of a1…b2 (and τ) for white output noise σ on this input
    (the same multisine in every seed), with τ known or a parameter (the regular bound: at a
    τ on the grid of dt a held input makes ŷ a cusp in τ, and τ̂ beats it from below)."""
    from fid.estimate._output_error import OutputErrorModel
    from fid.pipeline import simulate_run
    from fid.types import Grid, ModelStructure

    c = simulate_run(**PLANT, duration=(N - 1) * 0.01, noise_std=0.0, seed=0, delay=tau).columns
    g = Grid(0.01, c["u"], c["y"], "zoh", delay=tau)
    model = OutputErrorModel(
        g, ModelStructure(0.6, 2, 2), ic=False, alpha_free=False, delay_free=delay_free
    )
    x = np.array([5.0, 10.0, 1.0, 2.0] + ([tau] if delay_free else []))
    _, J = model.jacobian(x)
    sd = SIGMA * np.sqrt(np.diag(np.linalg.inv(J.T @ J)))
    names = ("a1", "a2", "b1", "b2") + (("delay",) if delay_free else ())
    return dict(zip(names, sd.tolist(), strict=True))


def _stats(runs: list, method: str, p: str, tau: float) -> dict | None:
    rows = [r["methods"][method] for r in runs if p in r["methods"].get(method, {}).get("est", {})]
    if len(rows) < 2:
        return None
    truth = tau if p == "delay" else TRUTH[p]
    err = np.array([r["est"][p] - truth for r in rows])
    se = np.array([np.nan if r["se"][p] is None else r["se"][p] for r in rows])
    mean, std = float(err.mean()), float(err.std(ddof=1))
    return {
        "n": len(err),
        "mean_err": mean,
        "std": std,
        "ratio": abs(mean) / std if std > 0 else float("inf"),
        "mean_se": float(np.nanmean(se)) if np.isfinite(se).any() else None,
        "coverage": float(np.mean(np.abs(err) <= 1.96 * se)),  # NaN SE counts as a miss
        "median_abs_err": float(np.median(np.abs(err))),
        "median_se": float(np.nanmedian(se)) if np.isfinite(se).any() else None,
    }


def delay_jobs(seeds: int) -> list[tuple[tuple, int]]:
    """(case, seed) of every fit of the section."""
    return [(c, s) for c in CASES for s in range(max(int(round(seeds * c[4])), 2))]


def summarize_delay(runs: list, print_table, fnum) -> tuple[dict, list]:
    """The section's table, checks and JSON record from the runs of :func:`delay_jobs`."""
    rows, checks, rec = [], [], {}
    by = {c[0]: [r for r in runs if r["case"] == c[0]] for c in CASES}
    stds: dict = {}
    bounds = {(tau, free): crb_delay(tau, free) for tau in (0.37, 0.437) for free in (False, True)}
    for name, tau, delay, alpha, _ in CASES:
        bound = bounds[(tau, delay == "auto")] if alpha != "auto" else {}
        ok = [r for r in by[name] if "error" not in r]
        failed = {r["seed"]: r["error"] for r in by[name] if "error" in r}
        med = float(np.median([r["fit_s"] for r in ok])) if ok else float("nan")
        crec = rec[name] = {"tau": tau, "n_ok": len(ok), "failed": failed, "median_fit_s": med}
        crec["runs"] = ok
        for m in ("srivc", "oe"):
            nc = sum(not r["methods"][m]["converged"] for r in ok if m in r["methods"])
            for p in PARAMS:
                st = _stats(ok, m, p, tau)
                if st is None:
                    continue
                crec[f"{m} {p}"] = st
                stds[(name, m, p)] = st["std"]
                st["crb"] = cr = bound.get(p)
                rows.append(
                    [
                        name,
                        m,
                        p,
                        f"{len(ok)}/{len(by[name])}",
                        fnum(st["mean_err"], "+.3g"),
                        fnum(st["std"], ".3g"),
                        f"{st['ratio']:.2f}",
                        fnum(st["mean_se"], ".3g"),
                        f"{100 * st['coverage']:.0f}%",
                        fnum(cr, ".3g"),
                        "-" if cr is None else f"{st['std'] / cr:.2f}",
                        f"{nc}",
                        fnum(med, ".2f"),
                    ]
                )
                if p == "delay" and alpha != "auto":
                    checks.append(
                        (f"{name} {m} τ: |mean| < 0.3·std", f"{st['ratio']:.2f}", st["ratio"] < 0.3)
                    )
                    cov = st["coverage"]
                    checks.append(
                        (f"{name} {m} τ: 95% coverage in 90–98%", f"{100 * cov:.0f}%",
                         0.90 <= cov <= 0.98)
                    )  # fmt: skip
        if alpha == "auto":
            checks.append((f"{name}: every seed fitted", f"{len(ok)}/{len(by[name])}",
                           not failed))  # fmt: skip
            # converging: the typical seed within 2 of its reported SE (the median, not the
            # mean: at N = 1e4 a seed now and then has a second valley, α ≈ 0.42, deeper than
            # the truth's — the global minimum of its own data, not a search failure)
            for p in ("alpha", "delay"):
                for m in ("srivc", "oe"):
                    st = crec.get(f"{m} {p}")
                    if st and st["median_se"]:
                        k = st["median_abs_err"] / st["median_se"]
                        checks.append((f"{name} {m} {p}: median |error| < 2·median SE",
                                       f"{k:.2f}", k < 2))  # fmt: skip
    for tau in (0.37, 0.437):
        for m in ("srivc", "oe"):
            for p in ("a1", "a2", "b1", "b2"):
                known, auto = stds.get((f"τ={tau} given", m, p)), stds.get((f"τ={tau} auto", m, p))
                if known and auto:
                    # as accurate as the data allow: the bound with τ a parameter (with τ
                    # known it is lower by up to 1.6× for b1: τ̂ correlates with the gains)
                    lim = max(bounds[(tau, True)][p], bounds[(tau, False)][p])
                    checks.append(
                        (f"τ={tau} {m} {p}: std(τ estimated)/CRB(τ unknown) ≤ 1.25 "
                         f"[/std(τ known) {auto / known:.2f}]", f"{auto / lim:.2f}",
                         auto / lim <= 1.25)
                    )  # fmt: skip
    print_table(
        "dead time (paper plant · e^{-τs}, N = 1e4, 31 dB): error = estimate − truth; std over "
        "seeds; SE = reported standard error; cover95 = share of seeds with |error| ≤ 1.96·SE; "
        "CRB = σ(JᵀJ)^{-1/2} at the truth (with τ a parameter when it is estimated)",
        ["case", "method", "param", "ok", "mean err", "std", "|mean|/std", "mean SE", "cover95",
         "CRB", "std/CRB", "nc", "median fit s"],
        rows,
        left=3,
    )  # fmt: skip
    return rec, checks
