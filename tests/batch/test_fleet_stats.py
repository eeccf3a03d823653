"""The fleet statistics against their definitions: Holm's adjustment by brute force, the outlier
test's family-wise false-alarm rate on fleets drawn from the stated model, its power on a shifted
log, and the drift test on a series with and without a trend."""

import itertools

import numpy as np
import pytest

from fid.batch._fleet import _pool, fleet_statistics, holm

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
