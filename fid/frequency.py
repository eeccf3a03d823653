"""Frequency responses: the model's G(jω) with a 95 % band, and the data's own estimate.

Pure numerics, no I/O.

- :func:`frequency_grid` — a log-spaced ω grid over the band the input excites, a decade beyond
  it on each side, capped by the Nyquist rate π/dt and the record length (2π/T).
- :func:`model_response` — magnitude (dB) and continuous phase (deg) of
  G(jω)e^{−jωτ} = N(z)/D(z)·e^{−jωτ}, z = (jω)^α: the rational part's phase as the sum of its
  factors' (:func:`rational_phase`, continuous on any grid) minus ωτ exactly — unwrapping
  e^{−jωτ} on the grid aliased once ωτ moved more than π between two points (−2156° where
  −7916° was right, at 314 rad/s with τ = 0.437 s) — with the 95 % band of the **delta
  method**: the gradient of ln G with respect to
  the parameters, analytic (see :func:`log_gradient`), against the estimate's covariance. When α
  was estimated jointly (its name is in ``theta_names``), α's variance and its correlation with
  a, b are in the band.
- :func:`data_response` — the nonparametric estimate H = S_uy/S_uu (Welch cross- and
  auto-spectra) with the coherence, corrected for the inter-sample hold of u: a held input makes
  the sampled response G(jω)·ZOH(jω), ZOH = (1 − e^{−jωΔ})/(jωΔ) (Δ = dt), a linear one
  G(jω)·sinc²(ωΔ/2); that factor is divided out, so H estimates G itself (up to aliasing of G
  above the Nyquist rate, small when |G| falls off there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

__all__ = [
    "DataResponse",
    "FrequencyGrid",
    "ModelResponse",
    "data_response",
    "excited_band",
    "frequency_grid",
    "hold_response",
    "input_response",
    "log_gradient",
    "model_response",
    "rational_phase",
    "response_covariance",
]

# the two-sided 95 % point of the normal distribution
Z95 = 1.959963984540054
DB = 20.0 / math.log(10.0)  # d(dB)/d(ln|G|)
DEG = 180.0 / math.pi


class _Model(Protocol):
    @property
    def num(self) -> np.ndarray: ...
    @property
    def den(self) -> np.ndarray: ...
    @property
    def alpha(self) -> float: ...


# an Estimate, a fit.json EstimateRecord (fid.load_run) or anything with model, cov_ab, cov,
# theta_names
_Estimate = Any


@dataclass(frozen=True)
class FrequencyGrid:
    """The ω grid of a run's frequency responses.

    Attributes
    ----------
    omega : ndarray, shape (K,)
        Log-spaced, rad/s.
    band : tuple of float
        (ω_lo, ω_hi), the band the input excites (rad/s); ``omega`` reaches a decade beyond it
        on each side where the sampling allows.
    """

    omega: np.ndarray
    band: tuple[float, float]

    @property
    def in_band(self) -> np.ndarray:
        """Boolean mask of the grid points inside ``band``."""
        lo, hi = self.band
        return (self.omega >= lo) & (self.omega <= hi)


@dataclass(frozen=True)
class ModelResponse:
    """G(jω) of one estimate with its delta-method 95 % band.

    Attributes
    ----------
    omega : ndarray, shape (K,)
        rad/s.
    response : ndarray of complex, shape (K,)
        G(jω).
    magnitude_db, phase_deg : ndarray, shape (K,)
        20·log10|G| and the continuous arg G in degrees (:func:`model_response`).
    std_db, std_deg : ndarray or None
        Standard errors of magnitude (dB) and phase (deg); None without a covariance.
    """

    omega: np.ndarray
    response: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray
    std_db: np.ndarray | None = None
    std_deg: np.ndarray | None = None

    def bounds(self) -> dict[str, np.ndarray | None]:
        """``magnitude_db_lo/_hi`` and ``phase_deg_lo/_hi`` (±1.96 σ; None without σ)."""
        out: dict[str, np.ndarray | None] = {}
        for key, val, std in (
            ("magnitude_db", self.magnitude_db, self.std_db),
            ("phase_deg", self.phase_deg, self.std_deg),
        ):
            out[f"{key}_lo"] = None if std is None else val - Z95 * std
            out[f"{key}_hi"] = None if std is None else val + Z95 * std
        return out


@dataclass(frozen=True)
class DataResponse:
    """The nonparametric estimate H = S_uy/S_uu, hold-corrected, with its coherence.

    Attributes
    ----------
    omega : ndarray, shape (K,)
        The Welch bins, rad/s (0 and the Nyquist bin excluded), or the mean ω of each
        log-spaced band of them (see :func:`data_response`).
    response : ndarray of complex
        H(jω).
    magnitude_db, phase_deg : ndarray
        20·log10|H| and arg H in degrees, in (−180, 180]: between the excited bins H is noise,
        and unwrapping through it would wander by multiples of 360°.
    coherence : ndarray
        γ²(ω) ∈ [0, 1]: the share of y's power at ω that is linear in u.
    nperseg : int
        Welch segment length (samples).
    max_bins_per_point : int
        The most Welch bins averaged into one point (1: none averaged).
    """

    omega: np.ndarray
    response: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray
    coherence: np.ndarray
    nperseg: int
    max_bins_per_point: int = 1


def excited_band(u, dt: float, *, level: float = 1e-2) -> tuple[float, float]:
    """The band (rad/s) where the input's Welch spectrum is at least ``level`` of its peak.

    Parameters
    ----------
    u : array_like, shape (N,)
        The input samples.
    dt : float
        Sample interval, s.
    level : float
        Relative power threshold [default: 1 %].

    Returns
    -------
    tuple of float
        (ω_lo, ω_hi), rad/s.
    """
    from .spectra import welch_densities

    u = np.asarray(u, dtype=float)
    nper = _nperseg(u.size)
    f, p = welch_densities([u - u.mean()], 1.0 / dt, nper)
    w = 2 * math.pi * f[1:]
    p = p[1:]
    if p.size == 0 or not np.any(p > 0):
        raise ValueError("the input has no power: no excited band")
    on = np.flatnonzero(p >= level * p.max())
    return float(w[on[0]]), float(w[on[-1]])


def frequency_grid(
    u, dt: float, *, points_per_decade: int = 40, beyond: float = 10.0
) -> FrequencyGrid:
    """The log-spaced ω grid of a record: its excited band, ``beyond`` times wider each side.

    The grid is capped at the Nyquist rate π/dt above and at 2π/T (T the record length) below:
    beyond those the data say nothing.

    Parameters
    ----------
    u : array_like, shape (N,)
        The input samples (uniform grid).
    dt : float
        Sample interval, s.
    points_per_decade : int
        Grid density [default: 40].
    beyond : float
        How far the grid reaches past the band, as a factor [default: 10, a decade].

    Returns
    -------
    FrequencyGrid
    """
    u = np.asarray(u, dtype=float)
    lo, hi = excited_band(u, dt)
    w_min = max(lo / beyond, 2 * math.pi / (dt * u.size))
    w_max = min(hi * beyond, math.pi / dt)
    k = max(int(math.ceil(points_per_decade * math.log10(w_max / w_min))), 2) + 1
    omega = np.logspace(math.log10(w_min), math.log10(w_max), k)
    return FrequencyGrid(omega, (lo, hi))


def log_gradient(model: _Model, omega, *, alpha: bool = False, delay: bool = False) -> np.ndarray:
    """∂ ln G(jω)/∂θ for θ = [a1…an, b1…bm] (and α, and the dead time τ), analytic.

    With z = (jω)^α, D(z) = z^n + a1 z^{n−1} + … + an and N(z) = b1 z^{m−1} + … + bm:
    ∂ln G/∂a_i = −z^{n−i}/D(z), ∂ln G/∂b_j = z^{m−j}/N(z), and
    ∂ln G/∂α = (N′(z)/N(z) − D′(z)/D(z))·z·ln(jω); with e^{−jωτ}, ∂ln G/∂τ = −jω.
    Re of the gradient times 20/ln 10 is that of the magnitude in dB, Im that of the phase (rad).

    Parameters
    ----------
    model : CommensurateTF
        num, den (monic) and α.
    omega : array_like, shape (K,)
        rad/s, > 0.
    alpha : bool
        Append the α column.
    delay : bool
        Append the τ column.

    Returns
    -------
    ndarray of complex, shape (K, n + m (+ 1) (+ 1))
    """
    w = np.asarray(omega, dtype=float)
    num, den = np.asarray(model.num, dtype=float), np.asarray(model.den, dtype=float)
    n, m = den.size - 1, num.size
    s = 1j * w
    z = np.power(s, model.alpha)
    N, D = np.polyval(num, z), np.polyval(den, z)
    cols: list[np.ndarray] = [-(z ** (n - i)) / D for i in range(1, n + 1)]
    cols += [z ** (m - j) / N for j in range(1, m + 1)]
    if alpha:
        dN = np.polyval(np.polyder(num), z) if m > 1 else np.zeros_like(z)
        dD = np.polyval(np.polyder(den), z)
        cols.append((dN / N - dD / D) * z * np.log(s))
    if delay:
        cols.append(-s)
    return np.stack(cols, axis=1)


def response_covariance(est: _Estimate) -> tuple[np.ndarray | None, tuple[str, ...]]:
    """The covariance of [a; b] (and α, and the dead time, when estimated) of an estimate.

    Returns
    -------
    ndarray or None, tuple of str
        The (n + m (+ extra)) square covariance (None when the estimate has none) and the
        extra parameters in it, of ``("alpha", "delay")`` (taken from ``cov`` by
        ``theta_names``; otherwise ``cov_ab``, no extras).
    """
    names = tuple(est.theta_names or ())
    cov = est.cov
    extra = tuple(k for k in ("alpha", "delay") if k in names)
    if extra and cov is not None:
        model = est.model
        n, m = np.asarray(model.den).size - 1, np.asarray(model.num).size
        want = [f"a{i}" for i in range(1, n + 1)] + [f"b{j}" for j in range(1, m + 1)]
        if all(k in names for k in want):
            idx = [names.index(k) for k in [*want, *extra]]
            C = np.asarray(cov, dtype=float)
            return C[np.ix_(idx, idx)], extra
    if est.cov_ab is None:
        return None, ()
    return np.asarray(est.cov_ab, dtype=float), ()


def rational_phase(num, den, z) -> np.ndarray:
    """The continuous phase (rad) of N(z)/D(z) along z = (jω)^α, ω increasing.

    arg N − arg D as the sum over the roots r of arg(z − r), each unwrapped on its own: as z
    runs out along its ray from 0, arg(z − r) sweeps less than π in all, so no grid is too
    coarse for it (the phase of the whole ratio can turn fast near a lightly damped pole).
    The branch is that of ``np.angle`` at the first point; elsewhere the result equals
    arg(N/D) modulo 2π.

    Parameters
    ----------
    num, den : array_like
        Polynomial coefficients in z, highest power first.
    z : ndarray of complex, shape (K,)
        (jω)^α on an increasing ω grid.

    Returns
    -------
    ndarray, shape (K,)
    """
    z = np.asarray(z, dtype=complex)
    phase = np.zeros(z.shape)
    lead = 1.0 + 0j
    for poly, sign in ((num, 1.0), (den, -1.0)):
        c = np.trim_zeros(np.asarray(poly, dtype=float), "f")
        if c.size == 0:
            continue
        lead = lead * c[0] if sign > 0 else lead / c[0]
        for r in np.roots(c):
            phase += sign * np.unwrap(np.angle(z - r))
    phase += np.angle(lead)
    if z.size:
        first = np.angle(np.polyval(num, z[0]) / np.polyval(den, z[0]))
        phase -= 2 * np.pi * np.round((phase[0] - first) / (2 * np.pi))
    return phase


def model_response(est: _Estimate | _Model, omega, *, delay: float | None = None) -> ModelResponse:
    """G(jω) on ``omega`` with its 95 % band by the delta method.

    Parameters
    ----------
    est : Estimate, EstimateRecord or CommensurateTF
        An estimate (with ``model``, ``cov_ab``, ``cov``, ``theta_names``), or a bare model
        (no band).
    omega : array_like, shape (K,)
        rad/s, > 0.
    delay : float, optional
        The dead time τ of G(s)e^{-τs} [default: the estimate's ``delay``, 0 for a model].

    Returns
    -------
    ModelResponse
        The band is ±1.96 σ with σ² = gᵀ C g, g the real (magnitude) or imaginary (phase) part
        of :func:`log_gradient` and C :func:`response_covariance`. A numerator coefficient
        fixed at zero by the structure is not a parameter: the model's own ``num`` is used.
    """
    w = np.asarray(omega, dtype=float)
    model = getattr(est, "model", est)
    z = np.power(1j * w, model.alpha)
    G = np.polyval(model.num, z) / np.polyval(model.den, z)
    tau = float(getattr(est, "delay", 0.0) or 0.0) if delay is None else float(delay)
    if tau:
        G = G * np.exp(-1j * w * tau)
    mag = DB * np.log(np.abs(G))
    # the rational part's continuous phase minus ωτ, exactly (never unwrapped on the grid)
    phase = DEG * (rational_phase(model.num, model.den, z) - w * tau)
    std_db = std_deg = None
    C, extra = (None, ()) if est is model else response_covariance(est)
    if C is not None:
        g = log_gradient(model, w, alpha="alpha" in extra, delay="delay" in extra)
        if g.shape[1] == C.shape[0]:
            gr, gi = g.real, g.imag
            std_db = DB * np.sqrt(np.maximum(np.einsum("ki,ij,kj->k", gr, C, gr), 0))
            std_deg = DEG * np.sqrt(np.maximum(np.einsum("ki,ij,kj->k", gi, C, gi), 0))
    return ModelResponse(w, G, mag, phase, std_db, std_deg)


def input_response(est: _Estimate, omega, i: int) -> ModelResponse:
    """Input i's N_i(jω)/D(jω)·e^{−jωτ_i} of a several-input estimate, with its 95 % band.

    Parameters
    ----------
    est : Estimate or EstimateRecord
        An estimate with ``models`` and ``delays`` (one per input).
    omega : array_like, shape (K,)
        rad/s, > 0.
    i : int
        The input, 0 first (0 is :func:`model_response`).

    Returns
    -------
    ModelResponse
        The band is the delta method's over [a; b_i] (θ names ``a1…``, ``b{j}_u{i+1}``, and
        α when it was estimated) from ``cov``; None when ``cov`` lacks them. τ_i of an input
        after the first is given, not estimated: it adds phase, no variance.
    """
    if i == 0:
        return model_response(est, omega)
    w = np.asarray(omega, dtype=float)
    G = est.models[i]
    z = np.power(1j * w, G.alpha)
    H = np.polyval(G.num, z) / np.polyval(G.den, z) * np.exp(-1j * w * est.delays[i])
    mag = DB * np.log(np.abs(H))
    phase = DEG * (rational_phase(G.num, G.den, z) - w * est.delays[i])
    n, m = np.asarray(G.den).size - 1, np.asarray(G.num).size
    names = tuple(getattr(est, "theta_names", ()) or ())
    want = [f"a{k}" for k in range(1, n + 1)] + [f"b{j}_u{i + 1}" for j in range(1, m + 1)]
    want += ["alpha"] if "alpha" in names else []
    std_db = std_deg = None
    if est.cov is not None and all(k in names for k in want):
        idx = [names.index(k) for k in want]
        C = np.asarray(est.cov, dtype=float)[np.ix_(idx, idx)]
        g = log_gradient(G, w, alpha="alpha" in want)
        std_db = DB * np.sqrt(np.maximum(np.einsum("ki,ij,kj->k", g.real, C, g.real), 0))
        std_deg = DEG * np.sqrt(np.maximum(np.einsum("ki,ij,kj->k", g.imag, C, g.imag), 0))
    return ModelResponse(w, H, mag, phase, std_db, std_deg)


def hold_response(omega, dt: float, intersample: str) -> np.ndarray:
    """The factor an inter-sample assumption puts on a sampled response.

    ``zoh``: (1 − e^{−jωΔ})/(jωΔ) (held input, a half-sample delay and a sinc roll-off);
    ``foh``: sinc²(ωΔ/2) (linear interpolation, no delay).

    Parameters
    ----------
    omega : array_like
        rad/s.
    dt : float
        Sample interval Δ, s.
    intersample : {"zoh", "foh"}

    Returns
    -------
    ndarray of complex
    """
    x = np.asarray(omega, dtype=float) * dt
    if intersample == "zoh":
        with np.errstate(invalid="ignore", divide="ignore"):
            h = (1 - np.exp(-1j * x)) / (1j * x)
        return np.where(x == 0, 1.0 + 0j, h)
    if intersample == "foh":
        return np.sinc(x / (2 * math.pi)) ** 2 + 0j
    raise ValueError(f"intersample must be zoh or foh, got {intersample!r}")


def _nperseg(N: int) -> int:
    # eight segments (≈ 15 averages with 50 % overlap): a usable coherence at a resolution
    # of 8/T
    return int(max(min(N, 16), N // 8))


# At most this many points in the nonparametric estimate: above it (logs of more than ~64k
# samples, whose N/8 Welch segments give N/16 bins) the bins are averaged in log-spaced bands
MAX_DATA_POINTS = 4000


def data_response(
    u, y, dt: float, *, intersample: str = "zoh", nperseg: int | None = None
) -> DataResponse:
    """The Welch estimate H = S_uy/S_uu of G, hold-corrected, with the coherence.

    The three spectra S_uu, S_yy and S_uy come from one set of segment transforms
    (:func:`fid.spectra.welch_densities`: scipy's Welch defaults, Hann window, 50 %
    overlap). With more than
    :data:`MAX_DATA_POINTS` bins they are summed in log-spaced bands (relative width
    (ω_max/ω_min)^{1/MAX_DATA_POINTS}; a band holding one bin is that bin), and H and γ²
    formed from the sums: frequency smoothing on top of Welch's segment averaging, so the
    estimate's variance falls where a log axis crowds bins together.

    Parameters
    ----------
    u, y : array_like, shape (N,)
        Input and output on a uniform grid.
    dt : float
        Sample interval, s.
    intersample : {"zoh", "foh"}
        How u moved between samples; its :func:`hold_response` is divided out.
    nperseg : int, optional
        Welch segment length [default: N // 8].

    Returns
    -------
    DataResponse
    """
    from .spectra import welch_densities

    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    nper = _nperseg(u.size) if nperseg is None else int(nperseg)
    # S_uy = mean conj(U)·Y
    f, puu, pyy, puy = welch_densities([u, y], 1.0 / dt, nper, pairs=[(0, 1)])
    keep = slice(1, -1) if nper % 2 == 0 else slice(1, None)
    w, puu, pyy, puy = 2 * math.pi * f[keep], puu[keep], pyy[keep], puy[keep]
    bands = 1
    if w.size > MAX_DATA_POINTS:
        edges = np.geomspace(w[0], w[-1], MAX_DATA_POINTS + 1)
        idx = np.clip(np.searchsorted(edges, w, side="right") - 1, 0, MAX_DATA_POINTS - 1)
        starts = np.flatnonzero(np.r_[True, idx[1:] != idx[:-1]])
        counts = np.diff(np.r_[starts, w.size])
        bands = int(counts.max())
        w = np.add.reduceat(w, starts) / counts  # the band's mean ω
        puu, pyy, puy = (np.add.reduceat(x, starts) for x in (puu, pyy, puy))
    with np.errstate(invalid="ignore", divide="ignore"):
        H = puy / puu / hold_response(w, dt, intersample)
        coh = np.abs(puy) ** 2 / (puu * pyy)
    ok = np.isfinite(H) & (np.abs(H) > 0)
    H, coh_k, w = H[ok], np.clip(np.nan_to_num(coh[ok]), 0.0, 1.0), w[ok]
    return DataResponse(
        omega=w,
        response=H,
        magnitude_db=DB * np.log(np.abs(H)),
        phase_deg=DEG * np.angle(H),
        coherence=coh_k,
        nperseg=nper,
        max_bins_per_point=bands,
    )


@dataclass(frozen=True)
class FrequencyResponses:
    """A run's frequency responses on one grid (``frequency_response`` in fit.json).

    Attributes
    ----------
    grid : FrequencyGrid
        ω and the excited band.
    methods : dict of str to ModelResponse
        Each stable estimate's G(jω) with its band.
    data : DataResponse or None
        The nonparametric estimate from the estimation part.
    truth : ModelResponse or None
        The response of the model that simulated the log, when it says so.
    """

    grid: FrequencyGrid
    methods: dict[str, ModelResponse]
    data: DataResponse | None
    truth: ModelResponse | None = None
