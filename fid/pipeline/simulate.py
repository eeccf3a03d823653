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
    models : tuple of CommensurateTF
        The simulated plant: every input's N_i/D (several: ``columns`` then has ``u1, u2, …``
        and no pseudo-state); ``model`` is the first's.
    meta : dict
        The settings (model, input, dt, samples, x0, noise, seed, inter-sample), JSON-ready:
        written into the file's ``fid`` metadata.
    """

    columns: dict[str, np.ndarray]
    models: tuple[CommensurateTF, ...]
    meta: dict

    @property
    def model(self) -> CommensurateTF:
        """The first input's N/D (one input's plant)."""
        return self.models[0]

    def describe(self) -> str:
        """The model as text: G, or G1·u1 + G2·u2 + … for several inputs, with each input's
        dead time (e^{-τs}) and the rest levels (y = y0 + G·(u − u0)) when there are any."""
        models = self.models
        delays = list(self.meta.get("delays") or [self.meta.get("delay") or 0.0])
        delays += [0.0] * (len(models) - len(delays))
        u0, y0 = self.meta.get("u0") or 0.0, self.meta.get("y0") or 0.0
        terms = []
        for i, (G, tau) in enumerate(zip(models, delays, strict=False), start=1):
            u = "u" if len(models) == 1 else f"u{i}"
            if i == 1 and u0:
                u = f"({u} − {u0:g})"
            lag = f"·e^(−{tau:g}s)" if tau else ""
            terms.append(f"{G}{lag}" if u == "u" and len(models) == 1 else f"{G}{lag}·{u}")
        text = " + ".join(terms)
        return f"{y0:g} + {text}" if y0 else text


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
    delay=0.0,
    u0: float = 0.0,
    y0: float = 0.0,
) -> SimulationRun:
    """Simulate ``fid simulate``'s record: t, u, y, y_clean, x1…xn.

    Several inputs (docs/several-inputs.md): ``num`` a list of numerators, one per input, over
    the common ``den``; ``input`` one kind (or file) for all or one per input (each input its
    own seed stream, so two random inputs differ); ``intersample`` one value or one per input
    (``"zoh,foh"``). y = Σ_i N_i/D u_i (+ the free response of ``x0``); the columns are then
    ``u1, u2, …`` instead of ``u``.

    Parameters
    ----------
    num : sequence of float, or sequence of sequences
        b1…bm, highest power of s^α first; or one such numerator per input.
    den : sequence of float
        1, a1…an (normalised to monic).
    alpha : float
        The commensurate order in (0, 1].
    x0 : sequence of float, optional
        The initial pseudo-state (observable canonical form) [default: at rest].
    input : str or Signals, or a sequence of them
        One of :data:`fid.excitation.KINDS`, or a loaded log with columns t, u
        (:func:`fid.io.load_input` of a CSV/Parquet file, uniformly sampled: its grid replaces
        ``dt``/``duration``; ``fid simulate`` loads a file given by name); or one per input.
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
        How u moves between samples: ``zoh`` or ``foh``; or one per input (``"zoh,foh"``).
    delay : float, str or sequence of float
        Dead time τ ≥ 0 of u in s (G(s)e^{-τs}, exact for any τ; shorter than the record); or
        one per input (``"0.3,0.5"``: y = Σ_i N_i/D u_i(t − τ_i)).
    u0, y0 : float
        The rest levels (the plant at rest at (u0, y0) before t0): y = y0 + G(p)[u − u0]. A
        generated (first) input is written as u0 + the excitation; an input file's u is taken
        as is. With several inputs, u0 is the first input's (the others rest at 0).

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
    from ..excitation import KINDS, check_finite_output
    from ..fractional import simulate
    from ..inputs import per_input, per_input_delays

    models = _models(num, den, alpha)
    G, k = models[0], len(models)
    noise_std = _check_nonneg(noise_std, "noise-std")
    u0, y0, seed = _levels_and_seed(u0, y0, seed)
    # the first input and the noise keep their single-input streams; input i ≥ 2 takes
    # child i of the same SeedSequence
    seeds = np.random.SeedSequence(seed).spawn(k + 1)
    input_seeds, noise_seed = [seeds[0], *seeds[2:]], seeds[1]
    kinds = [input] if isinstance(input, str) or hasattr(input, "u") else list(input)
    if len(kinds) == 1:
        kinds = kinds * k
    if len(kinds) != k:
        raise SpecError(
            f"input must be one kind or one per input ({k} numerators), got {len(kinds)}"
        )
    hows = per_input(intersample, k)
    t, us, dt, input_meta = _inputs(kinds, models, input_seeds, dt, duration)
    taus = per_input_delays(delay, k)
    if u0 and kinds[0] in KINDS:  # the excitation is the deviation from the rest level
        us[0] = u0 + us[0]
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below, in words
        r = simulate(G, us[0] - u0 if u0 else us[0], dt, x0=x0, intersample=hows[0], delay=taus[0])
        y_clean = np.asarray(r.y) + y0
        for Gi, ui, how, tau in zip(models[1:], us[1:], hows[1:], taus[1:], strict=True):
            y_clean = y_clean + simulate(Gi, ui, dt, intersample=how, delay=tau).y
    noise = np.random.default_rng(noise_seed).standard_normal(t.size) * noise_std
    columns = {"t": t}
    if k == 1:
        columns["u"] = us[0]
    else:
        columns |= {f"u{i + 1}": ui for i, ui in enumerate(us)}
    columns |= {"y": y_clean + noise, "y_clean": y_clean}
    if k == 1:  # the pseudo-state of the realisation of one input
        for i in range(G.n):
            columns[f"x{i + 1}"] = r.x[:, i]
    check_finite_output(columns)
    meta = _meta(models, input_meta, dt, t.size, x0, noise_std, seed, hows, taus, (u0, y0))
    return SimulationRun(columns=columns, models=tuple(models), meta=meta)


