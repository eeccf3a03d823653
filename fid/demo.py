"""``make demo``: summarise the demo runs against the sample data's known truth.

Usage: python -m fid.demo SHIPPED.csv REGENERATED.csv RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

TRUTH = {"a1": 5.0, "a2": 10.0, "b1": 1.0, "b2": 2.0}


def main(argv: list[str]) -> int:
    from .io import read_columns, read_run

    shipped, regenerated, *runs = argv
    names = ["t", "u", "y", "y_clean", "x1", "x2"]
    a, _ = read_columns(Path(shipped), names)
    b, _ = read_columns(Path(regenerated), names)
    same = all(np.array_equal(a[k], b[k]) for k in names)
    noise = a["y"] - a["y_clean"]
    snr = 20 * np.log10(np.std(a["y_clean"]) / np.std(noise))
    print(
        f"sample data {shipped}: {a['t'].size} samples, dt {a['t'][1] - a['t'][0]:g} s, "
        f"σ_v {np.std(noise):.4f}, SNR {snr:.1f} dB; regenerated: "
        f"{'bit-identical' if same else 'DIFFERENT'}"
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
        for method, est in doc["estimates"].items():
            vals = dict(zip(TRUTH, est["a"] + est["b"], strict=True))
            err = max(abs(vals[k] - v) / v for k, v in TRUTH.items())
            fp = est["fit_percent"]
            vfp = est.get("validation_fit_percent")
            sa = est.get("std_alpha")
            alpha = f"{est.get('alpha', 0.6):.4f}" + ("±" if sa else " ")
            obs = ""
            observer = doc.get("observer") or {}
            if observer.get("mode") == "adaptive" and method == observer.get("parameters_from"):
                e = cols["x_hat1"][half] - a["x1"][half]
                obs = f"{np.sqrt(np.mean(e**2)):.2e}"
            mark = "*" if method == doc["selected"] else " "
            print(
                f"{label:<22} {method + mark:<6} {alpha:>8}"
                + " ".join(f"{vals[k]:8.4f}" for k in TRUTH)
                + f" {100 * err:7.2f}% {fp if fp is None else f'{fp:7.2f}':>7}"
                + f" {'-' if vfp is None else f'{vfp:7.2f}':>7} {obs:>9}"
            )
        search = doc.get("alpha") or {}
        if search.get("mode") == "auto":
            print(
                f"{'':<22} α search: α̂ = {search['estimate']:.4f} ± {search['std']:.4f} "
                f"(corr with a1 {search['corr_a1']:.3f}, {search['evaluations']} srivc fits)"
            )
        rt = (doc.get("metrics") or {}).get("residual_test")
        if rt:
            print(f"{'':<22} {doc['selected']}: {rt['summary']}")
        for w in doc["warnings"]:
            print(f"{'':<22} warning: {w}")
    print(
        "\n* selected by fit.json's selection_rule (validation fit when validated, else fit %, "
        "among converged stable estimates); α± estimated; val %: fit on the held-out data; "
        "x̂1 err: RMS of the adaptive observer's x̂1 - x1 over the second half of the record"
    )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
