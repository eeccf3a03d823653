"""The operating point: the rest levels u0, y0 of a log (``--u0``, ``--y0``).

The model is y = y0 + G(p)[u − u0] (+ the free response of x(0)): the plant rests at (u0, y0)
before t0 and fid fits the deviations. With fid's convention that signals are zero before t0,
u − u0 held from t0 is a step when the log starts away from u0 — which is why a step test (u
constant over the log, u0 the level before the switch) excites every mode. Each level is

- ``auto`` (the default): decided from the log (:mod:`fid.pipeline.rest`). A log that starts
  at rest (a steady window before the inputs first change) rests at the inputs' first values
  and the mean of y there; one that starts near zero keeps fid's convention, 0; one that
  starts away from rest has its levels estimated (with several inputs the searches read u0
  as the inputs' means, y0 estimated, and the x(0) decision of
  :mod:`fid.pipeline.initial_state` also tries the inputs' levels estimated, where the chosen
  structure tells them apart). An input that never changes cannot show its level before t0:
  0 is assumed, and said.
- a value (0: the log is its own deviation);
- ``first``: u0 = u's first sample, y0 = the mean of y over the samples before u first
  changes (the first sample alone when u changes at once or never): a stationary start, with
  a warning when y moves there;
- ``estimate``: a parameter of the methods whose row has ``estimates_offsets`` (ls, srivc,
  oe), with its standard error; per input with several (``--u0 estimate,0``, or ``estimate``
  for all), where the data determine them apart (:mod:`fid.estimate._levels`).

A known level is subtracted before the grid is made, so every estimator sees deviations; an
estimated one stays in the data and is a parameter.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import IdentifiabilityError
from ..types import Signals
from .rest import StartEvidence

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
        ``value``, ``first`` or ``estimate`` (what ``auto`` became).
    u0, y0 : float
        The known levels subtracted from the data (0 for an estimated one).
    n_first : int or None
        Samples averaged for a ``first`` y0.
    u0_others : tuple of float
        The known levels of the second, third … inputs (several inputs; subtracted too).
    auto : tuple of (str, str)
        For each level given as ``auto``, its name and what it was decided to be: ``rest``,
        ``zero``, ``estimate``, ``assumed`` (an input that never changes) or ``mean`` (u0 the
        input's mean over the estimation part: the operating point the data centre on, y0
        estimated and x(0), when it is, taking up the start).
    start : StartEvidence or None
        How the log starts (:mod:`fid.pipeline.rest`).
    warnings : tuple of str
        What the choice warns about (a ``first`` level taken while y moves, a level assumed).
    u0_estimable : bool
        The estimators can fit u0 on this log (one input, x(0) not forced on).
    u_means : tuple of float
        Every input's mean over the estimation part (the ``mean`` reading of u0).
    step_at_t0 : bool
        No input changes over the log and the first input's level before t0 (u0, given or
        assumed) is not its value: the log is a step at t0, read as a response from rest
        (x(0) = 0 under ``--ic auto``; y0, when auto, estimated with it).
    u0_fit : tuple of bool
        Which inputs' levels are parameters, one flag per input (empty: the first's alone,
        by ``u0_mode``).
    """

    u0_mode: str
    y0_mode: str
    u0: float
    y0: float
    n_first: int | None = None
    u0_others: tuple[float, ...] = ()
    auto: tuple[tuple[str, str], ...] = ()
    start: StartEvidence | None = None
    warnings: tuple[str, ...] = ()
    u0_estimable: bool = True
    u_means: tuple[float, ...] = ()
    step_at_t0: bool = False
    u0_fit: tuple[bool, ...] = ()

    @property
    def fit_u0(self) -> bool:
        """An input's rest level is a parameter (the first's, or with several any)."""
        return self.u0_mode == "estimate" or any(self.u0_fit)

    @property
    def u0_flags(self) -> bool | tuple[bool, ...]:
        """What the estimators' ``u0`` takes: True/False for the first input's level alone,
        else one flag per input."""
        if any(self.u0_fit[1:]):
            return tuple(self.u0_fit)
        return self.u0_mode == "estimate"

    @property
    def fit_y0(self) -> bool:
        """y0 is a parameter."""
        return self.y0_mode == "estimate"

    @property
    def at_zero(self) -> bool:
        """Known levels 0 and nothing estimated: the data are used as they are."""
        return not (self.fit_u0 or self.fit_y0) and self.u0 == 0 and self.y0 == 0

    @property
    def at_rest(self) -> bool:
        """The log starts at rest (its x(0) is zero): a steady window before the inputs
        change, or a step at t0 (:attr:`step_at_t0`), whose level before t0 was the rest."""
        return self.step_at_t0 or (self.start is not None and self.start.at_rest)

    def rest_note(self) -> str:
        """Why the log counts as starting at rest, for the x(0) decision's note."""
        assert self.start is not None
        if self.step_at_t0 and not self.start.at_rest:
            return (
                f"the input(s) never change over its {self.start.n_samples} samples and u0 = "
                f"{self.u0:g} before t0: a step at t0, its response from rest"
            )
        return self.start.describe()

    def auto_choice(self, name: str) -> str | None:
        """What ``auto`` became for level ``name`` (None: it was given)."""
        return dict(self.auto).get(name)

    @property
    def u0_open(self) -> bool:
        """u0 was ``auto`` and the log does not decide it (not at rest, u not constant): the
        x(0) decision compares 0 with estimating it."""
        return self.auto_choice("u0") in ("zero", "estimate", "mean")

    @property
    def y0_open(self) -> bool:
        """y0 was ``auto`` and the log does not start at rest: 0 and estimated are compared."""
        return self.auto_choice("y0") in ("zero", "estimate")

    def with_levels(self, u0: str, y0: str) -> OperatingPoint:
        """This point with open levels set: each ``zero`` (0, known), ``estimate`` or, for
        u0, ``mean`` (the input's mean over the estimation part, known); a u0 given for an
        input stays as given."""
        auto = dict(self.auto)
        values = [self.u0, *self.u0_others]
        u0_mode = self.u0_mode
        fit = list(self.u0_fit or [self.u0_mode == "estimate"] + [False] * len(self.u0_others))
        if self.u0_open:
            for i in range(len(values)):
                key = "u0" if i == 0 else f"u0_u{i + 1}"
                if auto.get(key) in ("zero", "estimate", "mean"):
                    auto[key] = u0
                    values[i] = self.u_means[i] if u0 == "mean" and self.u_means else 0.0
                    fit[i] = u0 == "estimate"
            u0_mode = "estimate" if u0 == "estimate" else "value"
        y0_mode = self.y0_mode
        if self.y0_open:
            auto["y0"] = y0
            y0_mode = "estimate" if y0 == "estimate" else "value"
        return replace(
            self,
            u0_mode=u0_mode,
            u0=float(values[0]),
            u0_others=tuple(float(v) for v in values[1:]),
            y0_mode=y0_mode,
            auto=tuple(auto.items()),
            u0_fit=tuple(fit) if len(fit) > 1 else (),
        )

    def deviations(self, signals: Signals) -> Signals:
        """``signals`` with the known levels subtracted (the same object when all are 0)."""
        levels = (self.u0, *self.u0_others)
        levels = levels + (0.0,) * (signals.n_inputs - len(levels))
        if self.y0 == 0 and not any(levels):
            return signals
        y = None if signals.y is None else np.asarray(signals.y) - self.y0
        ins = tuple(np.asarray(u) - v for u, v in zip(signals.inputs, levels, strict=True))
        return replace(signals, inputs=ins, y=y)

    def levels(self, est: Estimate) -> tuple[float, float]:
        """(u0, y0) of ``est``: its estimates where it has them, else the known levels."""
        u0 = est.u0 if est.u0 is not None else self.u0
        y0 = est.y0 if est.y0 is not None else self.y0
        return float(u0), float(y0)

    def grid_levels(self, est: Estimate) -> tuple[float, ...]:
        """Every input's rest level left in the grids, which hold u less the known levels:
        the estimate's level less the known one for the first input, its estimate for each
        other input whose level it estimated, 0 for the rest."""
        u0, _ = self.levels(est)
        others = est.estimated_u0s[1:]
        return (u0 - self.u0, *(0.0 if v is None else v for v in others))

    def complete(self, est: Estimate) -> Estimate:
        """``est`` with the known levels filled in where it did not estimate them (every
        input's in ``input_levels`` with several inputs)."""
        u0, y0 = self.levels(est)
        if not self.u0_others and est.n_inputs == 1:
            return replace(est, u0=u0, y0=y0)
        known = (self.u0, *self.u0_others)
        known = known + (0.0,) * (est.n_inputs - len(known))
        levels = tuple(  # the estimate's own where θ has them
            float(k) if v is None else v for v, k in zip(est.estimated_u0s, known, strict=True)
        )
        return replace(est, u0=levels[0], y0=y0, input_levels=levels)

    def to_dict(self) -> dict:
        """fit.json ``operating_point``: how each level was chosen and its known value."""
        out: dict[str, Any] = {}
        for name in ("u0", "y0"):
            mode = getattr(self, f"{name}_mode")
            out[name] = {
                "mode": mode,
                "value": None if mode == "estimate" else float(getattr(self, name)),
            }
        out["y0"]["n_first"] = self.n_first
        auto = dict(self.auto)
        for name in ("u0", "y0"):
            if name in auto:
                out[name]["auto"] = auto[name]
        if self.u0_others:  # several inputs: every input's known level (and its auto reading)
            values = [float(self.u0), *map(float, self.u0_others)]
            fit = self.u0_fit or (self.fit_u0,) + (False,) * len(self.u0_others)
            out["u0_inputs"] = [
                {
                    "mode": "estimate" if f else "value",
                    "value": None if f else v,  # an estimate's own: estimates.*.inputs[i].u0
                    "auto": auto.get("u0" if i == 0 else f"u0_u{i + 1}"),
                }
                for i, (v, f) in enumerate(zip(values, fit, strict=True))
            ]
        if self.start is not None:
            out["start"] = {**self.start.to_dict(), "step_at_t0": self.step_at_t0}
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


