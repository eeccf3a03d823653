"""``make demo``: summarise the demo runs against the sample data's known truth.

Usage: python -m fid.demo SHIPPED.csv REGENERATED.csv RUN_DIR [RUN_DIR ...]

The regenerated sample data are compared with the shipped ones within
:func:`regeneration_tolerance`, not bit for bit: numpy's ``sin`` takes another SIMD path on
another CPU (AVX2 and AVX-512 differ by up to 2.3e-13 in the multisine), so the files are
bit-identical only to a regeneration on the CPU family that made them.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

TRUTH = {"a1": 5.0, "a2": 10.0, "b1": 1.0, "b2": 2.0}
# what ``make sample-data`` simulates (the Makefile's PAPER_SIM)
NUM, DEN, ALPHA, DT, DURATION = (1.0, 2.0), (1.0, 5.0, 10.0), 0.6, 0.01, 100.0
# the simulator's accuracy relative to the response's scale (docs/method.md, "How exact is
# the simulator": 1e-13 against scipy at α = 1), which bounds another FFT path's round-off
SIM_RTOL = 1e-13


def regeneration_tolerance(cols: dict) -> dict[str, float]:
    """How far each column of the sample data ``cols`` may differ when made on another CPU.

    u is the multisine Σ_k sin(ω_k t + φ_k): a ``sin`` as accurate as its argument, itself
    rounded to half an ulp, is off by at most ½ spacing(|θ_k|) per tone, so
    |Δu| ≤ Σ_k ½ spacing(max |θ_k|) (1.8e-12 here) plus the sum's own rounding. The outputs
    are linear in u: |Δx|∞ ≤ ‖h‖₁ |Δu|∞, h the held input's sampled impulse response of the
    state (‖h‖₁ is the total variation of its step response: 0.20 for y = x1, 0.41 for x2),
    plus the simulator's own round-off, ``SIM_RTOL`` of the column's largest value. The noise
    is the same on every CPU (numpy's PCG64 and ziggurat); t = k·dt is exact.

    Parameters
    ----------
    cols : dict
        The columns ``t``, ``u``, ``y``, ``y_clean``, ``x1``, ``x2`` of one copy.

    Returns
    -------
    dict
        Column name -> absolute tolerance.
    """
    from .excitation import multisine_frequencies
    from .fractional import CommensurateTF, simulate

    G = CommensurateTF(list(NUM), list(DEN), ALPHA)
    w = multisine_frequencies(G.bandwidth(), DURATION, DT)
    k = np.arange(1, w.size + 1)
    theta = DURATION * w + np.pi * k * (k - 1) / w.size
    du = float(np.sum(np.spacing(theta)) / 2 + w.size**2 * np.finfo(float).eps)
    step = simulate(G, np.ones(int(round(DURATION / DT)) + 1), DT).x
    gain = np.sum(np.abs(np.diff(step, axis=0, prepend=0.0)), axis=0)  # ‖h‖₁ of x1, x2
    state = {"y": 0, "y_clean": 0, "x1": 0, "x2": 1}
    out = {"t": 0.0, "u": du}
    for c, i in state.items():
        out[c] = float(gain[i] * du + SIM_RTOL * np.max(np.abs(cols[c])))
    return out


def regeneration_error(a: dict, b: dict) -> dict[str, float]:
    """max |a[c] − b[c]| per column of :func:`regeneration_tolerance` (inf on a shape change)."""
    out = {}
    for c in ("t", "u", "y", "y_clean", "x1", "x2"):
        x, y = np.asarray(a[c], dtype=float), np.asarray(b[c], dtype=float)
        out[c] = float(np.max(np.abs(x - y))) if x.shape == y.shape else float("inf")
    return out


def main(argv: list[str]) -> int:
    from .io import read_columns, read_run

    shipped, regenerated, *runs = argv
    names = ["t", "u", "y", "y_clean", "x1", "x2"]
    a, _ = read_columns(Path(shipped), names)
    b, _ = read_columns(Path(regenerated), names)
    tol = regeneration_tolerance(a)
    err = regeneration_error(a, b)
    same = all(err[k] <= tol[k] for k in names)
    worst = max((k for k in names if k != "t"), key=lambda k: err[k] / tol[k])
    noise = a["y"] - a["y_clean"]
    snr = 20 * np.log10(np.std(a["y_clean"]) / np.std(noise))
    print(
        f"sample data {shipped}: {a['t'].size} samples, dt {a['t'][1] - a['t'][0]:g} s, "
        f"σ_v {np.std(noise):.4f}, SNR {snr:.1f} dB; regenerated: "
        + (
            "bit-identical"
            if all(err[k] == 0 for k in names)
            else f"{'within' if same else 'OUTSIDE'} tolerance (max |Δ{worst}| "
            f"{err[worst]:.2g} {'≤' if same else '>'} {tol[worst]:.2g}, the bound of "
            "fid.demo.regeneration_tolerance)"
        )
    )
    print("truth: G(s) = (s^0.6 + 2)/(s^1.2 + 5 s^0.6 + 10), a = [5, 10], b = [1, 2]\n")
    header = (
        f"{'run':<22} {'method':<6} {'α':>7} "
        + " ".join(f"{k:>8}" for k in TRUTH)
        + f" {'max err':>8} {'fit %':>7} {'val %':>7} {'x̂1 err':>9}"
    )
    print(header)
    print("-" * len(header))
    half = slice(a["t"].size // 2, None)
    for run in runs:
        doc, cols = read_run(run)
        label = run.rstrip("/").split("/")[-1]
        for method, est in doc.estimates.items():
            got = dict(zip(TRUTH, est.a + est.b, strict=True))
            rel = max(abs((got[k] or np.nan) - v) / v for k, v in TRUTH.items())
            fp = est.fit_percent
            vfp = est.validation_fit_percent
            sa = est.std_alpha
            alpha = f"{est.alpha:.4f}" + ("±" if sa else " ")
            obs = ""
            observer = doc.observer
            if (
                observer is not None
                and observer.mode == "adaptive"
                and method == observer.parameters_from
            ):
                e = cols["x_hat1"][half] - a["x1"][half]
                obs = f"{np.sqrt(np.mean(e**2)):.2e}"
            mark = "*" if method == doc.selected else " "
            print(
                f"{label:<22} {method + mark:<6} {alpha:>8}"
                + " ".join(f"{got[k]:8.4f}" for k in TRUTH)
                + f" {100 * rel:7.2f}% {fp if fp is None else f'{fp:7.2f}':>7}"
                + f" {'-' if vfp is None else f'{vfp:7.2f}':>7} {obs:>9}"
            )
        search = doc.alpha
        if search is not None and search.mode == "auto":
            print(
                f"{'':<22} α search: α̂ = {search.estimate:.4f} ± {search.std or np.nan:.4f} "
                f"(corr with a1 {search.corr_a1 or np.nan:.3f}, {search.evaluations} srivc fits)"
            )
        rt = doc.metrics.residual_test if doc.metrics is not None else None
        if rt:
            print(f"{'':<22} {doc.selected}: {rt.summary}")
        for w in doc.warnings:
            print(f"{'':<22} warning: {w}")
    print(
        "\n* selected by fit.json's selection_rule (validation fit when validated, else fit %, "
        "among converged stable estimates); α± estimated; val %: fit on the held-out data; "
        "x̂1 err: RMS of the adaptive observer's x̂1 - x1 over the second half of the record"
    )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
