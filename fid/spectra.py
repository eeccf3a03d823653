"""Welch spectral densities, several signals from one set of segment FFTs; Burg's AR models.

``scipy.signal.welch`` and ``csd`` compute the same thing, but importing scipy.signal pulls in
scipy.stats (~0.5 s, a twentieth of a 1e6-sample fit), and ``welch(u)``, ``welch(y)``,
``csd(u, y)`` transform u and y twice each. Here every signal is segmented and transformed
once and every density is formed from those transforms. The estimator is scipy's defaults to
the last bits (tested to 1e-13 relative): periodic Hann window, 50 % overlap, the mean of each
segment removed, one-sided densities in units²/Hz, averaged over the segments.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["burg", "burg_by_bic", "welch_densities"]


def welch_densities(signals, fs: float, nperseg: int, pairs=()) -> tuple[np.ndarray, ...]:
    """One-sided Welch densities of ``signals`` and the cross densities of ``pairs``.

    Parameters
    ----------
    signals : sequence of array_like, each shape (N,)
        The signals, all of one length.
    fs : float
        Sampling rate, Hz.
    nperseg : int
        Segment length (clipped to N, as scipy does).
    pairs : sequence of (i, j)
        Cross densities S_ij = mean(conj(X_i)·X_j) to return, in this order.

    Returns
    -------
    tuple of ndarray
        f (Hz, shape (nperseg//2 + 1,)), then S_ii for every signal (real), then S_ij for every
        pair (complex).
    """
    x = np.stack([np.asarray(s, dtype=float) for s in signals])
    N = x.shape[1]
    nper = int(min(nperseg, N))
    step = nper - nper // 2
    nseg = (N - nper) // step + 1
    # the periodic Hann window, as scipy.signal.get_window("hann", nper)
    win = 0.5 - 0.5 * np.cos(2 * math.pi * np.arange(nper) / nper) if nper > 1 else np.ones(1)
    seg = np.lib.stride_tricks.sliding_window_view(x, nper, axis=1)[
        :, : (nseg - 1) * step + 1 : step
    ]
    seg = seg - seg.mean(axis=2, keepdims=True)
    seg *= win
    from scipy import fft

    X = fft.rfft(seg, axis=2)
    del seg
    scale = 1.0 / (fs * float(np.sum(win * win)))
    one_sided = slice(1, None) if nper % 2 else slice(1, -1)  # 0 and Nyquist counted once
    out = []
    for Xi in X:
        p = (Xi.real**2 + Xi.imag**2).mean(axis=0) * scale
        p[one_sided] *= 2
        out.append(p)
    for i, j in pairs:
        p = (np.conj(X[i]) * X[j]).mean(axis=0) * scale
        p[one_sided] *= 2
        out.append(p)
    return (np.fft.rfftfreq(nper, 1.0 / fs), *out)


def burg(x: np.ndarray, pmax: int) -> list[tuple[np.ndarray, float]]:
    """AR models of x of every order up to ``pmax`` by Burg's recursion.

    Each order's reflection coefficient minimises the sum of the forward and backward
    prediction errors, so every D_p is stable (|k| ≤ 1) and, unlike Yule–Walker's, nearly
    unbiased for poles close to the unit circle. O(N) per order.

    Parameters
    ----------
    x : numpy.ndarray
        The series, 1-D (its mean removed by the caller).
    pmax : int
        The largest order.

    Returns
    -------
    list of (numpy.ndarray, float)
        (D_p = [1, d1 … d_p], the prediction-error power E_p) for p = 0, 1 …; shorter than
        ``pmax`` + 1 where the errors vanish (a series an AR model predicts exactly).
    """
    N = x.size
    E = float(x @ x) / N
    a = np.array([1.0])
    out = [(a, E)]
    f, b = x[1:].copy(), x[:-1].copy()
    for _ in range(1, pmax + 1):
        den = float(f @ f + b @ b)
        if not den > 0 or f.size < 2:
            break
        k = -2.0 * float(f @ b) / den
        ext = np.concatenate([a, [0.0]])
        a = ext + k * ext[::-1]
        E *= 1.0 - k * k
        if not E > 0:
            break
        f, b = (f + k * b)[1:], (b + k * f)[:-1]
        out.append((a, E))
    return out


def burg_by_bic(x: np.ndarray, pmax: int) -> tuple[int, np.ndarray, float]:
    """The AR model of x of least BIC, N·ln E_p + p·ln N, among Burg's of orders 0 … ``pmax``
    (kept below N/10).

    Parameters
    ----------
    x : numpy.ndarray
        The series, 1-D, its mean removed.
    pmax : int
        The largest order tried.

    Returns
    -------
    p : int
        The order.
    d : numpy.ndarray
        D_p = [1, d1 … d_p].
    power : float
        Its prediction-error power E_p (0: x is predicted exactly, or is zero).
    """
    N = x.size
    fits = burg(x, max(0, min(int(pmax), N // 10)))
    if not fits[0][1] > 0:
        return 0, fits[0][0], 0.0
    bic = [N * math.log(E) + p * math.log(N) for p, (_, E) in enumerate(fits)]
    p = int(np.argmin(bic))
    return p, fits[p][0], fits[p][1]