def operating_point(
    signals: Signals, spec: PipelineSpec, n_estimation: int | None = None
) -> OperatingPoint:
    """The :class:`OperatingPoint` of ``spec.u0``, ``spec.y0`` on this log.

    Parameters
    ----------
    signals : Signals
        The log (with y).
    spec : PipelineSpec
        ``u0``, ``y0``: ``auto``, a value, ``first`` or ``estimate`` (``u0`` one per input
        too).
    n_estimation : int, optional
        The samples of the estimation part (the inputs' means are taken there) [default:
        all].

    Returns
    -------
    OperatingPoint

    Raises
    ------
    IdentifiabilityError
        u is constant at its rest level (no excitation), or constant while u0 is to be
        estimated (a step test determines only (U − u0)·b, not u0 and the gain apart).
    SpecError
        ``u0`` lists a number of levels other than the log's inputs.
    """
    from ..errors import SpecError
    from .rest import initial_window

    u = np.asarray(signals.u, dtype=float)
    ev = initial_window(signals.t, signals.inputs, signals.y)
    k_est = signals.n_samples if n_estimation is None else int(n_estimation)
    means = tuple(float(np.mean(np.asarray(ui, dtype=float)[:k_est])) for ui in signals.inputs)
    u_first, y_first, k = first_levels(u, signals.y)
    u_specs = spec.u0 if isinstance(spec.u0, tuple) else (spec.u0,) * signals.n_inputs
    if len(u_specs) != signals.n_inputs:
        raise SpecError(
            f"u0 lists {len(u_specs)} levels but the log has {signals.n_inputs} input(s): give "
            "one level, or one per input (--u0 0,auto)"
        )
    # u0 is estimated with one input and x(0) not forced on only
    estimable = signals.n_inputs == 1 and spec.ic != "on"
    auto: list[tuple[str, str]] = []
    notes: list[str] = []
    u_modes, u_values = _input_levels(signals, u_specs, ev, means, estimable, auto, notes)
    # a step at t0 (no input changes, its level before t0 another): the response from rest
    step_at_t0 = bool(ev.inputs_constant and u_modes[0] == "value" and u_values[0] != ev.u_first[0])
    y_mode, y_value = _output_level(spec.y0, ev, y_first, k, auto, notes)
    op = OperatingPoint(
        u_modes[0],
        y_mode,
        u_values[0],
        y_value,
        k if y_mode == "first" else None,
        tuple(u_values[1:]),
        tuple(auto),
        ev,
        tuple(notes),
        estimable,
        means,
        step_at_t0,
        tuple(v == "estimate" for v in u_modes) if signals.n_inputs > 1 else (),
    )
    name = str(signals.names.get("u"))
    if np.ptp(u) == 0:
        if op.u0_mode == "estimate":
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


