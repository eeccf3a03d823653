"""fid.prefilter._spec: the prefilter strings, their checks, and the default ω."""

import math

import numpy as np
import pytest

from fid.errors import SpecError
from fid.prefilter._spec import check_filter, default_omega, parse_filter
from fid.types import FilterSpec


def test_parse_the_documented_forms():
    assert parse_filter(" auto ") == "auto" and parse_filter("svf") == "svf"
    assert parse_filter("gpmf") == "gpmf"
    assert parse_filter("svf:4,4") == FilterSpec("svf", coefficients=(4.0, 4.0))
    f = parse_filter("svf:omega=2")
    assert (f.kind, f.omega, f.kappa) == ("svf", 2.0, None)
    f = parse_filter("gpmf:omega=2,kappa=3")
    assert (f.kind, f.omega, f.kappa) == ("gpmf", 2.0, 3)
    assert parse_filter("gpmf:omega=1.5").kappa == -1  # κ = n, filled in by check_filter


@pytest.mark.parametrize(
    "text,needle",
    [
        ("bogus", "prefilter must be svf:F1,..,Fn | svf:omega=W"),
        ("svf:", "prefilter must be"),
        ("gpmf:4,4", "gpmf takes omega=W,kappa=K"),
        ("svf:4,x", "svf coefficients must be numbers, got '4,x'"),
        ("svf:4,inf", "svf coefficients must be finite"),
        ("svf:rho=2", "prefilter field must be omega=… or kappa=…, got 'rho=2'"),
        ("gpmf:kappa=2", "needs omega=W"),
        ("svf:omega=fast", "prefilter omega must be a number, got 'fast'"),
        ("svf:omega=-2", "prefilter omega must be > 0 (root -omega), got -2"),
        ("svf:omega=2,kappa=2", "kappa applies to gpmf only"),
        ("gpmf:omega=2,kappa=two", "kappa must be an integer, got 'two'"),
    ],
)
def test_parse_errors_name_what_is_wrong(text, needle):
    with pytest.raises(SpecError) as exc:
        parse_filter(text)
    assert needle in str(exc.value)


def test_check_filter_degree_kappa_and_stability():
    assert check_filter(parse_filter("gpmf:omega=2"), 2, 0.6).kappa == 2
    assert check_filter(parse_filter("gpmf:omega=2,kappa=4"), 2, 0.6).kappa == 4
    with pytest.raises(SpecError, match="gpmf needs kappa ≥ n=2, got kappa=1"):
        check_filter(parse_filter("gpmf:omega=2,kappa=1"), 2, 0.6)
    with pytest.raises(SpecError, match="must have degree n=2 .* got 1"):
        check_filter(parse_filter("svf:4"), 2, 0.6)
    ok = parse_filter("svf:4,4")
    assert check_filter(ok, 2, 0.6) == ok
    # s^2α - 0.5 s^α + 4: roots λ = 0.25 ± 1.98j, |arg λ| = 1.45 rad; stable iff > απ/2
    f = parse_filter("svf:-0.5,4")
    assert check_filter(f, 2, 0.9) == f  # απ/2 = 1.41
    with pytest.raises(SpecError, match="prefilter F\\(p\\^α\\) is not stable"):
        check_filter(f, 2, 0.99)  # απ/2 = 1.56


def test_default_omega_puts_the_corner_at_the_quarter_power_frequency():
    # a pure tone at 2 rad/s: all power there, so ω_y ≈ 2 rad/s (to the Welch bin width
    # 2π·fs/nperseg = 2π·100/1024 ≈ 0.6 rad/s) and ω = ω_y^α
    dt = 0.01
    t = dt * np.arange(20_000)
    omega, w_y = default_omega(np.sin(2.0 * t) + 3.0, dt, 0.6)
    assert abs(w_y - 2.0) <= 2 * math.pi * 100 / 1024
    assert omega == pytest.approx(w_y**0.6)
    with pytest.raises(SpecError, match="output y is constant"):
        default_omega(np.full(1000, 2.0), dt, 0.6)
