"""Commensurate fractional-order transfer functions G(s) = N(s^α)/D(s^α)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError, UnstableError

__all__ = ["CommensurateTF", "check_alpha", "check_stable_poly", "stability_margin"]


def check_alpha(alpha: float, *, name: str = "alpha") -> float:
    """Return α as a float, or raise :class:`~fid.errors.SpecError` unless 0 < α ≤ 1.

    Parameters
    ----------
    alpha : float
        The commensurate order.
    name : str
        How the message names the quantity.

    Returns
    -------
    float
        ``alpha`` as a Python float.

    Raises
    ------
    SpecError
        ``alpha`` is not a number in (0, 1].
    """
    try:
        a = float(alpha)
    except (TypeError, ValueError):
        raise SpecError(f"{name} must be a number in (0, 1], got {alpha!r}") from None
    if not (math.isfinite(a) and 0.0 < a <= 1.0):
        raise SpecError(f"{name} must be in (0, 1], got {alpha}")
    return a


def _coeffs(values, name: str) -> np.ndarray:
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise SpecError(f"{name} coefficients must be numbers, got {values!r}") from None
    if arr.ndim != 1 or arr.size == 0:
        raise SpecError(f"{name} coefficients must be a non-empty list, got {values!r}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise SpecError(
            f"{name} coefficients must be finite, got {arr[bad[0]]} at position {bad[0] + 1}"
        )
    return arr


def stability_margin(poly, alpha: float) -> tuple[float, complex | None]:
    """Matignon margin of a polynomial in λ = s^α: min |arg λ_i| - απ/2 and the root attaining it.

    A positive margin means stable. A polynomial of degree 0 has margin +inf and no root.

    Parameters
    ----------
    poly : array_like
        Coefficients in powers of λ, highest first.
    alpha : float
        The commensurate order α.

    Returns
    -------
    margin : float
        min |arg λ_i| − απ/2 in rad (+inf for a constant polynomial).
    root : complex or None
        The root attaining it (None for a constant polynomial).
    """
    roots = np.roots(np.asarray(poly, dtype=float))
    if roots.size == 0:
        return math.inf, None
    args = np.abs(np.angle(roots))
    # a root at exactly 0 has arg 0: unstable (a pure fractional integrator)
    i = int(np.argmin(args))
    return float(args[i] - alpha * math.pi / 2), complex(roots[i])


def check_stable_poly(poly, alpha: float, what: str) -> None:
    """Raise :class:`UnstableError` unless every root of ``poly`` (in s^α) satisfies (5).

    Parameters
    ----------
    poly : array_like
        Coefficients in powers of λ = s^α, highest first.
    alpha : float
        The commensurate order α.
    what : str
        What the polynomial is, for the message ("denominator", "prefilter F(p^α)" …).

    Raises
    ------
    UnstableError
        A root λ has |arg λ| ≤ απ/2 (Matignon's criterion (5) fails).
    """
    margin, root = stability_margin(poly, alpha)
    if root is not None and not margin > 0:
        raise UnstableError(what, root, alpha)


@dataclass(frozen=True, eq=False)
class CommensurateTF:
    """G(s) = (b1 s^{(m-1)α} + … + bm) / (s^{nα} + a1 s^{(n-1)α} + … + an), eq. (1).

    Parameters
    ----------
    num, den : sequence of float
        Coefficients in powers of s^α, highest power first. ``den`` is normalised to monic.
        The model must be proper in s^α: ``len(num) ≤ len(den)``; ``len(num) == len(den)``
        (m = n + 1) is biproper, G = b1 + (N − b1·D)/D with the direct term b1
        (:attr:`direct`). Leading zeros of ``num`` are removed.
    alpha : float
        Commensurate order, 0 < α ≤ 1.

    Attributes
    ----------
    num, den : numpy.ndarray
        The normalised coefficients (read-only; ``den[0] == 1``).
    alpha : float
        The commensurate order.

    Raises
    ------
    SpecError
        α outside (0, 1], non-numeric or non-finite coefficients, a zero leading denominator
        coefficient, a denominator of degree 0, or a numerator degree above the denominator's.

    Examples
    --------
    >>> G = CommensurateTF([1, 2], [1, 5, 10], alpha=0.6)   # (s^0.6+2)/(s^1.2+5s^0.6+10)
    """

    num: np.ndarray
    den: np.ndarray
    alpha: float

    def __init__(self, num, den, alpha: float) -> None:
        alpha = check_alpha(alpha)
        num = _coeffs(num, "numerator")
        den = _coeffs(den, "denominator")
        nz = np.flatnonzero(num != 0)
        num = num[nz[0] :] if nz.size else np.zeros(1)
        if den[0] == 0:
            raise SpecError(f"denominator leading coefficient must be non-zero, got {den.tolist()}")
        if den.size < 2:
            raise SpecError(
                f"denominator must have degree ≥ 1 in s^α, got {den.size - 1} ({den.tolist()})"
            )
        if num.size > den.size:
            raise SpecError(
                "numerator degree must be at most the denominator degree (m ≤ n + 1, proper "
                f"in s^α), got numerator degree {num.size - 1} and denominator degree "
                f"{den.size - 1}"
            )
        lead = den[0]
        num, den = num / lead, den / lead
        num.setflags(write=False)
        den.setflags(write=False)
        object.__setattr__(self, "num", num)
        object.__setattr__(self, "den", den)
        object.__setattr__(self, "alpha", alpha)

    # -- structure -------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Denominator degree in s^α."""
        return self.den.size - 1

    @property
    def m(self) -> int:
        """Number of numerator coefficients (b1…bm), as in eq. (1)."""
        return self.num.size

    @property
    def biproper(self) -> bool:
        """The numerator has the denominator's degree (m = n + 1): a direct term."""
        return self.num.size == self.den.size

    @property
    def direct(self) -> float:
        """The direct term (feedthrough) D = G(∞) = b1 of a biproper model, else 0."""
        return float(self.num[0]) if self.biproper else 0.0

    def strictly_proper(self) -> np.ndarray:
        """The numerator of G − D over the same denominator, (N − D·den)/den: n coefficients
        (degree < n), highest power first (``num`` padded to n when already strictly proper)."""
        n = self.n
        if self.biproper:
            return self.num[1:] - self.num[0] * self.den[1:]
        out = np.zeros(n)
        out[n - self.num.size :] = self.num
        return out

    @property
    def a(self) -> np.ndarray:
        """a_p = [a1 … an] (3)."""
        return self.den[1:].copy()

    @property
    def b(self) -> np.ndarray:
        """b_p = [b1 … bm] (3)."""
        return self.num.copy()

    def poles(self) -> np.ndarray:
        """Roots of the denominator in λ = s^α."""
        return np.roots(self.den)

    # -- stability ---------------------------------------------------------------------------
    def stability_margin(self) -> float:
        """min |arg λ_i| - απ/2 over the denominator roots; > 0 means stable (Matignon, (5))."""
        return stability_margin(self.den, self.alpha)[0]

    def is_stable(self) -> bool:
        return self.stability_margin() > 0

    def check_stable(self, what: str = "denominator") -> CommensurateTF:
        """Return self, or raise :class:`~fid.errors.UnstableError` naming the offending root.

        Parameters
        ----------
        what : str, optional
            What the polynomial is called in the message.

        Returns
        -------
        CommensurateTF
            ``self``, so that ``CommensurateTF(...).check_stable()`` chains.

        Raises
        ------
        UnstableError
            The denominator violates Matignon's criterion (5).
        """
        check_stable_poly(self.den, self.alpha, what)
        return self

    # -- frequency domain -------------------------------------------------------------------
    def __call__(self, s) -> np.ndarray:
        """Evaluate G at complex s (principal branch of s^α)."""
        lam = np.power(np.asarray(s, dtype=complex), self.alpha)
        return np.polyval(self.num, lam) / np.polyval(self.den, lam)

    def freqresp(self, omega) -> np.ndarray:
        """G(jω) for ω ≥ 0.

        Parameters
        ----------
        omega : array_like
            Angular frequencies in rad/s.

        Returns
        -------
        numpy.ndarray
            The complex response, the shape of ``omega``.
        """
        return self(1j * np.asarray(omega, dtype=float))

    def dcgain(self) -> float:
        """G(0) = bm / an."""
        if self.den[-1] == 0:
            return math.inf
        return float(self.num[-1] / self.den[-1])

    def bandwidth(self) -> float:
        """The lowest ω at which |G(jω)| falls 3 dB below its low-frequency gain (rad/s).

        Found on a log grid and refined by bisection; models whose gain never falls by 3 dB
        within 1e-6…1e6 rad/s return the corner of the dominant pole, |λ|^{1/α}.
        """
        g0 = abs(self.dcgain())
        if not math.isfinite(g0) or g0 == 0:
            lam = self.poles()
            return float(np.max(np.abs(lam)) ** (1 / self.alpha))
        target = g0 / math.sqrt(2)
        w = np.logspace(-6, 6, 1201)
        mag = np.abs(self.freqresp(w))
        below = np.flatnonzero(mag < target)
        if below.size == 0 or below[0] == 0:
            lam = self.poles()
            return float(np.min(np.abs(lam)) ** (1 / self.alpha))
        lo, hi = w[below[0] - 1], w[below[0]]
        for _ in range(60):
            mid = math.sqrt(lo * hi)
            if abs(self.freqresp(mid)) < target:
                hi = mid
            else:
                lo = mid
        return float(math.sqrt(lo * hi))

    # -- presentation --------------------------------------------------------------------------
    def __repr__(self) -> str:
        return (
            f"CommensurateTF(num={self.num.tolist()}, den={self.den.tolist()}, "
            f"alpha={self.alpha:g})"
        )

    def __str__(self) -> str:
        return f"({_poly_str(self.num, self.alpha)}) / ({_poly_str(self.den, self.alpha)})"

    def __eq__(self, other) -> bool:
        return (
            isinstance(other, CommensurateTF)
            and self.alpha == other.alpha
            and np.array_equal(self.num, other.num)
            and np.array_equal(self.den, other.den)
        )

    __hash__ = None  # type: ignore[assignment]


def _poly_str(c: np.ndarray, alpha: float) -> str:
    deg = c.size - 1
    parts = []
    for i, ci in enumerate(c):
        p = (deg - i) * alpha
        if ci == 0:
            continue
        mono = "" if p == 0 else ("s" if p == 1 else f"s^{p:g}")
        coef = f"{ci:g}" if (mono == "" or ci != 1) else ""
        parts.append((coef + ("·" if coef and mono else "") + mono) or "1")
    return " + ".join(parts).replace("+ -", "- ") or "0"