def _input_levels(signals, u_specs, ev, means, estimable, auto, notes):
    """Every input's mode and known level from its ``--u0`` (``auto`` read off the log's
    start, appending what it became to ``auto`` and what it warns about to ``notes``)."""
    u_modes, u_values = [], []
    for i, (v, ui) in enumerate(zip(u_specs, signals.inputs, strict=True)):
        name = "u0" if i == 0 else f"u0 of input {i + 1}"
        if v == "auto":
            # u0 is estimated with one input and x(0) not forced on only
            v, chosen = _auto_u0(ev, i, np.asarray(ui, dtype=float), means[i],
                                 estimable=estimable)  # fmt: skip
            auto.append((name if i == 0 else f"u0_u{i + 1}", chosen))
            if chosen == "assumed" and ev.u_first[i] != 0:
                notes.append(
                    f"{name}: the input is {ev.u_first[i]:g} throughout the log, so its level "
                    "before t0 cannot be told from the data; 0 is assumed (the input switched "
                    "on at t0) — give --u0 if it was not"
                )
        if isinstance(v, str):
            u_modes.append(v)
            u_values.append(float(ev.u_first[i]) if v == "first" else 0.0)
        else:
            u_modes.append("value")
            u_values.append(float(v))
    return u_modes, u_values


