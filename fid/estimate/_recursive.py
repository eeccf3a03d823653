"""Recursive least squares with noise compensation, eq. (25), and its online exact filtering."""

from __future__ import annotations

import numpy as np

from ..errors import SpecError
from ..types import Filtered, RecursiveEstimate, handover
from ._common import equilibrated_cond, make_estimate, theta_names, to_physical
from ._online import LEAF, OnlineConvolver

__all__ = ["recursive_ls"]


def _kernel():
    from numba import njit

    @njit(cache=True, nogil=True)
    def rls_block(a, b, z, phi, hat, far, vhat, theta, P, lam, traj, pdiag, vcols, noise):
        """Samples a…b-1 of (25); hat[l] is the v̂ filter kernel at lag l (< leaf)."""
        N, k0 = phi.shape
        nc = vcols.shape[1]
        p = theta.size
        f = np.empty(p)
        Pf = np.empty(p)
        for k in range(a, b):
            for i in range(k0):
                f[i] = phi[k, i]
            if noise:
                for c in range(nc):
                    acc = far[k, c]
                    for j in range(a, k + 1):
                        acc += hat[k - j, c] * vhat[j]
                    vcols[k, c] = acc
                    f[k0 + c] = acc
            # K = Pφ/(λ + φᵀPφ); θ += K ε; P = (P - K (Pφ)ᵀ)/λ
            denom = lam
            for i in range(p):
                s = 0.0
                for j in range(p):
                    s += P[i, j] * f[j]
                Pf[i] = s
                denom += f[i] * s
            pred = 0.0
            for i in range(p):
                pred += f[i] * theta[i]
            eps = z[k] - pred
            for i in range(p):
                theta[i] += Pf[i] / denom * eps
            for i in range(p):
                for j in range(p):
                    P[i, j] = (P[i, j] - Pf[i] * Pf[j] / denom) / lam
            for i in range(p):
                traj[k, i] = theta[i]
                pdiag[k, i] = P[i, i]
            # (25): v̂(t_{k+1}) = z(t_k) - φ̂ᵀ(t_k) θ̂(t_k), known before sample k+1 needs it
            if k + 1 < N:
                post = 0.0
                for i in range(p):
                    post += f[i] * theta[i]
                vhat[k + 1] = z[k] - post

    return rls_block


_RLS = None


def recursive_ls(
    f: Filtered,
    *,
    theta0=0.1,
    p0: float = 1e4,
    v0: float = 0.0,
    forgetting: float = 1.0,
    noise: bool = True,
) -> RecursiveEstimate:
    """Recursive least squares (25) with the noise estimate v̂ filtered online.

    Parameters
    ----------
    f : Filtered
    theta0 : float or array (p,)
        θ̂(t_1); a scalar fills every entry (the paper's example: 0.1).
    p0 : float
        P(t_1) = p0·I (the paper: 1e4).
    v0 : float
        v̂(t_1) (the paper's example: 0.01).
    forgetting : float
        λ in (0, 1]; 1 is no forgetting.
    noise : bool
        Include the noise columns p^{kα}v̂/F (the paper's (22)); False gives plain RLS.

    Notes
    -----
    v̂ is linear between samples; its filtered value at t_k is Σ_{j≤k} v̂_j H(t_k - t_j) (H the
    hat response), which needs only v̂ up to t_k — known, since (25) gives v̂(t_k) at t_{k-1}.
    The columns are computed online by :class:`OnlineConvolver`; filtering the final v̂ offline
    reproduces them to FFT round-off.
    """
    global _RLS
    if not (0 < forgetting <= 1):
        raise SpecError(f"forgetting factor must be in (0, 1], got {forgetting}")
    if not (p0 > 0 and np.isfinite(p0)):
        raise SpecError(f"p0 must be a positive number, got {p0}")
    phi = np.ascontiguousarray(f.regressors)
    z = np.ascontiguousarray(f.target, dtype=float)
    N, k0 = phi.shape
    n = f.structure.n
    p = k0 + (n if noise else 0)
    th = np.full(p, float(theta0)) if np.ndim(theta0) == 0 else np.array(theta0, dtype=float)
    if th.size != p:
        raise SpecError(
            f"theta0 must have {p} entries (θ of {', '.join(theta_names(f, noise))}), got {th.size}"
        )
    P = np.eye(p) * float(p0)
    hat = np.ascontiguousarray(f.noise_hat)
    conv = OnlineConvolver(hat)
    if noise:
        conv.far += float(v0) * np.asarray(f.noise_hat_first)  # v̂(t_1) is known from the start
    vhat = np.zeros(N)
    vhat[0] = v0
    traj = np.empty((N, p))
    pdiag = np.empty((N, p))
    vcols = np.zeros((N, n))
    if _RLS is None:
        _RLS = _kernel()
    head = (
        np.ascontiguousarray(hat[:LEAF]) if N >= LEAF else np.vstack([hat, np.zeros((LEAF - N, n))])
    )
    for a in range(0, N, LEAF):
        b = min(a + LEAF, N)
        _RLS(
            a, b, z, phi, head, conv.far, vhat, th, P, float(forgetting), traj, pdiag, vcols, noise
        )
        if noise:
            conv.advance(vhat, b)
    # [Φ, V̂] as two column blocks, never concatenated (48 MB at 1e6)
    resid = z - phi @ th[:k0] - (vcols @ th[k0:] if noise else 0.0)
    sigma2 = float(resid @ resid / max(N - p, 1))
    cov = sigma2 * P
    cond = equilibrated_cond([phi, vcols] if noise else phi)
    # the trajectories are handed over to the result as they are (no read-only copies); c is
    # a view of the frozen θ̂ trajectory
    ta, tb, tc = to_physical(f, handover(traj))
    final = make_estimate(f, "rls", th, handover(resid), sigma2, cov, cond, noise)
    return RecursiveEstimate(
        final=final,
        trajectory=traj,
        trajectory_ab=handover(np.hstack([ta, tb])),
        trajectory_c=tc,
        p_diag=handover(pdiag),
        v_hat=handover(vhat),
        noise_cols=handover(vcols) if noise else None,
        forgetting=float(forgetting),
    )
