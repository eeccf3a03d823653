"""Residual whiteness and independence tests for model validation (pure numerics, no I/O).

For the output error e = y - ŷ and the input u (Ljung, *System Identification*, §16.6):

- e is white if its autocorrelation ρ_ee(τ), τ = 1..M, stays inside ±z/√N;
- e is independent of u if r_ue(τ) = Σ_t e(t+τ) u(t) / (N σ_e σ_u), τ = -M..M, stays inside
  ±z·√(Σ_k ρ_ee(k) ρ_uu(k) / N). τ > 0 means e lags u: a peak there is dynamics the model misses.

Each of the L lags (M, resp. 2M + 1) is outside w.p. 1 - level; a test fails when more than
``binom.ppf(level, L, 1 - level)`` are, or one is outside the Bonferroni bound (z_{1-(1-level)/(2L)}
for z), as the count alone passes one large peak (a missed delay). Correlations by FFT, O(N log N).

Feedback — a log recorded with a controller closing the loop — shows as u responding to earlier
residuals. u is whitened by its own AR model (Burg, order by BIC ≤ ``FEEDBACK_AR``) and
correlated with e again: in open loop, e = (G − Ĝ)u + v correlates with u's innovations only at
τ ≥ 0 (whatever the misfit; τ = 0 only through a direct term or a linear inter-sample input), so
a peak at τ ≤ 0 beyond the Bonferroni bound of those M + 1 lags (at ``FEEDBACK_LEVEL``) that
is also ``FEEDBACK_RATIO``
times the largest at τ > 0 says closed loop (a discrete controller's u(t_k) reads y(t_k): the
peak is at lag 0 with white noise, at −1 with coloured). The advice then names feedback, not
the order.

A start transient — a decaying residual at the beginning of the record, the signature of a log
that does not start at rest (an unestimated x(0) or rest level) — is flagged when the first
``START_FRACTION`` of e carries a mean square beyond the F-distribution's ``START_LEVEL``
quantile (and at least ``START_RATIO``) times that of the rest, and more than the next stretch
of the same length (it decays); the advice then names the initial state, not the order.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import fft, special  # special, not stats: stats costs ~0.4 s to import

from .errors import DataError, SpecError
from .spectra import burg_by_bic

__all__ = ["ResidualTest", "fit_percent", "is_white", "residual_test"]

START_FRACTION, START_LEVEL, START_RATIO = 0.1, 0.999, 2.0
#: the largest AR order that whitens u for the feedback test, how much the peak at τ ≤ 0 must
#: exceed the largest at τ > 0 (open-loop misfits measured at 0.5–1.2×, a PI loop 4–50×), and
#: the level of its Bonferroni bound: stricter than the test's own, as the advice is a strong
#: claim (2 of 300 independent coloured pairs crossed the 0.99 one, none the 0.9999 one; a PI
#: loop's peak is 2–25× the latter)
FEEDBACK_AR, FEEDBACK_RATIO, FEEDBACK_LEVEL = 30, 2.0, 0.9999


@dataclass(frozen=True)
class ResidualTest:
    """The outcome of :func:`residual_test` (see the module docstring); arrays are read-only.

    Attributes
    ----------
    lags : int
        M, the largest lag tested.
    level : float
        Confidence level of the per-lag bounds and of the count rule.
    n_samples : int
        N, the number of residuals tested.
    auto_lags : numpy.ndarray
        The lags 0..M of ``auto``.
    auto : numpy.ndarray
        The autocorrelation ρ_ee(τ) of the residuals at ``auto_lags`` (ρ_ee(0) = 1).
    auto_bound : float
        The per-lag bound ±z/√N on ρ_ee.
    cross_lags : numpy.ndarray
        The lags -M..M of ``cross`` (τ > 0: e lags u).
    cross : numpy.ndarray
        The cross-correlation r_ue(τ) of input and residuals at ``cross_lags``.
    cross_bound : float
        The per-lag bound ±z·√(Σ_k ρ_ee(k) ρ_uu(k) / N) on r_ue.
    auto_outside, cross_outside : int
        How many lags lie outside the per-lag bound.
    max_allowed_auto, max_allowed_cross : int
        How many may, by the binomial count rule at ``level``.
    white : bool
        The autocorrelation test passed (count and peak).
    independent : bool
        The cross-correlation test passed (count and peak).
    auto_peak_bound, cross_peak_bound : float
        The Bonferroni bounds that no single lag may exceed.
    start_ratio : float
        Mean square of the first ``START_FRACTION`` of e over that of the rest.
    start_transient : bool
        The start of the record carries a decaying transient (module docstring).
    input : str
        The name of the input u the residuals were tested against, as the summary says it
        (``u``; the first input's name, ``u1`` say, of a several-input fit).
    feedback : bool
        u responds to earlier residuals: the log looks closed-loop (module docstring).
    feedback_lag : int
        The lag τ ≤ 0 of the largest correlation of e with u's innovations.
    feedback_peak : float
        That correlation over the Bonferroni bound of the M + 1 lags τ ≤ 0 at
        ``FEEDBACK_LEVEL``.
    feedback_ratio : float
        It over the largest at τ > 0.
    noise : str or None
        The noise model the residuals were whitened by (their innovations were tested: an
        estimate with a noise model, ``AR(1)`` say), or None (the output error itself).
    reference : bool
        The fit was given the log's reference r (``--r``): the feedback advice says so.
    """

    lags: int
    level: float
    n_samples: int
    auto_lags: np.ndarray
    auto: np.ndarray
    auto_bound: float
    cross_lags: np.ndarray
    cross: np.ndarray
    cross_bound: float
    auto_outside: int
    cross_outside: int
    max_allowed_auto: int
    max_allowed_cross: int
    white: bool
    independent: bool
    auto_peak_bound: float  # Bonferroni bound on any single lag
    cross_peak_bound: float
    start_ratio: float = 1.0
    start_transient: bool = False
    input: str = "u"
    feedback: bool = False
    feedback_lag: int = 0
    feedback_peak: float = 0.0
    feedback_ratio: float = 0.0
    noise: str | None = None
    reference: bool = False

    @property
    def passed(self) -> bool:
        """Whether the residuals are both white and independent of the input."""
        return self.white and self.independent

    def summary(self) -> str:
        """One line stating both verdicts, with the counts of lags outside the bounds.

        Returns
        -------
        str
            For example "residuals white (0 of 25 lags outside the 99 % bounds) and
            independent of u (0 of 51)"; a failed test says which lag is worst and what it
            suggests.
        """
        a, c = np.abs(self.auto) / self.auto_bound, np.abs(self.cross) / self.cross_bound
        ka, kc = int(np.argmax(a[1:])) + 1, int(np.argmax(c))  # the largest lags
        u = self.input
        w = f"({self.auto_outside} of {self.lags} lags outside the {100 * self.level:g} % bounds"
        i = f"({self.cross_outside} of {2 * self.lags + 1}"
        # each verdict, and what a failed one suggests when nothing more specific is known
        if self.white:
            w, w_why = f"white {w})", ""
        else:
            w = f"NOT white {w}; lag {ka} at {a[ka]:.1f}× the bound)"
            w_why = ": the noise is coloured or the model misses dynamics"
        if self.independent:
            i, i_why = f"independent of {u} {i})", ""
        else:
            i = f"NOT independent of {u} {i}; lag {self.cross_lags[kc]:+d} at {c[kc]:.1f}"
            i += "× the bound)"
            i_why = ": the model misses dynamics — try a higher n/m or another α"
        sep = " and " if self.passed else " but " if self.white else "; "
        what = "residuals" if self.noise is None else f"innovations ({self.noise} noise model)"
        if self.feedback:
            advice = (
                "srivc's instruments from the reference (--r) keep it consistent; oe is "
                "consistent when its noise model is right (--noise auto)"
                if self.reference
                else "srivc and oe consistent only if the noise is white or modelled (--noise "
                "auto); give the reference signal (--r) rather than raising n/m"
            )
            return (
                f"{what} {w}{'; ' if self.independent else sep}{i}"
                f"{'; but ' if self.independent else ': '}{u} responds to earlier residuals "
                f"(lag {self.feedback_lag:+d} at {self.feedback_peak:.1f}× the bound once {u} "
                f"is whitened, {self.feedback_ratio:.0f}× any later lag) — the log looks "
                f"closed-loop: ls, nc-ls and rls are biased under feedback; {advice}"
            )
        if not self.passed and self.start_transient:
            return (
                f"{what} {w}{sep}{i}: a transient at the start "
                f"of the record (its first {100 * START_FRACTION:g} % carry "
                f"{self.start_ratio:.1f}× the mean square of the rest) — the log does not "
                "start at rest: estimate the initial state (--ic on) or give the rest "
                "levels (--u0, --y0), rather than raising n/m"
            )
        return f"{what} {w}{w_why}{sep}{i}{i_why}"

    def to_dict(self) -> dict:
        """A JSON-ready dict of plain Python floats, ints, bools and lists."""
        d = {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in asdict(self).items()}
        d.pop("auto_lags")  # implied: 0..lags
        return d | {"passed": self.passed, "summary": self.summary()}


def residual_test(
    e,
    u,
    *,
    lags: int = 25,
    level: float = 0.99,
    input_name: str = "u",
    noise: str | None = None,
    reference: bool = False,
) -> ResidualTest:
    """Test output-error residuals for whiteness and for independence of the input.

    Parameters
    ----------
    e : array_like
        Residuals y - ŷ, 1-D, length N.
    u : array_like
        The input, 1-D, length N.
    lags : int, optional
        M, the largest lag tested (auto: 1..M, cross: -M..M); N must exceed 2M.
    level : float, optional
        Confidence level of the per-lag bounds and of the binomial count rule, in (0, 1).
    input_name : str, optional
        What the summary calls u [default: ``u``].
    noise : str, optional
        The noise model ``e`` was whitened by (its label; the summary then speaks of
        innovations).
    reference : bool, optional
        The fit had the log's reference (the feedback advice says so).

    Returns
    -------
    ResidualTest
        The correlations, their bounds and both verdicts.

    Raises
    ------
    SpecError
        If ``lags`` is not a positive int or ``level`` is not in (0, 1).
    DataError
        If e and u are not 1-D of equal length N > 2·lags, are not finite, or are constant.
    """
    if isinstance(lags, bool) or not isinstance(lags, int | np.integer) or lags < 1:
        raise SpecError(f"residual test lags must be a positive integer, got {lags!r}")
    if not isinstance(level, int | float | np.floating) or not 0 < level < 1:
        raise SpecError(f"residual test level must be in (0, 1), got {level!r}")
    M, level = int(lags), float(level)
    e, u = np.asarray(e, dtype=float), np.asarray(u, dtype=float)
    u_given = u  # the caller's array: its innovations are cached while it lives (read-only)
    if e.ndim != 1 or u.ndim != 1:
        raise DataError(f"residual test needs 1-D e and u, got shapes {e.shape} and {u.shape}")
    if e.size != u.size:
        raise DataError(f"residual test needs e and u of equal length, got {e.size} and {u.size}")
    if (N := e.size) <= 2 * M:
        raise DataError(f"residual test needs more samples than 2·lags = {2 * M}, got N = {N}")
    for what, sym, x in (("residuals", "e", e), ("input", "u", u)):
        if not np.all(np.isfinite(x)):
            raise DataError(f"residual test needs finite {what}; {sym} contains NaN or inf")
        if np.all(x == x[0]):
            raise DataError(f"residual test needs the {what} to vary; {sym} is constant")
    e, u = e - e.mean(), u - u.mean()
    c_ee, c_uu, c_eu = _correlations(e, u, M)
    rho_ee, rho_uu = c_ee / c_ee[0], c_uu / c_uu[0]
    auto_lags, cross_lags, auto = np.arange(M + 1), np.arange(-M, M + 1), rho_ee.copy()
    cross = c_eu / math.sqrt(c_ee[0] * c_uu[0])
    # Σ over the shown lags only: summed to N/4 the sample ρ_ee (±1/√N each) times a slowly
    # decaying ρ_uu (multisines) random-walks and can shrink the bound of a white e by 20 %;
    # never below the white-noise bound 1/N
    K = min(N - 1, M)
    var = max(1.0 + 2.0 * float(np.dot(rho_ee[1 : K + 1], rho_uu[1 : K + 1])), 1.0)
    ab, apb, ao, aa, white = _count_rule(np.abs(auto[1:]), 1 / math.sqrt(N), M, level)
    cb, cpb, co, ca, independent = _count_rule(np.abs(cross), math.sqrt(var / N), 2 * M + 1, level)
    ratio, transient = _start_transient(e)
    p, uw = _innovations(u_given, u)
    fb, fb_lag, fb_peak, fb_ratio = _feedback(e, uw, p, M, FEEDBACK_LEVEL)
    for a in (auto_lags, auto, cross_lags, cross):
        a.setflags(write=False)
    return ResidualTest(
        lags=M, level=level, n_samples=N, auto_lags=auto_lags, auto=auto, auto_bound=ab,
        cross_lags=cross_lags, cross=cross, cross_bound=cb, auto_outside=ao, cross_outside=co,
        max_allowed_auto=aa, max_allowed_cross=ca, white=white, independent=independent,
        auto_peak_bound=apb, cross_peak_bound=cpb, start_ratio=ratio, start_transient=transient,
        input=str(input_name), feedback=fb, feedback_lag=fb_lag, feedback_peak=fb_peak,
        feedback_ratio=fb_ratio, noise=noise, reference=bool(reference),
    )  # fmt: skip


def is_white(e, *, lags: int = 25, level: float = 0.99) -> bool:
    """The whiteness half of :func:`residual_test` alone (the same count and peak rules).

    Parameters
    ----------
    e : array_like
        Residuals, 1-D.
    lags : int, optional
        M: the autocorrelation is tested at lags 1..M.
    level : float, optional
        Confidence level of the per-lag bounds and of the count rule.

    Returns
    -------
    bool
        False when the test rejects white noise. A record too short to test (N ≤ 2·lags),
        one with NaN or inf, or a constant one counts as white (nothing to correct).
    """
    e = np.asarray(e, dtype=float)
    N = e.size
    if N <= 2 * lags or not np.all(np.isfinite(e)):
        return True
    e = e - e.mean()
    c0 = float(e @ e)
    if not c0 > 0:
        return True
    rho = np.array([float(np.dot(e[k:], e[: N - k])) for k in range(1, lags + 1)]) / c0
    return _count_rule(np.abs(rho), 1 / math.sqrt(N), lags, level)[-1]


# Up to this many lags the correlations are direct sums (4M + 3 dot products of N terms, ~10 ms
# per million samples at M = 25); beyond, FFTs of length 2N (five, ~0.15 s at N = 1e6) are
# cheaper
DIRECT_LAGS = 64


def _correlations(e: np.ndarray, u: np.ndarray, M: int):
    """Σ_t e(t+k)e(t), Σ_t u(t+k)u(t) for k = 0…M and Σ_t e(t+k)u(t) for k = −M…M."""
    N = e.size
    if M <= DIRECT_LAGS:

        def lagged(x, y, k):  # Σ_t x(t+k) y(t)
            return float(np.dot(x[k:], y[: N - k])) if k >= 0 else float(np.dot(x[: N + k], y[-k:]))

        c_ee = np.array([lagged(e, e, k) for k in range(M + 1)])
        c_uu = np.array([lagged(u, u, k) for k in range(M + 1)])
        c_eu = np.array([lagged(e, u, k) for k in range(-M, M + 1)])
        return c_ee, c_uu, c_eu
    n = fft.next_fast_len(2 * N, real=True)  # ≥ 2N - 1: linear, not circular, correlation
    E, U = fft.rfft(e, n), fft.rfft(u, n)
    c_ee, c_uu = fft.irfft(E * E.conj(), n)[: M + 1], fft.irfft(U * U.conj(), n)[: M + 1]
    c_eu = fft.irfft(E * U.conj(), n)  # c_eu[k] = Σ_t e(t+k) u(t), negative k at n+k
    return c_ee, c_uu, c_eu[np.arange(-M, M + 1) % n]


#: u's innovations by the read-only memory they came from (a fit tests every method's residuals
#: against the same u): (address, size, strides) → (a weak reference to the array owning that
#: memory, the AR order, the innovations)
_INNOVATIONS: dict[tuple, tuple] = {}


def _innovations(u_given: np.ndarray, u: np.ndarray) -> tuple[int, np.ndarray]:
    """(p, u's one-step prediction errors at t = p … N − 1) by its Burg AR model of order p by
    BIC ≤ ``FEEDBACK_AR``; ``u`` is ``u_given`` less its mean. Cached for a read-only
    ``u_given`` (one Burg fit per input, not per method)."""
    import weakref

    root = u_given
    while isinstance(root.base, np.ndarray):  # a held-out part is a view: key on its memory
        root = root.base
    key = (u_given.__array_interface__["data"][0], u_given.size, u_given.strides)
    hit = _INNOVATIONS.get(key)
    if hit is not None and hit[0]() is root:
        return hit[1], hit[2]
    p, d, _ = burg_by_bic(u, FEEDBACK_AR)
    uw = np.convolve(u, d)[p : u.size]
    uw.setflags(write=False)
    if not u_given.flags.writeable and not root.flags.writeable:
        if len(_INNOVATIONS) >= 8:
            _INNOVATIONS.clear()
        _INNOVATIONS[key] = (weakref.ref(root), p, uw)
    return p, uw


def _feedback(e: np.ndarray, uw: np.ndarray, p: int, M: int, level: float):
    """(closed loop?, lag, peak over its bound, peak over the largest at τ > 0): e (mean
    removed) against u's innovations ``uw`` from its order-p AR model (module docstring)."""
    ew = e[p:]
    if ew.size <= 2 * M or not float(uw @ uw) > 0:
        return False, 0, 0.0, 0.0
    c_ee, c_uu, c_eu = _correlations(ew, uw - uw.mean(), M)
    rho_ee, rho_uu = c_ee / c_ee[0], c_uu / c_uu[0]
    var = max(1.0 + 2.0 * float(np.dot(rho_ee[1:], rho_uu[1:])), 1.0)
    z = np.abs(c_eu) / math.sqrt(c_ee[0] * c_uu[0]) / math.sqrt(var / ew.size)
    before, after = z[: M + 1], z[M + 1 :]  # τ = −M … 0, and 1 … M
    k = int(np.argmax(before))
    bound = float(special.ndtri(1 - (1 - level) / (2 * (M + 1))))
    ratio = float(before[k] / max(float(after.max()), 1e-300))
    closed = bool(before[k] > bound and ratio > FEEDBACK_RATIO)
    return closed, k - M, float(before[k] / bound), ratio


def _start_transient(e: np.ndarray) -> tuple[float, bool]:
    """(mean square of the first part / the rest, whether it is a decaying start transient)."""
    N = e.size
    k = max(int(N * START_FRACTION), 1)
    rest = e[2 * k :] if N > 3 * k else e[k:]
    ms_rest = float(np.mean(rest**2))
    if not ms_rest > 0:
        return 1.0, False
    first, second = float(np.mean(e[:k] ** 2)), float(np.mean(e[k : 2 * k] ** 2))
    ratio = first / ms_rest
    limit = max(float(special.fdtri(k, rest.size, START_LEVEL)), START_RATIO)
    return ratio, bool(ratio > limit and first > second)


def binom_ppf(q: float, n: int, p: float) -> int:
    """The q-quantile of Binomial(n, p): the smallest k with P(K ≤ k) ≥ q.

    ``scipy.stats.binom.ppf`` without importing scipy.stats; the CDF is compared with q less a
    relative 1e-10, as scipy does, so that a CDF landing on q by round-off counts (equal to
    scipy's for n < 2000 and the levels used, tested).
    """
    cdf = special.bdtr(np.arange(n + 1), n, p)
    return int(np.searchsorted(cdf, q * (1 - 1e-10)))


def _count_rule(r: np.ndarray, sd: float, n_lags: int, level: float):
    """Bound, Bonferroni bound, lags outside, lags allowed and the verdict for |r| of sd ``sd``."""
    bound = float(special.ndtri((1 + level) / 2)) * sd
    peak_bound = float(special.ndtri(1 - (1 - level) / (2 * n_lags))) * sd
    outside, allowed = int(np.sum(r > bound)), binom_ppf(level, n_lags, 1 - level)
    return bound, peak_bound, outside, allowed, outside <= allowed and float(r.max()) <= peak_bound


def fit_percent(y: np.ndarray, y_hat: np.ndarray) -> float:
    """100·(1 - ‖y - ŷ‖/‖y - ȳ‖), the convention of MATLAB's compare, FOMCON and CONTSID.

    Parameters
    ----------
    y : ndarray, shape (N,)
        The measured output.
    y_hat : ndarray, shape (N,)
        The model's output.

    Returns
    -------
    float
        The fit in percent (NaN when y is constant).
    """
    den = np.linalg.norm(y - np.mean(y))
    if den == 0:
        return float("nan")
    return float(100.0 * (1.0 - np.linalg.norm(y - y_hat) / den))
