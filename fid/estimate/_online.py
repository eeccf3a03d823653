"""Online exact filtering of a signal that is produced sample by sample (the RLS noise estimate).

The recursion needs, at sample k, y_k = Σ_{j≤k} h_{k-j} x_j for a stream x whose sample x_k
becomes known just before y_k is needed. A direct sum is O(N²). This module uses the
divide-and-conquer ("relaxed") scheme: pairs (j, k) inside the same leaf block of B samples
are summed directly, as the samples arrive; every other pair is covered exactly once by the
node of the binary tree over the blocks at which j and k part: when the stream reaches that
node's middle i, the contribution of x[i-L, i) to y[i, i+L) (L = B·2^s, s the number of
trailing zeros of i/B) is added by one circular FFT convolution of length 2L. Total cost
O(N log² N), and the result equals the offline convolution up to FFT round-off (tested against
a direct sum in tests/unit/test_online_convolver.py, and to 1e-9 relative against filtering the
final sequence offline).
"""

from __future__ import annotations

import numpy as np

__all__ = ["LEAF", "OnlineConvolver"]

LEAF = 256


class OnlineConvolver:
    """Far-field bookkeeping for y = h * x with h of shape (N, c), fed block by block.

    Usage: ``far`` holds, for every future sample, the contributions already known. After the
    leaf block ending at sample i has been processed (x[…i) final), call ``advance(x, i)``.
    """

    def __init__(self, h: np.ndarray, leaf: int = LEAF) -> None:
        self.h = np.ascontiguousarray(h, dtype=float)
        self.N, self.c = self.h.shape
        self.leaf = leaf
        self.far = np.zeros((self.N, self.c))
        self._kernel_fft: dict[int, tuple[int, np.ndarray]] = {}

    def _kfft(self, L: int):
        if L not in self._kernel_fft:
            from scipy import fft

            # x[i−L, i) * h[0, 2L) is 3L − 1 long, but only its terms L … 2L − 1 are wanted:
            # a circular convolution of length 2L wraps the terms 2L … 3L − 2 onto 0 … L − 2,
            # which are not read, so 2L (a power of two: LEAF is one) is exact
            nfft = 2 * L
            seg = self.h[: 2 * L]
            self._kernel_fft[L] = (nfft, fft.rfft(seg, nfft, axis=0))
        return self._kernel_fft[L]

    def advance(self, x: np.ndarray, i: int) -> None:
        """x[:i] is final: add the contribution of the node whose middle is i."""
        if i <= 0 or i >= self.N or i % self.leaf:
            return
        b = i // self.leaf
        L = self.leaf * (b & -b)  # leaf · 2^(trailing zeros of b)
        from scipy import fft

        nfft, K = self._kfft(L)
        X = fft.rfft(x[i - L : i], nfft)
        conv = fft.irfft(K * X[:, None], nfft, axis=0)
        stop = min(i + L, self.N)
        self.far[i:stop] += conv[L : L + stop - i]
