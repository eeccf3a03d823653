"""The least-squares core of ls and nc-ls (fid.estimate._common.solve_ls): a blocked QR.

References: the solution and covariance in exact rational arithmetic are out of reach at
these sizes, so the oracle is numpy's SVD-based lstsq and inv(ΦᵀΦ) on well-conditioned
problems (both backward stable: agreement to ~100 ε·cond), and an exactly consistent system
(z = Φθ, no noise) whose solution is known.
"""

import numpy as np
import pytest

from fid.errors import IdentifiabilityError
from fid.estimate._common import QR_BLOCK, equilibrated_cond, solve_ls


def _problem(N, scales, seed=0, noise=1.0):
    rng = np.random.default_rng(seed)
    phi = rng.standard_normal((N, len(scales))) * np.asarray(scales)
    theta = np.arange(1.0, len(scales) + 1)
    return phi, theta, phi @ theta + noise * rng.standard_normal(N)


@pytest.mark.parametrize(
    "N", [5, 100, QR_BLOCK - 1, QR_BLOCK, QR_BLOCK + 1, 2 * QR_BLOCK + 3, 3 * QR_BLOCK + 37]
)
def test_solution_covariance_and_condition_match_the_svd(N):
    scales = [1.0, 10.0, 1e3, 1e-2]
    phi, _, z = _problem(N, scales)
    theta, resid, sigma2, cov, cond = solve_ls(phi, z, "test")
    ref = np.linalg.lstsq(phi, z, rcond=None)[0]
    # columns equilibrated: the relative error of θ_i·norm_i is ~ε·cond, cond ≤ ~10 here
    norms = np.linalg.norm(phi, axis=0)
    assert np.max(np.abs((theta - ref) * norms)) <= 1e-12 * np.linalg.norm(z)
    np.testing.assert_allclose(resid, z - phi @ ref, rtol=0, atol=1e-12 * np.abs(z).max())
    assert sigma2 == pytest.approx(float(resid @ resid) / (N - 4), rel=1e-14)
    np.testing.assert_allclose(cov, sigma2 * np.linalg.inv(phi.T @ phi), rtol=1e-10)
    s = np.linalg.svd(phi / norms, compute_uv=False)
    assert cond == pytest.approx((s[0] / s[-1]) ** 2, rel=1e-10)
    assert equilibrated_cond(phi) == pytest.approx(cond, rel=1e-12)


def test_a_consistent_system_is_solved_exactly_even_when_ill_conditioned():
    # nearly collinear columns: cond(ΦᵀΦ) ~ 1e10, below the 1e12 refusal; with z = Φθ the
    # backward-stable QR returns θ to ~ε·sqrt(cond) relative to θ's scale
    N = 3 * QR_BLOCK + 11
    rng = np.random.default_rng(3)
    x = rng.standard_normal(N)
    phi = np.column_stack([x, x + 1e-5 * rng.standard_normal(N), rng.standard_normal(N)])
    theta = np.array([2.0, -1.0, 0.5])
    est, resid, *_, cond = solve_ls(phi, phi @ theta, "test")
    assert 1e9 < cond < 1e12
    np.testing.assert_allclose(est, theta, rtol=0, atol=1e-9)
    assert np.abs(resid).max() <= 1e-13


def test_rank_deficiency_is_refused_with_its_condition_number():
    N = 2 * QR_BLOCK + 5
    phi, _, z = _problem(N, [1.0, 1.0])
    with pytest.raises(IdentifiabilityError, match="rank-deficient"):
        solve_ls(np.column_stack([phi, 3 * phi[:, 0]]), z, "test")
    with pytest.raises(IdentifiabilityError, match="rank-deficient"):
        solve_ls(np.column_stack([phi, np.zeros(N)]), z, "test")  # a zero column
    bad = phi.copy()
    bad[7, 1] = np.nan
    with pytest.raises(IdentifiabilityError, match="rank-deficient"):
        solve_ls(bad, z, "test")
    with pytest.raises(IdentifiabilityError, match="more samples than parameters"):
        solve_ls(phi[:2], z[:2], "test")


def test_column_blocks_solve_the_concatenated_problem():
    # nc-ls and rls pass [Φ, V̂] as two blocks (never concatenated): the same R, so the same
    # θ, cov and cond to round-off (the residual's sum runs block by block)
    N = 2 * QR_BLOCK + 101
    phi, _, z = _problem(N, [1.0, 10.0, 1e3, 1e-2, 3.0])
    whole = solve_ls(phi, z, "test")
    split = solve_ls([phi[:, :3], phi[:, 3:]], z, "test")
    for a, b in zip(whole, split, strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-14 * np.abs(z).max())
    assert equilibrated_cond([phi[:, :2], phi[:, 2:]]) == pytest.approx(whole[4], rel=1e-12)
