"""Simulate a record: ``fid simulate``'s model, input and noisy output."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SpecError

if TYPE_CHECKING:
    from ..fractional import CommensurateTF

__all__ = ["SimulationRun", "simulate_run"]


@dataclass(frozen=True)
class SimulationRun:
    """A simulated record: the columns to write and how they were made.

    Attributes
    ----------
    columns : dict of str to ndarray
        ``t, u, y, y_clean, x1…xn``, each shape (N,).
    model : CommensurateTF
        The simulated plant.
    meta : dict
        The settings (model, input, dt, samples, x0, noise, seed, inter-sample), JSON-ready:
        written into the file's ``fid`` metadata.
    """

    columns: dict[str, np.ndarray]
    model: CommensurateTF
    meta: dict


def _check_nonneg(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise SpecError(f"{name} must be a finite number ≥ 0, got {value}")
    return v


def simulate_run(
    *,
    num,
    den,
    alpha: float,
    x0=None,
    input: str = "multisine",
    dt: float | None = None,
    duration: float | None = None,
    noise_std: float = 0.0,
    seed: int = 0,
    intersample: str = "zoh",
    u0: float = 0.0,
    y0: float = 0.0,
) -> SimulationRun:
    """Simulate ``fid simulate``'s record: t, u, y, y_clean, x1…xn.

    Parameters
    ----------
    num : sequence of float
        b1…bm, highest power of s^α first.
    den : sequence of float
        1, a1…an (normalised to monic).
    alpha : float
        The commensurate order in (0, 1].
    x0 : sequence of float, optional
        The initial pseudo-state (observable canonical form) [default: at rest].
    input : str
        One of :data:`fid.excitation.KINDS` or a CSV/Parquet file with columns t, u (uniformly
        sampled; its grid replaces ``dt``/``duration``).
    dt : float, optional
        Sample interval, s [default: 0.01].
    duration : float, optional
        Record length, s [default: 100].
    noise_std : float
        Std of the white Gaussian noise added to y.
    seed : int
        Seed of the input and noise generators: independent streams of
        ``numpy.random.SeedSequence(seed)``.
    intersample : str
        How u moves between samples: ``zoh`` or ``foh``.
    u0, y0 : float
        The rest levels (the plant at rest at (u0, y0) before t0): y = y0 + G(p)[u − u0]. A
        generated input is written as u0 + the excitation; an input file's u is taken as is.

    Returns
    -------
    SimulationRun

    Raises
    ------
    SpecError
        An invalid model or setting.
    UnstableError
        The model is not stable.
    """
    from ..excitation import KINDS, check_finite_output, check_sample_count, excitation
    from ..fractional import CommensurateTF, check_grid, simulate

    G = CommensurateTF(num, den, alpha).check_stable()
    noise_std = _check_nonneg(noise_std, "noise-std")
    for name, v in (("u0", u0), ("y0", y0)):
        if not math.isfinite(float(v)):
            raise SpecError(f"{name} must be a finite number, got {v}")
    u0, y0 = float(u0), float(y0)
    if int(seed) != seed or seed < 0:
        raise SpecError(f"seed must be a non-negative integer, got {seed}")
    input_seed, noise_seed = np.random.SeedSequence(int(seed)).spawn(2)
    meta: dict[str, Any] = {
        "model": {"num": G.num.tolist(), "den": G.den.tolist(), "alpha": G.alpha}
    }
    if input in KINDS:
        dt = 0.01 if dt is None else dt
        duration = 100.0 if duration is None else float(duration)
        dt = check_grid(dt, 2)
        if not (math.isfinite(duration) and duration >= dt):
            raise SpecError(
                f"duration must span at least two samples (≥ dt={dt:g} s), got {duration:g}"
            )
        n = int(math.floor(duration / dt + 1e-9)) + 1
        check_sample_count(n, dt=dt, duration=duration)
        t = dt * np.arange(n)
        wb = G.bandwidth()
        u = u0 + excitation(
            input, t, wb, seed=int(np.random.default_rng(input_seed).integers(2**63))
        )
        meta["input"] = {"kind": input, "bandwidth_rad_s": wb}
    else:
        from ..io import load_input

        if dt is not None or duration is not None:
            raise SpecError(
                "--dt and --duration cannot be combined with an input file: "
                "the file's t sets the grid"
            )
        sig = load_input(input)
        if sig.dt is None:
            raise SpecError(f"input file {input!r} must be uniformly sampled (t = k·dt)")
        dt, t, u = sig.dt, np.asarray(sig.t), np.asarray(sig.u)
        meta["input"] = {"kind": "file", "path": input, "sha256": sig.source.sha256}
    r = simulate(G, u - u0 if u0 else u, dt, x0=x0, intersample=intersample)
    y_clean = r.y + y0
    noise = np.random.default_rng(noise_seed).standard_normal(t.size) * noise_std
    columns = {"t": t, "u": u, "y": y_clean + noise, "y_clean": y_clean}
    for i in range(G.n):
        columns[f"x{i + 1}"] = r.x[:, i]
    check_finite_output(columns)
    meta.update(
        {
            "dt": dt,
            "n_samples": int(t.size),
            "x0": None if x0 is None else [float(v) for v in x0],
            "noise_std": noise_std,
            "seed": int(seed),
            "intersample": intersample,
        }
    )
    if u0 or y0:  # only when set: the shipped sample files' metadata stays as it was
        meta.update({"u0": u0, "y0": y0})
    return SimulationRun(columns=columns, model=G, meta=meta)
