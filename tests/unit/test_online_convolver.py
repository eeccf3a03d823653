"""The relaxed online convolution of rls's noise columns against a direct O(N²) sum.

Every pair (j, k) of y_k = Σ_{j≤k} h_{k−j} x_j is covered once, by the leaf's direct sum or by
one FFT node; the FFTs are circular of length 2L (the wrapped terms are never read). Tolerance:
FFT round-off, 1e-12 relative to Σ|h||x| (measured ~1e-15).
"""

import numpy as np
import pytest

from fid.estimate._online import LEAF, OnlineConvolver


def _online(h, x, leaf):
    """y from the far field plus the leaf blocks' own pairs, fed block by block."""
    N = x.size
    conv = OnlineConvolver(h, leaf=leaf)
    y = np.zeros((N, h.shape[1]))
    for a in range(0, N, leaf):
        b = min(a + leaf, N)
        for k in range(a, b):
            y[k] = conv.far[k] + sum(h[k - j] * x[j] for j in range(a, k + 1))
        conv.advance(x, b)
    return y


@pytest.mark.parametrize("N,leaf", [(1000, 8), (1024, 16), (777, 16), (37, 8), (5000, LEAF)])
def test_online_equals_the_direct_sum(N, leaf):
    rng = np.random.default_rng(N)
    h = rng.standard_normal((N, 2)) * np.exp(-np.arange(N) / 300.0)[:, None]
    x = rng.standard_normal(N)
    direct = np.stack([np.convolve(x, h[:, c])[:N] for c in range(2)], axis=1)
    scale = np.convolve(np.abs(x), np.abs(h[:, 0]))[:N].max()
    assert np.max(np.abs(_online(h, x, leaf) - direct)) <= 1e-12 * scale
