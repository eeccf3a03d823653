"""fit.json's estimates and model: one method's estimate (``estimates.<method>``), the
selected model (``model``), and the residual test."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._base import Record, record
from ._sections import Num, Nums

if TYPE_CHECKING:
    from ..fractional import CommensurateTF

__all__ = [
    "EstimateRecord",
    "InputEstimate",
    "ModelInput",
    "ModelRecord",
    "NoiseRecord",
    "ResidualTestRecord",
]

Matrix = tuple[Nums, ...]


@record
class ResidualTestRecord(Record):
    """``estimates.<method>.residual_test``: the whiteness and independence test of the
    residuals (fid.validation.ResidualTest's fields)."""

    lags: int | None = None
    level: Num = None
    n_samples: int | None = None
    auto: Nums = ()
    auto_bound: Num = None
    cross_lags: tuple[int, ...] | None = None
    cross: Nums | None = None
    cross_bound: Num = None
    auto_outside: int | None = None
    cross_outside: int | None = None
    max_allowed_auto: int | None = None
    max_allowed_cross: int | None = None
    white: bool | None = None
    independent: bool | None = None
    auto_peak_bound: Num = None
    cross_peak_bound: Num = None
    start_ratio: Num = None
    start_transient: bool | None = None
    input: str | None = None
    feedback: bool | None = None
    feedback_lag: int | None = None
    feedback_peak: Num = None
    feedback_ratio: Num = None
    noise: str | None = None
    reference: bool | None = None
    passed: bool | None = None
    summary: str | None = None


@record
class NoiseRecord(Record):
    """``estimates.<method>.noise``: the discrete noise model at the samples,
    v = C(q⁻¹)/D(q⁻¹) e (fid.types.NoiseModel): ``ar`` is D = [1, d1 …], ``ma`` C = [1, c1 …],
    ``sigma2`` the innovations' variance, ``model`` its label (``AR(1)``, ``ARMA(2,1)`` …) and
    ``chosen`` how its orders were (``bic``, ``given``)."""

    model: str
    ar: Nums
    ma: Nums
    sigma2: Num
    chosen: str


@record
class InputEstimate(Record):
    """``estimates.<method>.inputs[i]``: input i's numerator, dead time and rest level, each with
    its standard error where it was estimated."""

    num: Nums
    std_num: Nums
    delay: Num = None
    std_delay: Num = None
    u0: Num = None
    std_u0: Num = None


@record
class EstimateRecord(Record):
    """``estimates.<method>``: one method's estimate as fit.json records it.

    The coefficients (``a``, ``b``: the first input's numerator; ``inputs[i].num`` every
    input's), their standard errors and covariances (``cov_ab`` of [a; b], ``cov`` of θ in the
    estimator's parameterisation, rows ``theta_names``; ``covariance`` says what it assumes of
    the noise — ``white``, ``coloured AR(p)``, ``noise model ARMA(p,q)`` — and ``noise`` holds
    the discrete noise model behind it), the fit, and what else was estimated
    (α, x(0), dead time, rest levels) with their standard errors; an rls estimate adds its
    recursion's settings (``forgetting``, ``theta0``, ``p0``, ``v0``). ``models``, ``delays`` and
    ``u0s`` read it as a model (:func:`fid.load_run`).
    """

    a: Nums
    b: Nums
    std_a: Nums | None = None
    std_b: Nums | None = None
    c: Nums | None = None
    std_c: Nums | None = None
    sigma2: Num = None
    cond: Num = None
    theta: Nums = ()
    theta_names: tuple[str, ...] = ()
    cov_ab: Matrix | None = None
    cov: Matrix | None = None
    covariance: str = "white"
    noise: NoiseRecord | None = None
    iterations: int | None = None
    converged: bool = True
    stable: bool = True
    stability_margin: Num = None
    fit_percent: Num = None
    residual_rms: Num = None
    validation_fit_percent: Num = None
    alpha: float
    std_alpha: Num = None
    corr_alpha_a1: Num = None
    x0: Nums | None = None
    std_x0: Nums | None = None
    delay: Num = None
    std_delay: Num = None
    corr_delay_a1: Num = None
    y0: Num = None
    std_y0: Num = None
    u0: Num = None
    std_u0: Num = None
    residual_test: ResidualTestRecord | None = None
    notes: tuple[str, ...] = ()
    inputs: tuple[InputEstimate, ...] = ()
    forgetting: Num = None
    theta0: Num = None
    p0: Num = None
    v0: Num = None

    @property
    def recursive(self) -> bool:
        """Whether the estimate is a recursion's (rls: it records ``forgetting``)."""
        return "forgetting" not in self.absent

    @property
    def usable(self) -> bool:
        """Whether every coefficient is finite (fid writes null for one it could not compute)."""
        nums = [self.a, self.b, *(i.num for i in self.inputs[1:])]
        return all(v is not None for c in nums for v in c)

    @property
    def models(self) -> tuple[CommensurateTF, ...]:
        """N_i(s^α)/D(s^α) of every input (the common denominator 1 + a1 s^{(n−1)α} …).

        Raises
        ------
        ValueError
            A coefficient is null (:attr:`usable` is False).
        """
        from ..fractional import CommensurateTF

        if not self.usable:
            raise ValueError("its coefficients are not all finite (null in fit.json)")
        den = [1.0, *self.a]
        nums = [self.b, *(i.num for i in self.inputs[1:])]
        return tuple(CommensurateTF(list(b), den, self.alpha) for b in nums)

    @property
    def model(self) -> CommensurateTF:
        """N(s^α)/D(s^α) of the first input."""
        return self.models[0]

    @property
    def delays(self) -> tuple[float, ...]:
        """Every input's dead time τ_i, s (0 where fit.json has none)."""
        first = self.delay or 0.0
        return (first, *((i.delay or 0.0) for i in self.inputs[1:]))[: max(1, len(self.inputs))]

    @property
    def u0s(self) -> tuple[float, ...]:
        """Every input's rest level (y = y0 + Σ G_i(p)[u_i − u0_i]; 0 where fit.json has none)."""
        first = self.u0 or 0.0
        return (first, *((i.u0 or 0.0) for i in self.inputs[1:]))[: max(1, len(self.inputs))]

    def matrix(self, which: str = "cov") -> np.ndarray | None:
        """``cov`` or ``cov_ab`` as a square float array (null entries NaN), None when absent."""
        v = getattr(self, which)
        if v is None:
            return None
        a = np.array([[np.nan if x is None else x for x in row] for row in v], dtype=float)
        return a if a.ndim == 2 and a.shape[0] == a.shape[1] else None


@record
class ModelInput(Record):
    """``model.inputs[i]``: input i of the selected model (y = y0 + Σ G_i(p)[u_i − u0_i])."""

    name: str
    num: Nums
    direct: Num = None
    delay: Num = None
    u0: Num = None
    intersample: str


@record
class ModelRecord(Record):
    """``model``: the selected model, N(s^α)/D(s^α) of the first input, x(0), y0, and every
    input's numerator, feedthrough, dead time, rest level and inter-sample behaviour."""

    alpha: float
    num: Nums
    den: Nums
    x0: Nums | None = None
    y0: Num = None
    inputs: tuple[ModelInput, ...] = ()
