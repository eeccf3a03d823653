"""Method 1 (state-variable filter, eq. (16)) and method 2 (Poisson moment functionals, (19))."""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..fractional import INTERSAMPLE, FilterBank, free_response_columns, powers
from ..inputs import per_input
from ..types import Filtered, FilterSpec, Grid, ModelStructure, Signals, handover
from ._reference import reference_projection
from ._spec import check_filter, default_omega

__all__ = ["describe_grid", "make_grid", "prefilter", "resolve_filter"]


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


def resolve_filter(spec: FilterSpec | str, signals: Signals | Grid, structure: ModelStructure):
    """Turn ``auto``/``svf``/``gpmf`` into a concrete :class:`FilterSpec` and check it.

    Returns the spec and a note saying how ω was chosen (None when it was given).

    Parameters
    ----------
    spec : FilterSpec or str
        A concrete filter, or ``"auto"``/``"svf"``/``"gpmf"`` to put ω at the data's bandwidth
        (:func:`default_omega`; gpmf with κ = n).
    signals : Signals or Grid
        The data whose y places ω (Signals must be uniformly sampled).
    structure : ModelStructure
        α and n, which the filter must fit.

    Returns
    -------
    spec : FilterSpec
        The checked filter.
    note : str or None
        How ω was chosen, or None when the filter was given.

    Raises
    ------
    DataError
        Non-uniform sampling passed as Signals.
    SpecError
        The filter does not fit n, or is not stable (:func:`check_filter`).
    """
    note = None
    dt = require_uniform(signals) if isinstance(signals, Signals) else signals.dt
    if isinstance(spec, str):
        omega, w_y = default_omega(np.asarray(signals.y), dt, structure.alpha)
        kind = "svf" if spec in ("auto", "svf") else "gpmf"
        spec = FilterSpec(
            kind, omega=float(f"{omega:.4g}"), kappa=structure.n if kind == "gpmf" else None
        )
        note = (
            f"prefilter {spec.describe()} chosen from the data: 25% of the power of y lies "
            f"below {w_y:.3g} rad/s, ω = ({w_y:.3g})^α"
        )
    return check_filter(spec, structure.n, structure.alpha), note


