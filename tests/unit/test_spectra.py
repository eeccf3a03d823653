"""fid.spectra.welch_densities against scipy.signal.welch and csd, its reference.

Both compute the same sums in a different order (one batched FFT per signal here, one per call
in scipy): agreement to 1e-13 relative to the largest density, ~100 ε.
"""

import warnings

import numpy as np
import pytest
from scipy import signal

from fid.spectra import welch_densities


@pytest.mark.parametrize(
    "N,nper",
    [(100_000, 12_500), (10_001, 1250), (1001, 125), (999, 124), (16, 16), (20, 7), (300, 1000)],
)
def test_equal_to_scipys_welch_and_csd(N, nper):
    rng = np.random.default_rng(N)
    u = rng.standard_normal(N) + 3.0  # a mean: each segment's is removed
    y = np.convolve(u, np.exp(-np.arange(200) / 20.0))[:N] + 0.1 * rng.standard_normal(N)
    f, puu, pyy, puy, pyu = welch_densities([u, y], 100.0, nper, pairs=[(0, 1), (1, 0)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns when nperseg > N (and clips it, as here)
        f2, puu2 = signal.welch(u, fs=100.0, nperseg=nper)
        _, pyy2 = signal.welch(y, fs=100.0, nperseg=nper)
        _, puy2 = signal.csd(u, y, fs=100.0, nperseg=nper)
    np.testing.assert_array_equal(f, f2)
    for p, q in ((puu, puu2), (pyy, pyy2), (puy, puy2), (pyu, np.conj(puy2))):
        assert p.shape == q.shape
        assert np.max(np.abs(p - q)) <= 1e-13 * np.max(np.abs(q))
    assert puu.dtype == float and puy.dtype == complex


def test_the_fit_path_does_not_import_scipy_signal():
    # scipy.signal imports scipy.stats: ~0.5 s of a fit's start-up
    import subprocess
    import sys

    code = (
        "import sys, numpy as np, fid.frequency, fid.prefilter, fid.validation, fid.pipeline;"
        "u = np.random.default_rng(0).standard_normal(5000);"
        "fid.frequency.data_response(u, u, 0.01); fid.frequency.excited_band(u, 0.01);"
        "print(sorted(m for m in ('scipy.signal', 'scipy.stats') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
