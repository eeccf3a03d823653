"""The fleet statistics against their definitions: Holm's adjustment by brute force, the outlier
test's family-wise false-alarm rate on fleets drawn from the stated model, its power on a shifted
log, and the drift test on a series with and without a trend."""

import itertools

import numpy as np
import pytest

from fid.fleet._stats import _pool, fleet_statistics, holm

P = 3
NAMES = ("a1", "a2", "b1")


def _fleet(rng, n=30, tau=0.5, corr=0.6):
    """n logs of the model θ_i = μ + δ_i + ε_i, δ ~ N(0, τ²I), ε ~ N(0, C_i) with correlated
    C_i of varying size."""
    base = np.full((P, P), corr) + (1 - corr) * np.eye(P)
    covs = [base * rng.uniform(0.5, 2.0) for _ in range(n)]
    mu = np.array([5.0, 10.0, 1.0])
    theta = [
        mu + tau * rng.standard_normal(P) + rng.multivariate_normal(np.zeros(P), c) for c in covs
    ]
    return np.array(theta), np.array(covs)


def test_holm_matches_its_definition():
    # adjusted p_(j) = max over i ≤ j of min(1, (m − i + 1) p_(i)), ranks from 1
    rng = np.random.default_rng(1)
    for m in (1, 2, 5, 8):
        p = rng.uniform(0, 0.2, m)
        order = np.argsort(p)
        want = np.empty(m)
        for j in range(m):
            want[order[j]] = max(min(1.0, (m - i) * p[order[i]]) for i in range(j + 1))
        np.testing.assert_allclose(holm(p), want, rtol=0, atol=0)
    # Holm rejects every hypothesis Bonferroni rejects
    for p in itertools.product([0.001, 0.004, 0.02, 0.3], repeat=3):
        assert np.all((holm(p) < 0.01) >= (np.array(p) * 3 < 0.01))


def test_pooled_estimate_is_the_gls_mean_and_t_absorbs_the_spread():
    rng = np.random.default_rng(2)
    theta, covs = _fleet(rng, n=400, tau=1.0)
    mu, t, var_mu, _ = _pool(theta, covs)
    # T = sample covariance − mean C estimates τ²I = I: 400 logs, sampling error of a
    # variance ~ sqrt(2/400)·(1 + 1.25) ≈ 0.16 on the diagonal; 0.35 is > 2 of those
    np.testing.assert_allclose(np.diag(t), 1.0, atol=0.35)
    assert np.all(np.linalg.eigvalsh(t) >= -1e-12)
    # the pooled mean is within 4 of its own standard errors of μ
    assert np.all(np.abs(mu - [5.0, 10.0, 1.0]) < 4 * np.sqrt(np.diag(var_mu)))


def test_false_alarm_rate_of_the_outlier_test_is_at_most_the_stated_rate():
    # 300 fleets from the null model at a stated family-wise rate of 0.1: the fraction with
    # any log flagged must not exceed 0.1 beyond sampling error (3σ of a binomial(300, 0.1):
    # 0.052). A test that ignored T or the pooled estimate's variance would flag far more.
    rng = np.random.default_rng(3)
    alarms = 0
    for _ in range(300):
        theta, covs = _fleet(rng, n=20)
        res = fleet_statistics(theta, covs, names=NAMES, false_alarm=0.1)
        alarms += bool(res.outlier.any())
    assert alarms / 300 <= 0.1 + 0.052, alarms


def test_a_shifted_log_is_flagged_with_the_parameter_that_moved():
    rng = np.random.default_rng(4)
    theta, covs = _fleet(rng, n=30, tau=0.3)
    k = 7
    theta[k, 1] += 10 * np.sqrt(covs[k][1, 1] + 0.09)  # a2 by 10 of its total std
    res = fleet_statistics(theta, covs, names=NAMES, false_alarm=0.01)
    assert np.flatnonzero(res.outlier).tolist() == [k]
    assert res.moved[k] == ("a2",)
    assert res.outlier_p[k] < 1e-6
    assert res.z_bound == pytest.approx(2.9352, abs=1e-4)  # Φ⁻¹(1 − 0.01/(2·3))