def _output_level(yv, ev, y_first, k, auto, notes) -> tuple[str, float]:
    """y0's mode and known level from ``--y0`` (``auto`` read off the log's start; what it
    became appended to ``auto``, a ``first`` taken while y moves warned in ``notes``)."""
    if yv == "auto":
        # from a step at t0, y0 is not a window's mean (y moves from t0 on): estimated, with
        # x(0) = 0 it is determined apart from the gain (the step response is 0 at t0)
        yv = "value" if ev.at_rest or ev.near_zero else "estimate"
        auto.append(("y0", "rest" if ev.at_rest else "zero" if ev.near_zero else "estimate"))
        return ("value" if yv == "value" else "estimate"), (ev.y_level if ev.at_rest else 0.0)
    if isinstance(yv, str):
        if yv == "first" and k >= 2 and not ev.steady:
            notes.append(
                f"y0 first: the mean of y over the first {k} samples, but y moves there "
                f"({ev.describe()}): it is not a rest level; --y0 auto or estimate fits it"
            )
        return yv, ((y_first or 0.0) if yv == "first" else 0.0)
    return "value", float(yv)


def _auto_u0(
    ev: StartEvidence, i: int, u: np.ndarray, mean: float, *, estimable: bool
) -> tuple[float | str, str]:
    """What ``--u0 auto`` first reads for input ``i``: its level and how it was decided
    (``estimable``: the estimators can fit u0 here; else the input's ``mean`` stands in)."""
    if ev.at_rest:
        return ev.u_first[i], "rest"
    if np.ptp(u) == 0:
        return 0.0, "assumed"
    if ev.near_zero:
        return 0.0, "zero"
    if not estimable:
        return mean, "mean"
    return "estimate", "estimate"
