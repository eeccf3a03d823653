"""Method 1 (state-variable filter, eq. (16)) and method 2 (Poisson moment functionals, (19))."""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..fractional import INTERSAMPLE, FilterBank
from ..types import Filtered, FilterSpec, ModelStructure, Signals
from ._spec import check_filter, default_omega

__all__ = ["prefilter", "resolve_filter"]


def require_uniform(signals: Signals) -> float:
    """The sample interval, or DataError: the exact convolutions need a uniform grid."""
    if signals.dt is None:
        d = np.diff(signals.t)
        mcap = signals.source.format == "mcap"  # time stamps of a log: offer --resample
        raise DataError(
            f"sampling is not uniform (intervals from {d.min():.6g} to {d.max():.6g} s"
            + (", after dropping non-finite rows" if signals.notes and not mcap else "")
            + "); fid's exact prefilters need a uniform grid — "
            + (
                f"pass --resample DT to interpolate u and y onto one (e.g. --resample "
                f"{float(np.median(d)):.3g}, the median interval)"
                if mcap
                else "resample the log first"
            )
        )
    return signals.dt


def resolve_filter(spec: FilterSpec | str, signals: Signals, structure: ModelStructure):
    """Turn ``auto``/``svf``/``gpmf`` into a concrete :class:`FilterSpec` and check it.

    Returns the spec and a note saying how ω was chosen (None when it was given).
    """
    note = None
    require_uniform(signals)
    if isinstance(spec, str):
        omega, w_y = default_omega(np.asarray(signals.y), signals.dt, structure.alpha)
        kind = "svf" if spec in ("auto", "svf") else "gpmf"
        spec = FilterSpec(
            kind, omega=float(f"{omega:.4g}"), kappa=structure.n if kind == "gpmf" else None
        )
        note = (
            f"prefilter {spec.describe()} chosen from the data: 25% of the power of y lies "
            f"below {w_y:.3g} rad/s, ω = ({w_y:.3g})^α"
        )
    return check_filter(spec, structure.n, structure.alpha), note


def _powers(top: int, width: int) -> np.ndarray:
    """Rows λ^k for k = top … 0 as coefficient arrays of length ``width`` (highest first)."""
    rows = np.zeros((top + 1, width))
    for i, k in enumerate(range(top, -1, -1)):
        rows[i, width - 1 - k] = 1.0
    return rows


def prefilter(
    signals: Signals, structure: ModelStructure, spec: FilterSpec, *, intersample: str = "zoh"
) -> Filtered:
    """Filter u and y into the regression of method 1 (svf) or method 2 (gpmf).

    u is taken held (``zoh``) or linear (``foh``) between samples, y linear; every column is
    the exact response of its filter to the interpolated signal (Mittag-Leffler kernels, FFT).
    The filters start at rest at t_0 (signals are zero before the first sample).

    Raises
    ------
    DataError
        Non-uniform sampling (the exact convolution needs a uniform grid).
    """
    if intersample not in INTERSAMPLE:
        raise DataError(f"intersample must be one of {', '.join(INTERSAMPLE)}, got {intersample!r}")
    require_uniform(signals)
    n, m, alpha = structure.n, structure.m, structure.alpha
    y, u = np.asarray(signals.y), np.asarray(signals.u)
    den = spec.denominator(n)
    q = den.size - 1
    top = n - 1 if spec.kind == "svf" else n  # gpmf needs p^{nα}y/H as the target
    bank = FilterBank(_powers(top, q + 1), den, alpha, signals.dt, y.size, roots=spec.roots(n))
    fy = bank.apply(y, "foh")
    fu = bank.apply(u, intersample)
    first = 0 if spec.kind == "svf" else 1  # row of λ^{n-1}
    rows = slice(first, first + n)
    if spec.kind == "svf":
        target, y_cols = y.copy(), fy[:, rows]
    else:
        target, y_cols = fy[:, 0], -fy[:, rows]
    u_cols = fu[:, first + n - m : first + n]
    return Filtered(
        spec=spec,
        structure=structure,
        dt=signals.dt,
        intersample=intersample,
        target=target,
        y_cols=y_cols,
        u_cols=u_cols,
        noise_hat=bank.hat[:, rows],
        noise_hat_first=bank.hat_first[:, rows],
        filter_den=den,
    )