def test_logs_without_an_estimate_are_not_tested():
    rng = np.random.default_rng(5)
    theta, covs = _fleet(rng, n=10)
    values, cs = list(theta), list(covs)
    values[3] = None
    cs[5] = np.full((P, P), np.nan)
    res = fleet_statistics(values, cs, names=NAMES)
    assert not res.tested[3] and not res.tested[5] and res.tested.sum() == 8
    assert np.isnan(res.outlier_p[3]) and not res.outlier[3]


def test_drift_within_a_unit_is_found_and_a_flat_unit_is_not():
    rng = np.random.default_rng(6)
    n_per = 8
    t = np.arange(n_per) * 86400.0
    theta, covs, units, times = [], [], [], []
    for unit, slope in (("A", 0.0), ("B", 0.0), ("D", 1.5)):  # D: a1 rises 1.5 std a day
        off = 0.5 * rng.standard_normal(P)
        for j in range(n_per):
            c = np.eye(P) * 0.01
            v = np.array([5.0, 10.0, 1.0]) + off + rng.multivariate_normal(np.zeros(P), c)
            v[0] += slope * 0.1 * j
            theta.append(v), covs.append(c), units.append(unit), times.append(t[j])
    res = fleet_statistics(theta, covs, names=NAMES, times=times, units=units)
    assert res.series["D"]["drift"] and res.series["D"]["params"] == ("a1",)
    assert not res.series["A"]["drift"] and not res.series["B"]["drift"]
    # the slope, per second: 0.15 a day, within 4 of its standard errors
    s = res.series["D"]
    assert abs(s["slope"][0] - 0.15 / 86400) < 4 * s["slope_std"][0]
    assert res.drift.tolist() == [u == "D" for u in units]


def test_false_alarm_rate_of_the_drift_test():
    # 300 fleets of 5 units × 6 logs, no trend, stated rate 0.1 (Bonferroni over 3 parameters
    # and 5 series: conservative); at most 0.1 + 3σ of a binomial(300, 0.1)
    rng = np.random.default_rng(7)
    alarms = 0
    for _ in range(300):
        theta, covs = _fleet(rng, n=30, tau=0.3)
        units = [f"U{i // 6}" for i in range(30)]
        times = [float(i % 6) for i in range(30)]
        res = fleet_statistics(theta, covs, names=NAMES, times=times, units=units, false_alarm=0.1)
        alarms += bool(res.drift.any())
    assert alarms / 300 <= 0.1 + 0.052, alarms


def test_bad_false_alarm_rate_is_refused():
    with pytest.raises(ValueError, match="false-alarm rate must be in"):
        fleet_statistics([[1.0]], [[[1.0]]], names=["a1"], false_alarm=1.5)


# The issue-20 fleet: the paper's plant, 60 s logs at dt 0.01 with noise 0.01, fitted by srivc:
# standard errors and correlations of (a1, a2, b1, b2) as one such fit reports them
# (std_a2 ≈ 0.18; a2 and b2 correlate at 0.999)
_CORR = np.array([[1, 0.869, -0.367, 0.886], [0.869, 1, -0.756, 0.999],
                  [-0.367, -0.756, 1, -0.74], [0.886, 0.999, -0.74, 1]])  # fmt: skip
_STD = np.array([0.0218, 0.182, 0.00212, 0.0402])
_C = _CORR * np.outer(_STD, _STD)
_w, _v = np.linalg.eigh(_C)
_C = (_v * np.maximum(_w, 1e-9 * _w.max())) @ _v.T  # positive definite after rounding
NAMES4 = ("a1", "a2", "b1", "b2")


def _issue_fleet(rng, n=30, spread=0.1, shifts=()):
    """n logs: θ_i = μ + δ_i + ε_i, δ_i the unit's a2 offset (std ``spread``, 1 % of a2 by
    default), ε_i ~ N(0, C_i) with C_i the srivc covariance above scaled by 0.7…1.4;
    ``shifts`` (log, parameter index, shift) moves a unit."""
    covs = np.array([_C * rng.uniform(0.7, 1.4) for _ in range(n)])
    mu = np.array([5.0, 10.0, 1.0, 2.0])
    unit = [np.r_[0, spread * rng.standard_normal(), 0, 0] for _ in covs]
    noise = [rng.multivariate_normal(np.zeros(4), c) for c in covs]
    theta = mu + np.array(unit) + np.array(noise)
    for i, k, d in shifts:
        theta[i, k] += d
    return theta, covs


