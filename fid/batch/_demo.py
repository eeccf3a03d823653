"""A fleet to show ``fid batch``: 30 logs of one plant family (``make fleet-demo``).

The family is the paper's plant G(s) = (b1 s^α + b2)/(s^{2α} + a1 s^α + a2), α = 0.6,
(a1, a2, b1, b2) = (5, 10, 1, 2), logged for N = 2001 samples (dt = 0.05 s, multisine input,
output noise std 0.01). Units U01…U22 have one log each; U23 has eight. Each unit's parameters
are the family's plus a unit offset of std ``spread`` standard errors (the small unit-to-unit
spread); the standard error of each parameter is measured by fitting one nominal log. Three
units have one parameter shifted by ``shift`` standard errors (U05: a1 up, U12: b2 down, U19:
a2 up); U23's a1 drifts linearly by ``drift`` standard errors over its eight logs (from −drift/2
to +drift/2, so its mean is the family's). Times: one log a day from 2026-01-01, in the file
name (``U07_20260107T080000.csv``).

Run ``python -m fid.batch._demo OUT`` (or ``make fleet-demo``).
"""

from __future__ import annotations

import sys
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["FAMILY", "PIPELINE", "TIME_PATTERN", "UNIT_PATTERN", "make_fleet"]

FAMILY = {"a1": 5.0, "a2": 10.0, "b1": 1.0, "b2": 2.0}
ALPHA = 0.6
SIM: dict[str, Any] = {"dt": 0.05, "duration": 100.0, "noise_std": 0.01, "input": "multisine"}
PIPELINE: dict[str, Any] = {"alpha": ALPHA, "n": 2, "m": 2, "methods": "ls,srivc"}
SHIFTED = {"U05": ("a1", +1), "U12": ("b2", -1), "U19": ("a2", +1)}
DRIFTING = ("U23", "a1")
TIME_PATTERN = r"(?P<t>\d{8}T\d{6})"
UNIT_PATTERN = r"^(?P<unit>U\d+)_"


def _standard_errors(folder: Path, seed: int) -> dict[str, float]:
    from ..app.commands import simulate_to_file
    from ..io import load
    from ..pipeline import fit_run
    from ..spec import build_spec

    path = folder / ".nominal.csv"
    simulate_to_file(
        path, num=[FAMILY["b1"], FAMILY["b2"]], den=[1, FAMILY["a1"], FAMILY["a2"]],
        alpha=ALPHA, seed=seed + 99_999, force=True, **SIM,
    )  # fmt: skip
    try:
        rec = fit_run(load(path), build_spec(**PIPELINE))
    finally:
        path.unlink(missing_ok=True)
    e = rec.results[rec.selected].estimate
    std = list(e.std_a) + list(e.std_b)
    return dict(zip(["a1", "a2", "b1", "b2"], (float(s) for s in std), strict=True))


def make_fleet(
    folder, *, seed: int = 0, shift: float = 8.0, drift: float = 8.0, spread: float = 0.3
) -> dict:
    """Write the fleet's 30 logs (CSV) into ``folder`` and return the truth.

    Parameters
    ----------
    folder : str or Path
        Created when missing; existing demo logs are replaced.
    seed : int
        Seeds the unit offsets and every log's input and noise.
    shift, drift, spread : float
        In standard errors of one log's estimate: the three shifted units' shift, U23's
        total drift, and the unit-to-unit spread (std).

    Returns
    -------
    dict
        ``files`` (the logs), ``std`` (the measured standard errors), ``outliers`` (unit →
        shifted parameter), ``drifting`` (unit, parameter), ``time_pattern``,
        ``unit_pattern``, ``pipeline``.
    """
    from ..app.commands import simulate_to_file

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    std = _standard_errors(folder, seed)
    rng = np.random.default_rng(seed)
    start = datetime(2026, 1, 1, 8, 0, 0, tzinfo=UTC)
    plan = [(f"U{u:02d}", 0) for u in range(1, 23)] + [(DRIFTING[0], k) for k in range(8)]
    days = rng.permutation(30)
    offsets: dict[str, dict[str, float]] = {}
    files = []
    for j, (unit, k) in enumerate(plan):
        if unit not in offsets:
            offsets[unit] = {p: spread * std[p] * rng.standard_normal() for p in FAMILY}
            if unit in SHIFTED:
                p, sign = SHIFTED[unit]
                offsets[unit][p] += sign * shift * std[p]
        theta = {p: FAMILY[p] + offsets[unit][p] for p in FAMILY}
        if unit == DRIFTING[0]:
            p = DRIFTING[1]
            theta[p] += drift * std[p] * (k / 7 - 0.5)
            when = start + timedelta(days=4 * k + 1)
        else:
            when = start + timedelta(days=int(days[j]))
        name = f"{unit}_{when.strftime('%Y%m%dT%H%M%S')}.csv"
        simulate_to_file(
            folder / name, num=[theta["b1"], theta["b2"]], den=[1, theta["a1"], theta["a2"]],
            alpha=ALPHA, seed=seed * 1000 + j, force=True, **SIM,
        )  # fmt: skip
        files.append(str(folder / name))
    return {
        "files": files,
        "std": std,
        "outliers": {u: p for u, (p, _) in SHIFTED.items()},
        "drifting": DRIFTING,
        "time_pattern": TIME_PATTERN,
        "unit_pattern": UNIT_PATTERN,
        "pipeline": PIPELINE,
    }


def write_pipeline(path) -> Path:
    """The demo's pipeline file (known α, ls + srivc)."""
    path = Path(path)
    path.write_text(
        "# fid fleet demo: the family's structure at known alpha; ls starts srivc\n"
        + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in PIPELINE.items())
    )
    return path


if __name__ == "__main__":
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "fleet_demo")
    truth = make_fleet(out / "logs", seed=int(sys.argv[2]) if len(sys.argv) > 2 else 0)
    write_pipeline(out / "fleet.toml")
    print(
        f"wrote {len(truth['files'])} logs to {out / 'logs'}: shifted "
        + ", ".join(f"{u} ({p})" for u, p in truth["outliers"].items())
        + f"; drifting {truth['drifting'][0]} ({truth['drifting'][1]})",
        file=sys.stderr,
    )