def _models(num, den, alpha) -> list:
    """Every input's N_i/D (the first checked stable), within the sizes fid simulates."""
    from ..fractional import CommensurateTF
    from ..limits import MAX_INPUTS, MAX_ORDER

    nums = _numerators(num)
    if len(den) - 1 > MAX_ORDER:
        raise SpecError(
            f"den has {len(den)} coefficients; fid simulates at most n = {MAX_ORDER} "
            f"({MAX_ORDER + 1} coefficients 1, a1…an)"
        )
    if len(nums) > MAX_INPUTS:
        raise SpecError(
            f"num is given {len(nums)} times; fid simulates at most {MAX_INPUTS} inputs"
        )
    G = CommensurateTF(nums[0], den, alpha).check_stable()
    return [G] + [CommensurateTF(b, den, alpha) for b in nums[1:]]


def _levels_and_seed(u0, y0, seed) -> tuple[float, float, int]:
    """u0, y0 (finite) and the seed (a whole number ≥ 0), checked."""
    for name, v in (("u0", u0), ("y0", y0)):
        if not math.isfinite(float(v)):
            raise SpecError(f"{name} must be a finite number, got {v}")
    if int(seed) != seed or seed < 0:
        raise SpecError(f"seed must be a non-negative integer, got {seed}")
    return float(u0), float(y0), int(seed)


def _meta(models, input_meta, dt, n, x0, noise_std, seed, hows, taus, levels) -> dict:
    """The simulation's metadata (what the writers record beside the columns)."""
    G, k = models[0], len(models)
    meta: dict[str, Any] = {
        "model": {"num": G.num.tolist(), "den": G.den.tolist(), "alpha": G.alpha}
    }
    if k > 1:
        meta["model"]["inputs"] = [{"num": Gi.num.tolist()} for Gi in models]
    meta["input"] = input_meta[0]
    if k > 1:
        meta["inputs"] = input_meta
    meta.update(
        {
            "dt": dt,
            "n_samples": int(n),
            "x0": None if x0 is None else [float(v) for v in x0],
            "noise_std": noise_std,
            "seed": seed,
            "intersample": ",".join(hows) if k > 1 else hows[0],
        }
    )
    if any(taus):  # recorded only when there is one: records without stay as they were
        meta["delay"] = taus[0]
        if k > 1:
            meta["delays"] = list(taus)
    u0, y0 = levels
    if u0 or y0:  # only when set: the shipped sample files' metadata stays as it was
        meta.update({"u0": u0, "y0": y0})
    return meta


def _numerators(num) -> list[list[float]]:
    """One numerator, or a list of them (one per input)."""
    items = list(num)
    if items and all(isinstance(v, (list, tuple, np.ndarray)) for v in items):
        if not items:
            raise SpecError("num must list at least one numerator")
        return [list(v) for v in items]
    return [items]


def _inputs(kinds, models, input_seeds, dt, duration):
    """The time grid and every input: generated kinds on the grid of ``dt``/``duration``, or
    loaded logs (the first one's t sets the grid; every log must share it)."""
    from ..excitation import KINDS, check_sample_count, excitation
    from ..fractional import check_grid

    for k in kinds:
        if isinstance(k, str) and k not in KINDS:
            raise SpecError(
                f"input must be one of {', '.join(KINDS)} or a loaded log (fid.io.load_input, "
                f"which fid simulate uses for a file), got {k!r}"
            )
    files = [k for k in kinds if not isinstance(k, str)]
    if files:
        if dt is not None or duration is not None:
            raise SpecError(
                "--dt and --duration cannot be combined with an input file: "
                "the file's t sets the grid"
            )
        for sig in files:
            if sig.dt is None:
                raise SpecError(
                    f"input file {sig.source.path!r} must be uniformly sampled (t = k·dt)"
                )
        first = files[0]
        dt, t = first.dt, np.asarray(first.t)
        for sig in files:
            if sig.n_samples != t.size or not np.allclose(sig.t, t, rtol=0, atol=1e-9 * dt):
                raise SpecError(
                    f"input file {sig.source.path!r} is not on the grid of "
                    f"{first.source.path!r}: every input file must share one t"
                )
    else:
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
    us, metas = [], []
    for kind, ss in zip(kinds, input_seeds, strict=True):
        if kind in KINDS:
            wb = models[0].bandwidth()  # the common denominator's band
            seed = int(np.random.default_rng(ss).integers(2**63))
            us.append(excitation(kind, t, wb, seed=seed))
            metas.append({"kind": kind, "bandwidth_rad_s": wb})
        else:
            us.append(np.asarray(kind.u))
            metas.append({"kind": "file", "path": kind.source.path, "sha256": kind.source.sha256})
    return t, us, dt, metas