@pytest.mark.parametrize("spread", [0.1, 0.0])
def test_three_shifted_units_of_thirty_are_flagged_at_every_seed(spread):
    # the issue's case (10 % contamination): a2 + 2 on 3 of 30 units, ~9σ from the rest. From
    # every log, the three inflated the DerSimonian–Laird T̂ and masked each other (p 0.88,
    # 0.10, 0.50 in fid batch; 0 or 1 of 3 flagged at these seeds); the median/MAD start
    # flags all three at each of 12 seeds, and no other log (at a 1 % family-wise rate the
    # 12 fleets expect 0.12 false flags; these seeds have none)
    out = [4, 13, 22]
    for seed in range(12):
        theta, covs = _issue_fleet(np.random.default_rng(seed), spread=spread,
                                   shifts=[(i, 1, 2.0) for i in out])  # fmt: skip
        res = fleet_statistics(theta, covs, names=NAMES4, false_alarm=0.01)
        assert np.flatnonzero(res.outlier).tolist() == out, seed
        assert all("a2" in res.moved[i] for i in out), (seed, [res.moved[i] for i in out])


@pytest.mark.parametrize("spread", [0.1, 0.0])
def test_twenty_percent_contamination_in_several_parameters_is_flagged(spread):
    # 6 of 30 units moved by 10 total standard deviations (estimate and unit spread), in a1,
    # a2, b1 and b2, up and down: each flagged, at each of 12 seeds, and no other log
    out = [(2, 0, 10), (7, 1, -10), (11, 2, 10), (16, 3, -10), (21, 1, 10), (27, 0, -10)]
    for seed in range(12):
        rng = np.random.default_rng(100 + seed)
        total = np.sqrt(np.diag(_C) + np.r_[0, spread**2, 0, 0])
        shifts = [(i, k, s * total[k]) for i, k, s in out]
        theta, covs = _issue_fleet(rng, spread=spread, shifts=shifts)
        res = fleet_statistics(theta, covs, names=NAMES4, false_alarm=0.01)
        assert np.flatnonzero(res.outlier).tolist() == [i for i, _, _ in out], seed


@pytest.mark.parametrize("spread, contaminated", [(0.0, False), (0.1, True)])
def test_false_alarm_rate_with_the_robust_start(spread, contaminated):
    # 200 fleets of 30 at a stated family-wise rate of 0.1: the fraction with an in-family log
    # flagged stays within 0.1 + 3σ of a binomial(200, 0.1) (0.064), with no outlier and no
    # unit spread, and with 20 % of the units shifted by 10 total standard deviations and the
    # spread (the robust start must not leave good logs out of the reference so that their own
    # tests run hot; the clean fleet with a spread is test_false_alarm_rate_of_the_outlier_…)
    rng = np.random.default_rng(7 + 10 * int(contaminated) + int(100 * spread))
    out = [2, 7, 11, 16, 21, 27] if contaminated else []
    alarms = 0
    for _ in range(200):
        total = np.sqrt(_C[1, 1] + spread**2)
        theta, covs = _issue_fleet(rng, spread=spread, shifts=[(i, 1, 10 * total) for i in out])
        res = fleet_statistics(theta, covs, names=NAMES4, false_alarm=0.1)
        clean = np.delete(res.outlier, out)
        alarms += bool(clean.any())
        assert res.outlier[out].all()
    assert alarms / 200 <= 0.1 + 0.064, alarms


def test_the_robust_start_leaves_out_the_far_logs_only():
    from fid.fleet._stats import robust_start

    theta, covs = _issue_fleet(np.random.default_rng(9), shifts=[(3, 1, 2.0), (8, 3, -0.5)])
    out = robust_start(theta, covs)
    assert out[3] and out[8] and out.sum() == 2
    # identical estimates: the MAD is 0, the scale the logs' own standard error
    same = np.tile(theta[:1], (10, 1))
    same[4, 0] += 10 * _STD[0]
    assert np.flatnonzero(robust_start(same, covs[:10])).tolist() == [4]
