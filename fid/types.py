"""Typed results that flow between fid's stages.

Array convention (written once, here): time-first. A signal is shape (N,), a set of k signals
sampled together is (N, k); t is in seconds from the first sample; every array held by these
types is read-only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Source", "Signals", "readonly"]


def readonly(a) -> np.ndarray:
    """A read-only float64 copy of ``a`` (a copy, so the caller's array is never aliased)."""
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Source:
    """Where signals came from: file path, its SHA-256, the format and what was selected."""

    path: str
    sha256: str
    format: str
    selection: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Signals:
    """Sampled input/output data.

    Attributes
    ----------
    t : (N,) seconds from the first sample, strictly increasing
    u, y : (N,) input and output
    names : {"t": …, "u": …, "y": …} the column (or topic:field) each came from
    source : Source
    dt : the sample interval when sampling is uniform (relative spread < 1e-6), else None
    t0 : absolute time of the first sample in the source's unit (s), 0 when unknown
    notes : what loading did (rows dropped, alignment), for the run record
    """

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray | None
    names: dict
    source: Source
    dt: float | None
    t0: float = 0.0
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("t", "u", "y"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, readonly(v))

    @property
    def n_samples(self) -> int:
        return int(self.t.size)


@dataclass(frozen=True)
class ModelStructure:
    """Commensurate order α and degrees: n denominator coefficients, m numerator (eq. (1))."""

    alpha: float
    n: int
    m: int

    def __post_init__(self) -> None:
        from .errors import SpecError
        from .fractional import check_alpha

        object.__setattr__(self, "alpha", check_alpha(self.alpha))
        for name in ("n", "m"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise SpecError(f"{name} must be a positive integer, got {v}")
            object.__setattr__(self, name, int(v))
        if self.m > self.n:
            raise SpecError(
                f"m must be ≤ n (numerator degree m-1 below n), got m={self.m} > n={self.n}"
            )

    @property
    def n_params(self) -> int:
        return self.n + self.m

    def param_names(self, noise: bool = False) -> list[str]:
        names = [f"a{i}" for i in range(1, self.n + 1)] + [f"b{j}" for j in range(1, self.m + 1)]
        if noise:
            names += [f"c{i}" for i in range(1, self.n + 1)]
        return names


@dataclass(frozen=True)
class FilterSpec:
    """A prefilter: method 1 ``svf`` (F(p^α), monic, degree n) or method 2 ``gpmf``
    (1/H = (p^α + ω)^{-κ}).

    ``coefficients`` are f1…fn of F = p^{nα} + f1 p^{(n-1)α} + … + fn; ``omega`` alone means a
    single root of multiplicity n (svf) or κ (gpmf).
    """

    kind: str
    coefficients: tuple[float, ...] | None = None
    omega: float | None = None
    kappa: int | None = None

    def denominator(self, n: int) -> np.ndarray:
        """Coefficients of F (degree n) or H (degree κ), monic, highest power first."""
        if self.coefficients is not None:
            return np.concatenate([[1.0], np.asarray(self.coefficients, dtype=float)])
        order = n if self.kind == "svf" else int(self.kappa)
        return np.real(np.poly(np.full(order, -float(self.omega))))

    def roots(self, n: int) -> list[tuple[complex, int]] | None:
        """Exact roots with multiplicity when the filter is given by ω (else None: use np.roots)."""
        if self.coefficients is not None:
            return None
        order = n if self.kind == "svf" else int(self.kappa)
        return [(complex(-float(self.omega)), order)]

    def describe(self) -> str:
        if self.kind == "svf":
            if self.coefficients is not None:
                return "svf:" + ",".join(f"{c:g}" for c in self.coefficients)
            return f"svf:omega={self.omega:g}"
        return f"gpmf:omega={self.omega:g},kappa={self.kappa}"

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "spec": self.describe(),
            "coefficients": None if self.coefficients is None else list(self.coefficients),
            "omega": self.omega,
            "kappa": self.kappa,
        }


@dataclass(frozen=True)
class Grid:
    """u and y on the uniform grid the exact filters run on, and where the samples sit on it.

    For a uniformly sampled log the grid is the samples (``rows`` None). For a non-uniform one
    it is a finer grid of step ``dt`` onto which each sample time is rounded (at most
    ``max_shift`` s): u held (or linear) and y linear between the original samples, exactly;
    ``rows`` are the grid indices of the samples, the only places regressions and fits are
    formed.
    """

    dt: float
    u: np.ndarray
    y: np.ndarray
    intersample: str
    rows: np.ndarray | None = None
    max_shift: float = 0.0

    def __post_init__(self) -> None:
        for name in ("u", "y"):
            object.__setattr__(self, name, readonly(getattr(self, name)))
        if self.rows is not None:
            r = np.array(self.rows, dtype=np.int64)
            r.setflags(write=False)
            object.__setattr__(self, "rows", r)

    @property
    def n_grid(self) -> int:
        return int(self.u.size)

    @property
    def n_samples(self) -> int:
        return self.n_grid if self.rows is None else int(self.rows.size)

    def at_samples(self, x: np.ndarray) -> np.ndarray:
        """Rows of a grid array (N_grid, …) at the original samples."""
        return x if self.rows is None else x[self.rows]

    @property
    def y_samples(self) -> np.ndarray:
        return self.at_samples(self.y)

    def head(self, n_samples: int) -> Grid:
        """The grid up to and including the sample ``n_samples - 1`` (an estimation part)."""
        if self.rows is None:
            k = int(n_samples)
            return Grid(self.dt, self.u[:k], self.y[:k], self.intersample, None, 0.0)
        end = int(self.rows[n_samples - 1]) + 1
        return Grid(
            self.dt,
            self.u[:end],
            self.y[:end],
            self.intersample,
            self.rows[:n_samples],
            self.max_shift,
        )


@dataclass(frozen=True)
class Filtered:
    """Prefiltered regression data, eq. (16) (svf) or (19) (gpmf), on a uniform grid.

    Attributes
    ----------
    spec, structure, dt, intersample (of u; y is linear)
    target : (N,) y for svf, ȳ = p^{nα}y/H for gpmf
    y_cols : (N, n) p^{kα}y/F (svf) or -p^{kα}y/H (gpmf), k = n-1 … 0
    u_cols : (N, m) p^{kα}u/F or p^{kα}u/H, k = m-1 … 0
    noise_hat : (N, n) hat responses of p^{kα}/F (or /H), k = n-1 … 0: the exact kernels with
        which a noise estimate v̂ (linear between samples) is filtered, Σ_{j≤k} v̂_j H(t_k - t_j)
        plus v̂_0 times ``noise_hat_first`` (the first sample's half hat)
    filter_den : coefficients of F or H
    ic_cols : (N, n) or None: p^{kα}/F·s^{α-1} (k = n-1 … 0), the regressors of an unknown
        initial pseudo-state x(0) (observable canonical form: D y = N u + Σ x0_i p^{(n-i)α}
        s^{α-1})
    rows : grid indices of the samples the regression uses (None: all)
    """

    spec: FilterSpec
    structure: ModelStructure
    dt: float
    intersample: str
    target: np.ndarray
    y_cols: np.ndarray
    u_cols: np.ndarray
    noise_hat: np.ndarray
    noise_hat_first: np.ndarray
    filter_den: np.ndarray
    ic_cols: np.ndarray | None = None
    rows: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in ("target", "y_cols", "u_cols", "noise_hat", "noise_hat_first", "filter_den"):
            object.__setattr__(self, name, readonly(getattr(self, name)))
        if self.ic_cols is not None:
            object.__setattr__(self, "ic_cols", readonly(self.ic_cols))

    @property
    def regressors(self) -> np.ndarray:
        """Φ = [y_cols, u_cols], shape (N, n + m)."""
        return np.hstack([self.y_cols, self.u_cols])

    def design(self, ic: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(Φ, z) at the regression's samples, with the x(0) columns appended when ``ic``."""
        phi = self.regressors
        if ic:
            if self.ic_cols is None:
                raise ValueError("prefilter was run without ic=True")
            phi = np.hstack([phi, self.ic_cols])
        z = np.asarray(self.target)
        if self.rows is not None:
            phi, z = phi[self.rows], z[self.rows]
        return phi, z


@dataclass(frozen=True)
class Estimate:
    """A parameter estimate with its uncertainty.

    θ is in the regression's own parameterisation (method 1: [f - a_p; b_p; c_p], (26); method 2:
    [a_p; b_p; c_p], (27)); a, b (and c when noise columns were used) are the physical ones.
    ``cov`` is σ̂²(Φ̂ᵀΦ̂)⁻¹ for θ; ``cov_ab`` the covariance of [a; b].
    """

    method: str
    kind: str
    structure: ModelStructure
    theta: np.ndarray
    theta_names: tuple[str, ...]
    cov: np.ndarray
    sigma2: float
    residuals: np.ndarray
    cond: float
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray | None
    cov_ab: np.ndarray
    n_iter: int = 1
    converged: bool = True
    notes: tuple[str, ...] = ()
    x0: np.ndarray | None = None  # estimated initial pseudo-state (observable canonical form)

    def __post_init__(self) -> None:
        for name in ("theta", "cov", "residuals", "a", "b", "cov_ab"):
            object.__setattr__(self, name, readonly(getattr(self, name)))
        for name in ("c", "x0"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, readonly(getattr(self, name)))

    def _std_of(self, names) -> np.ndarray | None:
        idx = [self.theta_names.index(k) for k in names if k in self.theta_names]
        if len(idx) != len(names):
            return None
        return np.sqrt(np.maximum(np.diag(self.cov)[idx], 0))

    @property
    def std_x0(self) -> np.ndarray | None:
        if self.x0 is None:
            return None
        return self._std_of([f"x0_{i}" for i in range(1, self.structure.n + 1)])

    @property
    def alpha_estimated(self) -> bool:
        return "alpha" in self.theta_names

    @property
    def std_alpha(self) -> float | None:
        s = self._std_of(["alpha"])
        return None if s is None else float(s[0])

    def correlation(self, p: str, q: str) -> float | None:
        """Correlation of two parameters (by θ name) from ``cov``."""
        if p not in self.theta_names or q not in self.theta_names:
            return None
        i, j = self.theta_names.index(p), self.theta_names.index(q)
        d = math.sqrt(max(self.cov[i, i], 0) * max(self.cov[j, j], 0))
        return float(self.cov[i, j] / d) if d > 0 else None

    @property
    def std_a(self) -> np.ndarray:
        return np.sqrt(np.maximum(np.diag(self.cov_ab)[: self.structure.n], 0))

    @property
    def std_b(self) -> np.ndarray:
        return np.sqrt(np.maximum(np.diag(self.cov_ab)[self.structure.n :], 0))

    @property
    def std_c(self) -> np.ndarray | None:
        if self.c is None:
            return None
        k = self.structure.n + self.structure.m
        return np.sqrt(np.maximum(np.diag(self.cov)[k : k + self.structure.n], 0))

    def tf(self):
        """The transfer function N(s^α)/D(s^α) this estimate implies."""
        from .fractional import CommensurateTF

        return CommensurateTF(self.b, np.concatenate([[1.0], self.a]), self.structure.alpha)


@dataclass(frozen=True)
class RecursiveEstimate(Estimate):
    """An RLS run (25): the whole trajectory as well as the final estimate.

    ``trajectory_ab`` (N, n+m) holds [a(t_k); b(t_k)], ``trajectory`` (N, p) θ̂(t_k),
    ``p_diag`` (N, p) diag P(t_k); ``v_hat`` the noise estimate and ``noise_cols`` the filtered
    v̂ columns the recursion used (N, n).
    """

    trajectory: np.ndarray = None
    trajectory_ab: np.ndarray = None
    trajectory_c: np.ndarray | None = None
    p_diag: np.ndarray = None
    v_hat: np.ndarray = None
    noise_cols: np.ndarray | None = None
    forgetting: float = 1.0


@dataclass(frozen=True)
class ObserverResult:
    """The adaptive observer (8)+(10): x̂(t), ŷ = C x̂, innovation y - ŷ and the gains used."""

    x_hat: np.ndarray
    y_hat: np.ndarray
    innovation: np.ndarray
    ao: np.ndarray
    gains: np.ndarray  # (N, n) L(t_k) = a_o - â_p(t_k)
    adaptive: bool


@dataclass(frozen=True)
class MethodResult:
    """One estimator's outcome within a run: the estimate and how its model reproduces y."""

    estimate: Estimate
    y_hat: np.ndarray | None  # simulated from u alone (None when the model is unstable)
    fit_percent: float | None  # on the estimation data
    residual_rms: float | None
    stability_margin: float
    validation_fit_percent: float | None = None
    residual_test: object | None = None  # fid.validation.ResidualTest


@dataclass(frozen=True)
class RunRecord:
    """Everything a ``fid fit`` run produced, for the report writers."""

    spec: object  # PipelineSpec
    signals: Signals
    structure: ModelStructure
    filter_spec: FilterSpec
    filter_note: str | None
    results: dict  # method -> MethodResult
    selected: str | None
    selection_rule: str
    observer: ObserverResult | None
    observer_fixed: ObserverResult | None
    observer_note: str
    warnings: tuple[str, ...]
    timings: dict
    selection_reason: str = ""
    n_estimation: int | None = None  # samples used for estimation (the rest validate)
    validation: dict | None = None  # how the model was validated (fraction or file)
    grid_note: str | None = None  # what was done for non-uniform sampling
    alpha_search: object | None = None  # fid.search.AlphaSearch
    order_search: object | None = None  # fid.search.OrderSearch
