"""Prediction on a log: a fixed model simulated from the log's input (``fid predict`` and the
``--validate-data`` score of ``fid fit`` share it)."""

from __future__ import annotations

import numpy as np

from .types import Grid

__all__ = ["estimate_initial_state", "predict_output"]


def predict_output(model, grid: Grid, *, x0=None, delay=0.0, u0=0.0, y0: float = 0.0) -> np.ndarray:
    """The output of ``model`` driven by the grid's input, at the log's samples:
    ŷ = y0 + G(p)e^{-τp}[u − u0] (+ the free response of x0), the plant at rest at (u0, y0)
    before t0 (so u − u0 is a step at t0 when the log starts away from u0).

    Parameters
    ----------
    model : CommensurateTF or sequence of CommensurateTF
        A stable model, or one per input of the grid (``Estimate.models``: a common
        denominator), whose outputs add.
    grid : Grid
        The log on its uniform grid (u held or linear between samples, as ``grid.intersample``).
    x0 : array_like, optional
        The initial pseudo-state (observable canonical form) [default: at rest].
    delay : float or sequence of float, optional
        The model's dead time τ in s (u at rest before t_0 + τ): the first input's, or one
        per input (``Estimate.delays``).
    u0 : float or sequence of float, optional
        The rest level of the first input, or one per input [default: 0].
    y0 : float, optional
        The rest level of y [default: 0].

    Returns
    -------
    ndarray, shape (N,)
        ŷ at the samples, exact (:func:`fid.fractional.simulate`).

    Raises
    ------
    UnstableError
        The model is not stable.
    SpecError
        The number of models is not the grid's number of inputs.
    """
    from .errors import SpecError
    from .fractional import simulate

    models = tuple(model) if isinstance(model, (tuple, list)) else (model,)
    if len(models) != grid.n_inputs:
        raise SpecError(
            f"the model has {len(models)} input{'s' if len(models) > 1 else ''} and the log "
            f"{grid.n_inputs}: give one input column per numerator (--u-col a,b)"
        )
    taus = input_delays(delay, len(models))
    levels = input_levels(u0, len(models))
    # each input less its rest level
    u = np.asarray(grid.u) - levels[0] if levels[0] else grid.u
    y = simulate(models[0], u, grid.dt, x0=x0, intersample=grid.intersample, delay=taus[0]).y
    others = zip(models[1:], grid.inputs[1:], grid.intersamples[1:], taus[1:], levels[1:],
                 strict=True)  # fmt: skip
    for G, u, how, tau, level in others:
        u = np.asarray(u) - level if level else u
        y = y + simulate(G, u, grid.dt, intersample=how, delay=tau).y
    return grid.at_samples(y) + y0


def estimate_initial_state(
    model, grid: Grid, y, *, delay=0.0, u0=0.0, y0: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """The log's initial pseudo-state x(0) with the model's θ fixed, and the resulting ŷ.

    y − ŷ_rest is linear in x(0) (Caputo: the free response is C E_α(A t^α) x(0), whose
    columns are :func:`fid.fractional.free_response_columns`), so x(0) is its least-squares
    solution.

    Parameters
    ----------
    model : CommensurateTF
        A stable model.
    grid : Grid
        The log on its grid.
    y : array_like, shape (N,)
        The measured output at the samples.
    delay : float or sequence of float, optional
        The model's dead time τ in s (the first input's, or one per input).
    u0 : float or sequence of float, optional
        The first input's rest level, or one per input (see :func:`predict_output`).
    y0 : float, optional
        y's rest level.

    Returns
    -------
    x0 : ndarray, shape (n,)
    y_hat : ndarray, shape (N,)
        ŷ from x(0).
    """
    from .fractional import free_response_columns, poles_of

    y = np.asarray(y, dtype=float)
    rest = predict_output(model, grid, delay=delay, u0=u0, y0=y0)
    G = model[0] if isinstance(model, (tuple, list)) else model
    cols = grid.at_samples(
        free_response_columns(poles_of(G.den), G.alpha, grid.dt, grid.n_grid, G.n)
    )
    x0, *_ = np.linalg.lstsq(cols, y - rest, rcond=None)
    return x0, rest + cols @ x0


def input_delays(delay, k: int) -> tuple[float, ...]:
    """One dead time per input: a number is the first input's (the others 0), a sequence has
    one per input.

    Parameters
    ----------
    delay : float or sequence of float
    k : int
        The number of inputs.

    Returns
    -------
    tuple of float
        ``k`` dead times in s.
    """
    return _first_or_each(delay, k, "delay")


def input_levels(u0, k: int) -> tuple[float, ...]:
    """One rest level per input, by :func:`input_delays`'s rule (a number: the first input's).

    Parameters
    ----------
    u0 : float or sequence of float
    k : int
        The number of inputs.

    Returns
    -------
    tuple of float
        ``k`` levels.
    """
    return _first_or_each(u0, k, "u0")


def _first_or_each(value, k: int, what: str) -> tuple[float, ...]:
    if isinstance(value, (tuple, list)):
        if len(value) != k:
            raise ValueError(f"{what} must have one entry per input ({k}), got {len(value)}")
        return tuple(float(d) for d in value)
    return (float(value),) + (0.0,) * (k - 1)