def prefilter(
    signals: Signals | Grid,
    structure: ModelStructure,
    spec: FilterSpec,
    *,
    intersample: str = "zoh",
    ic: bool = False,
    offsets: bool = False,
) -> Filtered:
    """Filter u and y into the regression of method 1 (svf) or method 2 (gpmf).

    u is taken held (``zoh``) or linear (``foh``) between samples, y linear; every column is
    the exact response of its filter to the interpolated signal (Mittag-Leffler kernels, FFT).
    The filters start at rest at t_0 (signals are zero before the first sample). With ``ic``
    the x(0) regressors p^{kα}/F·s^{α-1} are computed too. A :class:`Grid` (from
    :func:`make_grid`, e.g. of a non-uniform log) is filtered on its grid, the regression
    formed at its ``rows``.

    Parameters
    ----------
    signals : Signals or Grid
        u and y, uniformly sampled, or on the filters' grid of :func:`make_grid`.
    structure : ModelStructure
        α, n, m of the model to fit.
    spec : FilterSpec
        The filter: ``svf`` (F(p^α), method 1) or ``gpmf`` ((p^α+ω)^κ, method 2), checked
        (:func:`resolve_filter`).
    intersample : str, optional
        How u moves between samples: ``zoh`` (held) or ``foh`` (linear); for several inputs
        one value for all or one per input (``"foh,zoh"``). A Grid carries its own.
    ic : bool, optional
        Also compute the x(0) regressors.
    offsets : bool, optional
        Also compute the regressors of a rest level (u0, y0 estimated): the x(0) columns
        and the step column s^{-1}/F.

    Returns
    -------
    Filtered
        The target z and the regressor columns p^{kα}y/F, p^{kα}u/F (+ x(0) columns), with the
        kernels that filter v̂ for nc-ls and rls.

    Raises
    ------
    DataError
        Non-uniform sampling passed as Signals (make a Grid first), or an unknown
        ``intersample``.
    """
    k = signals.n_inputs
    if isinstance(signals, Signals):
        dt, sample_rows = require_uniform(signals), None
        hows, taus = per_input(intersample, k), (0.0,) * k
    else:  # a Grid carries every input's inter-sample assumption and dead time
        dt, sample_rows = signals.dt, signals.rows
        hows, taus = signals.intersamples, signals.delays
    intersample = hows[0]
    for how in hows:
        if how not in INTERSAMPLE:
            raise DataError(f"intersample must be one of {', '.join(INTERSAMPLE)}, got {how!r}")
    if k != structure.n_inputs:
        raise DataError(f"the model has {structure.n_inputs} inputs (one m each) and the data {k}")
    every = tuple(zip(signals.inputs, hows, structure.ms, taus, strict=True))
    n, alpha = structure.n, structure.alpha
    y = np.asarray(signals.y)
    den = spec.denominator(n)
    q = den.size - 1
    # gpmf needs p^{nα}y/H as the target, a direct term (m = n + 1) p^{nα}u/F (biproper)
    top = n - 1 if spec.kind == "svf" and not structure.biproper else n
    bank = FilterBank(powers(top, q + 1), den, alpha, dt, y.size, roots=spec.roots(n))
    first = top - (n - 1)  # row of λ^{n-1}
    rows = slice(first, first + n)
    # every array below is new (or a view of one) and handed over to Filtered without a copy
    # (svf: y needs only λ^{n-1} … λ^0)
    fy = handover(bank.apply(y, "foh", slice(None) if spec.kind == "gpmf" else rows))
    input_cols = tuple(  # each input's m used, its own inter-sample assumption and τ_i
        handover(bank.apply(np.asarray(ui), how, slice(first + n - mi, first + n), delay=di))
        for ui, how, mi, di in every
    )
    if spec.kind == "svf":
        target, y_cols = handover(y.copy()), fy
    else:
        target, y_cols = fy[:, 0], handover(-fy[:, rows])
    ic_cols = free_response_columns(bank.poles, alpha, dt, y.size, n) if ic or offsets else None
    step_col = bank.step[:, -1] + bank.direct[-1] if offsets else None  # 1/F applied to H
    # a delayed input's rest level moves with it: u0's columns are a unit step's at t0 + τ_i
    # (each delayed input's own, through its numerator's rows)
    step_u_cols: tuple[np.ndarray | None, ...] = ()
    if offsets:
        step_u_cols = tuple(
            handover(
                bank.apply(np.ones(y.size), how, slice(first + n - mi, first + n), delay=di)
            )  # fmt: skip
            if di
            else None
            for _, how, mi, di in every
        )
    return Filtered(
        spec=spec,
        structure=structure,
        dt=dt,
        intersample=intersample,
        target=target,
        y_cols=y_cols,
        input_cols=input_cols,
        noise_hat=handover(bank.hat)[:, rows],
        noise_hat_first=handover(bank.hat_first)[:, rows],
        filter_den=den,
        ic_cols=ic_cols,
        rows=sample_rows,
        step_col=step_col,
        step_u_cols=step_u_cols,
        delays=tuple(float(d) for d in taus),
    )


# Oversampling of the median interval for the grid of a non-uniform log: sample times move by
# at most half a grid step, median/20.
GRID_OVERSAMPLE = 10
# A non-uniform log whose fine grid would exceed this many points per sample has long gaps.
GRID_MAX_RATIO = 50


#: ``--split-gaps``: an interval longer than this many median intervals is a gap
GAP_FACTOR = 10


def gap_windows(signals: Signals) -> tuple[tuple[float, float], ...]:
    """The pieces of a log between its gaps in time (``--split-gaps``): (start, end) in s
    from its first sample, one piece for a log without a gap.

    A gap is an interval longer than :data:`GAP_FACTOR` median intervals: the plant ran on
    while nothing was logged, so what follows starts from an unknown state — another
    experiment of the same plant, fitted jointly (docs/joint.md).

    Parameters
    ----------
    signals : Signals
        The log.

    Returns
    -------
    tuple of (float, float)
    """
    t = np.asarray(signals.t, dtype=float)
    if t.size < 3:
        return ((float(t[0]), float(t[-1])),)
    d = np.diff(t)
    cuts = np.flatnonzero(d > GAP_FACTOR * float(np.median(d)))
    bounds = np.concatenate([[0], cuts + 1, [t.size]])
    return tuple(
        (float(t[i]), float(t[j - 1])) for i, j in zip(bounds[:-1], bounds[1:], strict=True)
    )


