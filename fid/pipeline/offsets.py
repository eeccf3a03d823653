"""The operating point: the rest levels u0, y0 of a log (``--u0``, ``--y0``).

The model is y = y0 + G(p)[u − u0] (+ the free response of x(0)): the plant rests at (u0, y0)
before t0 and fid fits the deviations. With fid's convention that signals are zero before t0,
u − u0 held from t0 is a step when the log starts away from u0 — which is why a step test (u
constant over the log, u0 the level before the switch) excites every mode. Each level is

- a value (default 0: the log is its own deviation, today's behaviour);
- ``first``: u0 = u's first sample, y0 = the mean of y over the samples before u first
  changes (the first sample alone when u changes at once or never): a stationary start;
- ``estimate``: a parameter of the methods whose row has ``estimates_offsets`` (ls, srivc,
  oe), with its standard error.

A known level is subtracted before the grid is made, so every estimator sees deviations; an
estimated one stays in the data and is a parameter.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import IdentifiabilityError
from ..types import Signals

if TYPE_CHECKING:
    from ..spec import PipelineSpec
    from ..types import Estimate

__all__ = ["OperatingPoint", "first_levels", "operating_point"]


@dataclass(frozen=True)
class OperatingPoint:
    """The rest levels a run fits deviations from.

    Attributes
    ----------
    u0_mode, y0_mode : str
        ``value``, ``first`` or ``estimate``.
    u0, y0 : float
        The known levels subtracted from the data (0 for an estimated one).
    n_first : int or None
        Samples averaged for a ``first`` y0.
    """

    u0_mode: str
    y0_mode: str
    u0: float
    y0: float
    n_first: int | None = None

    @property
    def fit_u0(self) -> bool:
        """u0 is a parameter."""
        return self.u0_mode == "estimate"

    @property
    def fit_y0(self) -> bool:
        """y0 is a parameter."""
        return self.y0_mode == "estimate"

    @property
    def at_zero(self) -> bool:
        """Known levels 0 and nothing estimated: the data are used as they are."""
        return not (self.fit_u0 or self.fit_y0) and self.u0 == 0 and self.y0 == 0

    def deviations(self, signals: Signals) -> Signals:
        """``signals`` with the known levels subtracted (the same object when both are 0)."""
        if self.u0 == 0 and self.y0 == 0:
            return signals
        y = None if signals.y is None else np.asarray(signals.y) - self.y0
        return replace(signals, u=np.asarray(signals.u) - self.u0, y=y)

    def levels(self, est: Estimate) -> tuple[float, float]:
        """(u0, y0) of ``est``: its estimates where it has them, else the known levels."""
        u0 = est.u0 if est.u0 is not None else self.u0
        y0 = est.y0 if est.y0 is not None else self.y0
        return float(u0), float(y0)

    def complete(self, est: Estimate) -> Estimate:
        """``est`` with the known levels filled in where it did not estimate them."""
        u0, y0 = self.levels(est)
        return replace(est, u0=u0, y0=y0)

    def to_dict(self) -> dict:
        """fit.json ``operating_point``: how each level was chosen and its known value."""
        out = {}
        for name in ("u0", "y0"):
            mode = getattr(self, f"{name}_mode")
            out[name] = {
                "mode": mode,
                "value": None if mode == "estimate" else float(getattr(self, name)),
            }
        out["y0"]["n_first"] = self.n_first
        return out


def first_levels(u, y) -> tuple[float, float | None, int]:
    """u0 = u's first sample; y0 = the mean of y before u first changes; that sample count.

    Parameters
    ----------
    u : array_like, shape (N,)
    y : array_like, shape (N,) or None

    Returns
    -------
    u0 : float
    y0 : float or None
        None when there is no y.
    k : int
        The samples averaged (1 when u changes at once or never).
    """
    u = np.asarray(u, dtype=float)
    moved = np.flatnonzero(u != u[0])
    k = int(moved[0]) if moved.size else 1
    y0 = None if y is None else float(np.mean(np.asarray(y, dtype=float)[:k]))
    return float(u[0]), y0, k


def operating_point(signals: Signals, spec: PipelineSpec) -> OperatingPoint:
    """The :class:`OperatingPoint` of ``spec.u0``, ``spec.y0`` on this log.

    Parameters
    ----------
    signals : Signals
        The log (with y).
    spec : PipelineSpec
        ``u0``, ``y0``: a value, ``first`` or ``estimate``.

    Returns
    -------
    OperatingPoint

    Raises
    ------
    IdentifiabilityError
        u is constant at its rest level (no excitation), or constant while u0 is to be
        estimated (a step test determines only (U − u0)·b, not u0 and the gain apart).
    """
    u = np.asarray(signals.u, dtype=float)
    u_first, y_first, k = first_levels(u, signals.y)
    modes, values = {}, {}
    for name, first in (("u0", u_first), ("y0", y_first)):
        v = getattr(spec, name)
        if isinstance(v, str):
            modes[name] = v
            values[name] = (first or 0.0) if v == "first" else 0.0
        else:
            modes[name], values[name] = "value", float(v)
    op = OperatingPoint(
        modes["u0"],
        modes["y0"],
        values["u0"],
        values["y0"],
        k if modes["y0"] == "first" else None,
    )
    name = str(signals.names.get("u"))
    if np.ptp(u) == 0:
        if op.fit_u0:
            raise IdentifiabilityError(
                f"input {name!r} is constant (a step test): it determines only (U − u0)·b, not "
                "u0 and the gain apart; give --u0 VALUE, the input's level before t0"
            )
        if u[0] == op.u0:
            raise IdentifiabilityError(
                f"input {name!r} is constant at its rest level u0 = {op.u0:g}: it does not "
                "excite the model (a step test needs --u0, the input's level before t0)"
            )
    return op
