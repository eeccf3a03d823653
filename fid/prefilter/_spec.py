"""Parsing and checking prefilter specifications (``svf:4,4``, ``gpmf:omega=2,kappa=2``)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import SpecError
from ..fractional import check_stable_poly
from ..types import FilterSpec

__all__ = ["parse_filter", "check_filter", "default_omega"]

#: gpmf's largest order κ, the largest ω, and the largest coefficient of F(p^α) = (p^α + ω)^κ
#: or of the given svf polynomial: beyond them the filtered regressors overflow or are noise
MAX_KAPPA, MAX_OMEGA, MAX_COEFFICIENT = 20, 1e9, 1e100
_FORMS = "svf:F1,..,Fn | svf:omega=W | gpmf:omega=W,kappa=K | auto | svf | gpmf"


def parse_filter(text: str) -> FilterSpec | str:
    """Parse a prefilter string; returns ``"auto"``, ``"svf"`` or ``"gpmf"`` unresolved
    (ω chosen from the data, see :func:`default_omega`) or a :class:`FilterSpec`.

    Parameters
    ----------
    text : str
        ``svf:F1,..,Fn`` (the coefficients of F below its leading 1), ``svf:omega=W``
        ((p^α+W)^n), ``gpmf:omega=W[,kappa=K]``, ``auto``, ``svf`` or ``gpmf``.

    Returns
    -------
    FilterSpec or str
        The filter (gpmf without κ has ``kappa=-1``, filled in by :func:`check_filter`), or
        the unresolved name.

    Raises
    ------
    SpecError
        A malformed string, a non-numeric or non-finite coefficient, ω ≤ 0, or κ for svf.
    """
    text = str(text).strip()
    if text in ("auto", "svf", "gpmf"):
        return text
    kind, sep, rest = text.partition(":")
    if kind not in ("svf", "gpmf") or not sep or not rest:
        raise SpecError(f"prefilter must be {_FORMS}, got {text!r}")
    if "=" not in rest:
        if kind != "svf":
            raise SpecError(f"gpmf takes omega=W,kappa=K, got {text!r}")
        try:
            coeffs = tuple(float(c) for c in rest.split(","))
        except ValueError:
            raise SpecError(f"svf coefficients must be numbers, got {rest!r}") from None
        if not all(math.isfinite(c) for c in coeffs):
            raise SpecError(f"svf coefficients must be finite, got {rest!r}")
        return FilterSpec("svf", coefficients=coeffs)
    fields = {}
    for part in rest.split(","):
        key, eq, val = part.partition("=")
        key = key.strip()
        if not eq or key not in ("omega", "kappa"):
            raise SpecError(f"prefilter field must be omega=… or kappa=…, got {part!r} in {text!r}")
        fields[key] = val.strip()
    if "omega" not in fields:
        raise SpecError(f"prefilter {text!r} needs omega=W")
    try:
        omega = float(fields["omega"])
    except ValueError:
        raise SpecError(f"prefilter omega must be a number, got {fields['omega']!r}") from None
    if not (math.isfinite(omega) and omega > 0):
        raise SpecError(f"prefilter omega must be > 0 (root -omega), got {omega:g}")
    if omega > MAX_OMEGA:
        raise SpecError(f"prefilter omega must be at most {MAX_OMEGA:g}, got {omega:g}")
    kappa = None
    if "kappa" in fields:
        if kind == "svf":
            raise SpecError("kappa applies to gpmf only (svf:omega=W has order n)")
        try:
            kappa = int(fields["kappa"])
        except ValueError:
            raise SpecError(f"kappa must be an integer, got {fields['kappa']!r}") from None
        if not 1 <= kappa <= MAX_KAPPA:
            raise SpecError(f"kappa must be an integer from n to {MAX_KAPPA}, got {kappa}")
    elif kind == "gpmf":
        kappa = -1  # κ = n, filled in by check_filter
    return FilterSpec(kind, omega=omega, kappa=kappa)


def check_filter(spec: FilterSpec, n: int, alpha: float) -> FilterSpec:
    """Fill κ = n when omitted; check the degree (svf: n; gpmf: κ ≥ n) and stability.

    Parameters
    ----------
    spec : FilterSpec
        The filter to check.
    n : int
        The model's denominator degree.
    alpha : float
        The commensurate order (stability is Matignon's criterion at this α).

    Returns
    -------
    FilterSpec
        The filter with κ filled in.

    Raises
    ------
    SpecError
        The degree does not fit n; :class:`~fid.errors.UnstableError` (a SpecError) when the
        filter polynomial is not stable.
    """
    if spec.kind == "gpmf":
        kappa = n if spec.kappa in (None, -1) else spec.kappa
        if kappa < n:
            raise SpecError(f"gpmf needs kappa ≥ n={n}, got kappa={kappa}")
        spec = FilterSpec("gpmf", omega=spec.omega, kappa=kappa)
    elif spec.coefficients is not None and len(spec.coefficients) != n:
        raise SpecError(
            f"svf filter F(p^α) must have degree n={n} (n coefficients f1..fn), "
            f"got {len(spec.coefficients)}"
        )
    what = "prefilter F(p^α)" if spec.kind == "svf" else "prefilter H(p^α)"
    den = np.asarray(spec.denominator(n), dtype=float)
    big = float(np.max(np.abs(den)))
    if not big <= MAX_COEFFICIENT:  # also NaN/inf
        raise SpecError(
            f"{what} has a coefficient of {big:.3g}; at most {MAX_COEFFICIENT:g} keeps the "
            "filtered regressors finite (lower omega or kappa)"
        )
    check_stable_poly(den, alpha, what)
    return spec


def default_omega(y: np.ndarray, dt: float, alpha: float) -> tuple[float, float]:
    """The default filter root ω from the data's bandwidth.

    ω_y is the frequency below which 25 % of the power of (y - mean y) lies (Welch periodogram);
    the filter's corner |s^α| = ω is put there: ω = ω_y^α. A low corner keeps the noise that
    enters the regressors — the source of LS bias — small: on the sample data LS is off by 2 %
    with this rule, 4.4 % with the paper's ω = 2 and 24 % with ω = 4 (docs/method.md).

    Parameters
    ----------
    y : array_like
        The output, uniformly sampled.
    dt : float
        Its sample interval in s.
    alpha : float
        The commensurate order.

    Returns
    -------
    omega : float
        The filter root ω = ω_y^α.
    w_y : float
        ω_y in rad/s.

    Raises
    ------
    SpecError
        y is constant.
    """
    from ..spectra import welch_densities

    y = np.asarray(y, dtype=float)
    nper = int(min(y.size, max(256, 2 ** int(np.log2(max(y.size // 8, 1))))))
    f, p = welch_densities([y - y.mean()], 1.0 / dt, nper)
    c = np.cumsum(p)
    if not c[-1] > 0:
        raise SpecError("output y is constant: nothing to identify (cannot choose a prefilter)")
    k = int(np.searchsorted(c, 0.25 * c[-1]))
    w_y = float(2 * math.pi * max(f[min(k, f.size - 1)], f[1]))
    return w_y**alpha, w_y