def make_grid(signals: Signals, intersample: str = "zoh") -> Grid:
    """The grid the exact filters run on (see :class:`~fid.types.Grid`).

    Uniform sampling: the samples themselves. Non-uniform: step h = median interval /
    ``GRID_OVERSAMPLE``; each t_k is rounded to the nearest grid point (shift ≤ h/2, reported);
    u is held (or linear) and y linear between the original samples — the same assumption as
    on a uniform log, evaluated exactly on the grid. Nothing is resampled: regressions and fits
    use only the original samples (``Grid.rows``).

    Parameters
    ----------
    signals : Signals
        The log.
    intersample : str, optional
        How u moves between samples: ``zoh`` (held) or ``foh`` (linear); for several inputs
        one value for all or one per input (``"foh,zoh"``).

    Returns
    -------
    Grid
        u and y on the grid; for a non-uniform log also the grid rows of the samples and the
        largest time shift.

    Raises
    ------
    DataError
        The log has gaps so long that the grid would be unreasonably large, or two samples
        closer than h/2 (they would share a grid point).
    """
    y = np.asarray(signals.y)
    hows = per_input(intersample, signals.n_inputs)
    shares, note = _shares_of_reference(signals)
    if signals.dt is not None:
        return Grid(signals.dt, signals.inputs, y, hows, instruments=shares,
                    instruments_note=note)  # fmt: skip
    t = np.asarray(signals.t) - signals.t[0]
    d = np.diff(t)
    h = float(np.median(d)) / GRID_OVERSAMPLE
    rows = np.floor(t / h + 0.5).astype(np.int64)
    K = int(rows[-1]) + 1
    mcap = signals.source is not None and signals.source.format == "mcap"
    if K > GRID_MAX_RATIO * t.size:
        gap = int(np.argmax(d))
        raise DataError(
            f"sampling is too uneven for an exact fit: the longest gap is {d.max():.6g} s against "
            f"a median interval of {np.median(d):.6g} s, so the filter grid would need {K} points "
            f"for {t.size} samples; pass --split-gaps to fit the pieces on either side of "
            f"the gap (after t = {t[gap]:.6g} s) as experiments of one plant, jointly as one "
            "model, or --window START:END to fit one of them (docs/joint.md)"
            + (", or pass --resample DT" if mcap else "")
        )
    if np.any(np.diff(rows) == 0):
        k = int(np.flatnonzero(np.diff(rows) == 0)[0])
        raise DataError(
            f"samples {k} and {k + 1} are {d[k]:.3g} s apart, below half the filter grid step "
            f"{h:.3g} s (median interval / {GRID_OVERSAMPLE}); drop one of them"
            + (" or pass --resample DT" if mcap else "")
        )
    g = np.arange(K)

    def on_grid(v, how):
        if how == "zoh":
            return np.asarray(v)[np.searchsorted(rows, g, side="right") - 1]
        return np.interp(g, rows, v)

    ins = tuple(on_grid(v, how) for v, how in zip(signals.inputs, hows, strict=True))
    if shares is not None:
        shares = tuple(on_grid(v, how) for v, how in zip(shares, hows, strict=True))
    yg = np.interp(g, rows, y)
    shift = float(np.max(np.abs(rows * h - t)))
    return Grid(h, ins, yg, hows, rows, shift, instruments=shares, instruments_note=note)


def _shares_of_reference(signals: Signals) -> tuple[tuple[np.ndarray, ...] | None, str | None]:
    """Every input's share from the reference r (at the samples) and how it was fitted; (None,
    None) without a reference."""
    r = signals.reference
    if r is None:
        return None, None
    if np.all(r == r[0]):
        raise DataError(
            f"the reference {signals.names.get('r')!r} is constant: it cannot make instruments "
            "(a closed-loop fit needs the set-point to move)"
        )
    fits = [reference_projection(u, r) for u in signals.inputs]
    names = signals.input_names if signals.n_inputs > 1 else ("u",)
    note = "instruments from r: " + "; ".join(
        f"{name} by {f.label}" for name, f in zip(names, fits, strict=True)
    )
    return tuple(f.u_hat for f in fits), note


def describe_grid(signals: Signals, grid: Grid) -> str | None:
    """What was done for a non-uniform log, in one sentence (None for a uniform one).

    Parameters
    ----------
    signals : Signals
        The log.
    grid : Grid
        Its grid from :func:`make_grid`.

    Returns
    -------
    str or None
        The sentence fit.json's ``sampling.note`` holds.
    """
    if grid.rows is None:
        return None
    d = np.diff(np.asarray(signals.t))
    return (
        f"non-uniform sampling (intervals {d.min():.6g} to {d.max():.6g} s): filtered exactly on "
        f"a uniform grid of {grid.dt:.6g} s ({grid.n_grid} points; u "
        f"{'held' if grid.intersample == 'zoh' else 'linear'} and y linear between the "
        f"{grid.n_samples} samples, each time rounded to the grid by at most "
        f"{grid.max_shift:.3g} s); estimates, fits and residuals use only the original samples"
    )
