"""``make demo``: summarise a freshly simulated record against the shipped sample data.

Usage: python -m fid.demo NEW.csv SHIPPED.csv
"""

from __future__ import annotations

import sys

import numpy as np


def summary(path: str) -> dict:
    from .io import read_columns

    cols, names = read_columns(path, ["t", "u", "y", "y_clean"])
    t, u, y, yc = cols["t"], cols["u"], cols["y"], cols["y_clean"]
    noise = y - yc
    snr = 20 * np.log10(np.std(yc) / np.std(noise)) if np.std(noise) > 0 else np.inf
    return {
        "columns": names,
        "n": t.size,
        "dt": float(t[1] - t[0]),
        "T": float(t[-1]),
        "u": (float(u.min()), float(u.max()), float(np.std(u))),
        "y": (float(y.min()), float(y.max()), float(np.std(y))),
        "noise_std": float(np.std(noise)),
        "snr_db": float(snr),
        "cols": cols,
    }


def main(argv: list[str]) -> int:
    new, shipped = argv
    a, b = summary(new), summary(shipped)
    same = all(np.array_equal(a["cols"][k], b["cols"][k]) for k in a["cols"])
    print(f"sample data: {shipped}")
    print(f"  columns      {', '.join(b['columns'])}")
    print(f"  samples      {b['n']} at dt = {b['dt']:g} s ({b['T']:g} s)")
    print("  model        G(s) = (s^0.6 + 2)/(s^1.2 + 5 s^0.6 + 10), x(0) = [0.01, 0.01]")
    print(f"  u            min {b['u'][0]:+.3f}  max {b['u'][1]:+.3f}  std {b['u'][2]:.3f}")
    print(f"  y            min {b['y'][0]:+.4f}  max {b['y'][1]:+.4f}  std {b['y'][2]:.4f}")
    print(f"  noise        std {b['noise_std']:.4f} (σ_v² = {b['noise_std'] ** 2:.2e}),"
          f" SNR {b['snr_db']:.1f} dB")
    print(f"  regenerated  {new}: {'identical' if same else 'DIFFERENT'} to the shipped data")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
