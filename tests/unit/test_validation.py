"""Residual whiteness / independence tests (fid.validation)."""

import json
import math

import numpy as np
import pytest
from scipy import signal, stats

from fid.errors import DataError, SpecError
from fid.validation import residual_test


def _ar1(pole, n, rng):
    return signal.lfilter([1.0], [1.0, -pole], rng.standard_normal(n))


def _direct(x, y, k):
    """Σ_t x(t+k) y(t) over the overlap, O(N) per lag."""
    n = len(x)
    return float(np.dot(x[k:], y[: n - k])) if k >= 0 else float(np.dot(x[: n + k], y[-k:]))


def test_fft_correlations_equal_direct_sums():
    rng = np.random.default_rng(1)
    N, M = 1000, 25
    e = _ar1(0.5, N, rng) + 0.7  # a mean, which the test must remove
    u = rng.standard_normal(N) ** 2  # non-zero mean, skewed
    r = residual_test(e, u, lags=M)
    ec, uc = e - e.mean(), u - u.mean()
    see, suu = _direct(ec, ec, 0), _direct(uc, uc, 0)
    auto = [_direct(ec, ec, k) / see for k in range(M + 1)]
    cross = [_direct(ec, uc, k) / math.sqrt(see * suu) for k in range(-M, M + 1)]
    np.testing.assert_allclose(r.auto, auto, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.cross, cross, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(r.auto_lags, np.arange(M + 1))
    np.testing.assert_array_equal(r.cross_lags, np.arange(-M, M + 1))
    assert r.auto[0] == 1.0
    # the cross bound: z·sqrt(max(Σ_{|k|<=M} ρ_ee(k) ρ_uu(k), 1) / N) over the shown lags,
    # never below the white-noise bound
    s = sum(_direct(ec, ec, k) * _direct(uc, uc, k) for k in range(-M, M + 1)) / (see * suu)
    s = max(s, 1.0)
    z = stats.norm.ppf(0.995)
    assert r.auto_bound == pytest.approx(z / math.sqrt(N), rel=1e-12)
    assert r.cross_bound == pytest.approx(z * math.sqrt(s / N), rel=1e-10)
    assert r.auto_bound == pytest.approx(2.576 / math.sqrt(N), rel=1e-4)
    # Bonferroni bounds on any single lag: z_{1 - 0.01/(2L)}, L = 25 resp. 51
    assert r.auto_peak_bound == pytest.approx(stats.norm.ppf(1 - 0.01 / 50) / math.sqrt(N))
    assert r.cross_peak_bound / r.cross_bound == pytest.approx(stats.norm.ppf(1 - 0.01 / 102) / z)
    # the binomial count rule at 99 %: 2 of 25 and 3 of 51 lags may fall outside
    assert (r.max_allowed_auto, r.max_allowed_cross) == (2, 3)
    assert r.auto_outside == int(np.sum(np.abs(np.array(auto[1:])) > r.auto_bound))
    assert r.cross_outside == int(np.sum(np.abs(np.array(cross)) > r.cross_bound))


def test_white_independent_residuals_pass_and_false_alarms_are_rare():
    rng = np.random.default_rng(7)
    r = residual_test(rng.standard_normal(5000) + 3.0, rng.standard_normal(5000))
    assert r.passed and r.white and r.independent, r.summary()
    assert r.summary().startswith("residuals white (") and "and independent of u (" in r.summary()
    # over 200 seeds the rule's false-alarm rate is 1 - binom.cdf(2, 25, 0.01) ≈ 0.2 %;
    # allow < 5 % (10 of 200) failing `white`, and likewise for `independent`
    not_white = not_indep = 0
    for seed in range(200):
        g = np.random.default_rng(1000 + seed)
        r = residual_test(g.standard_normal(5000), g.standard_normal(5000))
        not_white += not r.white
        not_indep += not r.independent
    assert not_white < 10 and not_indep < 10, (not_white, not_indep)


def test_coloured_residuals_are_not_white():
    for seed in range(5):
        rng = np.random.default_rng(seed)
        r = residual_test(_ar1(0.9, 5000, rng), rng.standard_normal(5000))
        assert not r.white and not r.passed
        assert r.auto[1] == pytest.approx(0.9, abs=0.05)  # ρ(1) of AR(1) is its pole
        assert r.auto_outside > r.max_allowed_auto
        assert "NOT white (" in r.summary() and "coloured" in r.summary()


def test_one_large_autocorrelation_lag_is_not_white():
    # MA(1) residuals e(t) = w(t) + 0.5·w(t-1): ρ(1) = 0.4 (≈ 28× the sd 1/sqrt(N)), ρ(k>1) = 0.
    # Too few lags are outside for the binomial count; the Bonferroni single-lag bound catches it.
    rng = np.random.default_rng(3)
    w = rng.standard_normal(5001)
    r = residual_test(w[1:] + 0.5 * w[:-1], rng.standard_normal(5000))
    assert r.auto[1] == pytest.approx(0.4, abs=0.05)
    assert r.auto_outside <= r.max_allowed_auto  # the count alone would call this white
    assert not r.white
    assert "NOT white (" in r.summary() and "; lag 1 at " in r.summary()


@pytest.mark.closed_loop  # shift −3 is feedback's signature
@pytest.mark.parametrize("shift", [3, -3])
def test_lagged_input_in_residuals_is_not_independent(shift):
    # shift = +3: e(t) = w(t) + 0.3·u(t-3), i.e. e lags u, so r_ue peaks at τ = +3
    rng = np.random.default_rng(11)
    N = 5000
    u, w = rng.standard_normal(N), rng.standard_normal(N)
    lagged = np.zeros(N)
    if shift > 0:
        lagged[shift:] = u[:-shift]
    else:
        lagged[:shift] = u[-shift:]
    r = residual_test(w + 0.3 * lagged, u)
    assert not r.independent and not r.passed
    assert r.cross_outside <= r.max_allowed_cross  # one peak: the count alone would pass it
    peak = int(r.cross_lags[np.argmax(np.abs(r.cross))])
    assert peak == shift
    # expected peak 0.3/sqrt(1.09) ≈ 0.287, sampling sd ≈ 1/sqrt(N) ≈ 0.014
    assert r.cross[r.cross_lags == shift][0] == pytest.approx(0.3 / math.sqrt(1.09), abs=0.05)
    assert f"NOT independent of u ({r.cross_outside} of 51; lag {shift:+d} at " in r.summary()
    assert r.summary().startswith("residuals white (") and " but NOT independent" in r.summary()
    # shift = −3: u(t) follows e(t − 3), which no causal open-loop misfit makes: feedback
    assert r.feedback is (shift < 0)
    if shift < 0:
        assert r.feedback_lag == shift and "looks closed-loop" in r.summary()
        assert "higher n/m" not in r.summary()
    else:
        assert "higher n/m" in r.summary() and "closed-loop" not in r.summary()


def test_coloured_input_with_white_residuals_stays_independent():
    ok = 0
    for seed in range(100):
        g = np.random.default_rng(2000 + seed)
        ok += residual_test(g.standard_normal(5000), _ar1(0.95, 5000, g)).independent
    assert ok >= 90, ok


def test_cross_bound_widens_when_both_are_coloured():
    # e ~ AR(1) 0.9 and u ~ AR(1) 0.95, independent: Σ ρ_ee ρ_uu = (1 + ab)/(1 - ab) ≈ 12.8,
    # so the cross bound is ≈ 3.6× the white one; with the naive z/sqrt(N) bound most seeds
    # would (wrongly) fail independence
    ok = naive_ok = 0
    for seed in range(100):
        g = np.random.default_rng(3000 + seed)
        r = residual_test(_ar1(0.9, 5000, g), _ar1(0.95, 5000, g))
        assert r.cross_bound / r.auto_bound == pytest.approx(math.sqrt(1.855 / 0.145), rel=0.3)
        ok += r.independent
        naive_ok += int(np.sum(np.abs(r.cross) > r.auto_bound)) <= r.max_allowed_cross
    assert ok >= 90 and naive_ok < 50, (ok, naive_ok)


@pytest.mark.parametrize(
    "e,u,kw,err,needle",
    [
        (np.ones(100), np.ones(99), {}, DataError, "equal length"),
        (np.arange(50.0), np.arange(50.0) ** 2, {}, DataError, "more samples than 2·lags = 50"),
        (np.r_[np.nan, np.arange(99.0)], np.arange(100.0), {}, DataError, "e contains NaN"),
        (np.arange(100.0), np.r_[np.arange(99.0), np.inf], {}, DataError, "u contains NaN or inf"),
        (np.full(100, 2.0), np.arange(100.0), {}, DataError, "residuals to vary; e is constant"),
        (np.arange(100.0), np.full(100, 2.0), {}, DataError, "input to vary; u is constant"),
        (np.ones((10, 10)), np.ones((10, 10)), {}, DataError, "1-D e and u"),
        (np.arange(100.0), np.arange(100.0), {"lags": 0}, SpecError, "lags must be a positive"),
        (np.arange(100.0), np.arange(100.0), {"lags": 2.5}, SpecError, "lags"),
        (np.arange(100.0), np.arange(100.0), {"lags": True}, SpecError, "lags"),
        (np.arange(100.0), np.arange(100.0), {"level": 1.0}, SpecError, "level must be in"),
        (np.arange(100.0), np.arange(100.0), {"level": 0.0}, SpecError, "level"),
        (np.arange(100.0), np.arange(100.0), {"level": math.nan}, SpecError, "level"),
    ],
)
def test_errors_name_the_quantity(e, u, kw, err, needle):
    with pytest.raises(err) as info:
        residual_test(e, u, **kw)
    assert needle in str(info.value)
    assert "\n" not in str(info.value)


def test_to_dict_is_plain_json():
    rng = np.random.default_rng(5)
    r = residual_test(_ar1(0.9, 2000, rng), rng.standard_normal(2000), lags=10)
    d = r.to_dict()
    text = json.dumps(d, allow_nan=False)
    assert json.loads(text) == d
    assert set(d) == {
        "lags", "level", "n_samples", "auto", "auto_bound", "auto_outside", "max_allowed_auto",
        "white", "cross_lags", "cross", "cross_bound", "cross_outside", "max_allowed_cross",
        "independent", "passed", "summary", "auto_peak_bound", "cross_peak_bound",
        "start_ratio", "start_transient", "input", "feedback", "feedback_lag", "feedback_peak",
        "feedback_ratio", "noise", "reference",
    }  # fmt: skip
    assert d["input"] == "u" and "independent of u" in d["summary"]
    scalars = [v for v in d.values() if not isinstance(v, list) and v is not None]
    assert all(type(v) in (int, float, bool, str) for v in scalars)
    assert d["noise"] is None  # the output error itself, no noise model
    assert all(type(v) is float for v in d["auto"] + d["cross"])
    assert all(type(v) is int for v in d["cross_lags"])
    assert (len(d["auto"]), len(d["cross"])) == (11, 21)
    assert d["passed"] is False and d["summary"] == r.summary()
    with pytest.raises(ValueError):  # the arrays are read-only, like the frozen dataclass
        r.auto[0] = 2.0


def test_quantiles_without_scipy_stats_match_scipy_stats():
    """validation.py uses scipy.special (0.4 s cheaper to import) for the quantiles of its
    rules; they must be scipy.stats's to the last integer (binomial) and to 1e-12 (normal, F):
    ndtri and fdtri are the very functions scipy.stats calls."""
    from scipy import special, stats

    from fid.validation import binom_ppf

    for n in range(1, 2000, 7):
        for level in (0.8, 0.9, 0.95, 0.975, 0.99, 0.995, 0.999):
            assert binom_ppf(level, n, 1 - level) == int(stats.binom.ppf(level, n, 1 - level))
    for q in (0.5, 0.975, 0.99995):
        assert abs(special.ndtri(q) - stats.norm.ppf(q)) <= 1e-12
    for k, m in ((1, 3), (250, 9000), (5000, 990000)):
        assert abs(special.fdtri(k, m, 0.999) - stats.f.ppf(0.999, k, m)) <= 1e-12


def test_direct_and_fft_correlations_agree(monkeypatch):
    # up to DIRECT_LAGS lags the correlations are dot products, beyond it FFTs: the same test
    # either way (round-off: 1e-12 of the correlations' scale)
    import fid.validation as v

    rng = np.random.default_rng(7)
    N = 5000
    e = _ar1(0.3, N, rng) + 0.2
    u = rng.standard_normal(N) ** 2
    direct = residual_test(e, u, lags=40)
    monkeypatch.setattr(v, "DIRECT_LAGS", 0)
    by_fft = residual_test(e, u, lags=40)
    np.testing.assert_allclose(direct.auto, by_fft.auto, rtol=0, atol=1e-12)
    np.testing.assert_allclose(direct.cross, by_fft.cross, rtol=0, atol=1e-12)
    assert direct.auto_bound == pytest.approx(by_fft.auto_bound, rel=1e-12)
    assert direct.cross_bound == pytest.approx(by_fft.cross_bound, rel=1e-12)
    assert (direct.white, direct.independent) == (by_fft.white, by_fft.independent)


def test_the_input_innovations_are_computed_once_per_read_only_input():
    # a fit tests every method's residuals against one u: its Burg fit is cached for a
    # read-only u (and views of it), and the verdict is the one computed afresh; a writable u
    # is never cached (it may change between calls)
    import fid.validation as v
    from fid.types import readonly

    rng = np.random.default_rng(8)
    u = readonly(np.cumsum(rng.standard_normal(4000)))
    e = rng.standard_normal(4000)
    v._INNOVATIONS.clear()
    first = residual_test(e, u)
    assert len(v._INNOVATIONS) == 1
    again = residual_test(e, u)
    assert again.feedback_peak == first.feedback_peak and len(v._INNOVATIONS) == 1
    fresh = residual_test(e, np.array(u))  # a writable copy: computed, not cached
    assert fresh.feedback_peak == pytest.approx(first.feedback_peak, rel=1e-12)
    assert len(v._INNOVATIONS) == 1
    tail = residual_test(e[1000:], u[1000:])
    v._INNOVATIONS.clear()
    assert residual_test(e[1000:], np.array(u[1000:])).feedback_peak == pytest.approx(
        tail.feedback_peak, rel=1e-12
    )
