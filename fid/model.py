"""A fitted run as a Python object (:func:`fid.load_run`): the model and what to do with it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .errors import SpecError

if TYPE_CHECKING:
    from .fractional import CommensurateTF
    from .frequency import ModelResponse
    from .rational import RationalModel
    from .record import EstimateRecord, FitRecord, MetricsRecord

__all__ = ["FittedRun"]

# the band of a rational model when neither the call nor the run gives one (rad/s)
DEFAULT_BAND = (1e-2, 1e2)


@dataclass(frozen=True, kw_only=True)
class FittedRun:
    """A run directory read back: its record, and the selected model and every estimate as
    models to simulate, evaluate and approximate.

    Attributes
    ----------
    path : str
        The run directory.
    record : FitRecord
        The whole fit.json (:class:`fid.record.FitRecord`).
    estimates : dict of str to EstimateRecord
        Every method's estimate that can serve as a model (``.models``, ``.delays``, ``.u0s``,
        ``.y0``, ``.cov``, ``.theta_names``): the record's, by method.
    band : tuple of float or None
        The excited band of the fitted log (rad/s), when recorded.
    unusable : dict of str to str
        Estimates of fit.json that cannot serve as a model, and why (a coefficient fid could
        not compute is null there).
    """

    path: str
    record: FitRecord = field(repr=False)
    estimates: dict[str, EstimateRecord]
    band: tuple[float, float] | None = None
    unusable: dict[str, str] = field(default_factory=dict)

    @property
    def selected(self) -> str | None:
        """The selected method (None when no estimate was stable)."""
        return self.record.selected

    @property
    def metrics(self) -> MetricsRecord | None:
        """fit.json's ``metrics`` (fit %, residual RMS, validation fit %, residual test)."""
        return self.record.metrics

    @property
    def intersample(self) -> str:
        """How u moved between samples in the fitted log (``zoh`` or ``foh``; one per input as
        ``foh,zoh``)."""
        return self.record.intersample.u

    def estimate(self, method: str | None = None) -> EstimateRecord:
        """The estimate of ``method`` [default: the selected one].

        Raises
        ------
        SpecError
            ``method`` is not in the run, or the run selected no model.
        """
        if method is None:
            if self.selected is None:
                raise SpecError(f"run {self.path!r} selected no model (none was stable)")
            method = self.selected
        if method in self.unusable:
            from .errors import DataError

            why = self.unusable[method]
            raise DataError(f"the {method} estimate of run {self.path!r} cannot be used: {why}")
        if method not in self.estimates:
            raise SpecError(
                f"--method must be one of the run's estimates "
                f"({', '.join(self.estimates) or 'none'}), got {method!r}"
            )
        return self.estimates[method]

    @property
    def model(self) -> CommensurateTF:
        """The selected model."""
        return self.estimate().model

    def simulate(
        self, u, dt: float, *, intersample: str | None = None, method: str | None = None, x0=None
    ) -> np.ndarray:
        """The model's output for input samples ``u`` on t_k = k·dt (exact, from rest).

        Parameters
        ----------
        u : array_like, shape (N,) or (N, k)
            The input, or one column per input of a several-input model.
        dt : float
            s.
        intersample : {"zoh", "foh"}, optional
            [default: the fitted log's]; one per input as ``"foh,zoh"``.
        method : str, optional
            [default: the selected one].
        x0 : array_like, optional
            Initial pseudo-state [default: at rest].

        Returns
        -------
        ndarray, shape (N,)
        """
        from .fractional import simulate
        from .inputs import per_input

        est = self.estimate(method)
        models = est.models
        u = np.asarray(u, dtype=float)
        us = [u] if u.ndim == 1 else [u[:, i] for i in range(u.shape[1])]
        if len(us) != len(models):
            raise SpecError(
                f"u must have one column per input of the model ({len(models)}), got {len(us)}"
            )
        hows = per_input(intersample or self.intersample, len(models))
        taus = est.delays
        y = simulate(models[0], us[0], dt, x0=x0, intersample=hows[0], delay=taus[0]).y
        for G, ui, how, tau in zip(models[1:], us[1:], hows[1:], taus[1:], strict=True):
            y = y + simulate(G, ui, dt, intersample=how, delay=tau).y
        return y

    def frequency_response(
        self, omega, *, method: str | None = None, input: int = 0
    ) -> ModelResponse:
        """G(jω)e^{−jωτ} with its delta-method 95 % band (:func:`fid.frequency.model_response`);
        ``input`` i of a several-input model: N_i/D e^{−jωτ_i}
        (:func:`fid.frequency.input_response`)."""
        from .frequency import input_response

        return input_response(self.estimate(method), omega, input)

    def _single_input(self, method: str | None, what: str) -> None:
        """Refuse ``what`` (a rational approximation) for a several-input model."""
        k = len(self.estimate(method).models)
        if k > 1:
            raise SpecError(
                f"{what} approximates one transfer function; this run's model has {k} inputs "
                "(one numerator each over a common denominator): give input=i for N_i/D, use "
                "fid.load_run(...).to_control() for a 1×k python-control system, or "
                ".estimate().models"
            )

    def rational(
        self,
        band: tuple[float, float] | None = None,
        order: int = 6,
        *,
        method: str | None = None,
        margin: float = 100.0,
        input: int | None = None,
    ) -> RationalModel:
        """An integer-order approximation over ``band`` with its stated error
        (:func:`fid.rational.rational_approximation`).

        Parameters
        ----------
        band : tuple of float, optional
            (ω_lo, ω_hi) in rad/s [default: the run's grid, a decade beyond its excited band,
            else 1e-2…1e2].
        order : int
            Oustaloup's N [default: 6]: the model has degree n(2N + 1).
        method : str, optional
            [default: the selected one].
        margin : float
            s^α is approximated over [ω_lo/margin, ω_hi·margin] [default: 100].
        input : int, optional
            Input i's N_i/D (0-based) of a several-input model; without it a several-input
            model is refused (one transfer function would not describe it).
        """
        if input is None:
            self._single_input(method, "the rational approximation (fid export)")
            G = self.estimate(method).model
        else:
            models = self.estimate(method).models
            if not 0 <= int(input) < len(models):
                raise SpecError(f"input must be 0 … {len(models) - 1}, got {input}")
            G = models[int(input)]
        return _approximation(G, band or self.default_band(), order, margin)

    def to_control(
        self,
        band: tuple[float, float] | None = None,
        order: int = 6,
        *,
        method: str | None = None,
        margin: float = 100.0,
        form: str = "tf",
    ):
        """The rational approximation for python-control (``fid[control]``).

        Its error over the band is :meth:`rational`'s ``max_magnitude_error_db`` and
        ``max_phase_error_deg``. ``form="tf"`` gives a ``control.TransferFunction``,
        ``form="ss"`` a cascade ``control.StateSpace`` of the same model, well conditioned for
        time responses (see :meth:`fid.rational.RationalModel.to_control`).

        A several-input model gives a 1 × k system (one column per input): ``tf`` combines
        each input's approximation of N_i/D; ``ss`` stacks their realisations (block-diagonal
        A and B, C and D side by side: each input keeps its own copy of D's states, so the
        realisation is not minimal).
        """
        est = self.estimate(method)
        if len(est.models) == 1:
            return self.rational(band, order, method=method, margin=margin).to_control(form)

        parts = [
            _approximation(G, band or self.default_band(), order, margin).to_control(form)
            for G in est.models
        ]
        import control

        if form == "tf":
            return control.combine_tf([parts])
        from scipy.linalg import block_diag

        return control.ss(
            block_diag(*(p.A for p in parts)),
            block_diag(*(p.B for p in parts)),
            np.hstack([p.C for p in parts]),
            np.hstack([p.D for p in parts]),
        )

    def default_band(self) -> tuple[float, float]:
        """The run's frequency grid's span, else 1e-2…1e2 rad/s."""
        fr = self.record.frequency_response
        w = fr.omega if fr is not None else ()
        if w and w[0] is not None and w[-1] is not None:
            return float(w[0]), float(w[-1])
        return DEFAULT_BAND


def _approximation(G, band, order, margin) -> RationalModel:
    """The rational approximation, its floating-point warnings silenced: an overflow is
    what :func:`_finite` reports, as one error."""
    from .rational import rational_approximation

    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return _finite(rational_approximation(G, band, order, margin=margin))


def _finite(r: RationalModel) -> RationalModel:
    """``r`` when its zeros, poles, gain and stated error are finite, else SpecError: a
    rational model that overflowed is never handed on (to python-control, to fid export)."""
    parts = [r.zeros, r.poles, [r.gain, r.max_magnitude_error_db, r.max_phase_error_deg]]
    if all(np.all(np.isfinite(np.asarray(v))) for v in parts):
        return r
    raise SpecError(
        f"the rational approximation of order {r.order} over {r.band[0]:g}…{r.band[1]:g} rad/s "
        "is not finite in double precision: choose a smaller --order or a narrower --band"
    )
