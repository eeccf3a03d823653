"""fid.excitation: the documented input signals, reproducible given the seed."""

import math

import numpy as np
import pytest

from fid.excitation import KINDS, excitation, multisine_frequencies

T = 0.01 * np.arange(10_001)  # 100 s at 10 ms
WB = 3.0  # rad/s


def test_step_is_one():
    np.testing.assert_array_equal(excitation("step", T, WB), np.ones_like(T))


def test_multisine_tones_band_and_clipping():
    w = multisine_frequencies(WB, 100.0, 0.01)
    assert w.size == 12
    np.testing.assert_allclose(w, np.geomspace(0.3, 30.0, 12), rtol=1e-15)
    # a short record: the lowest tone keeps two periods (2·2π/T); a coarse grid: the highest
    # keeps ten samples per period (ω_Nyquist/5)
    assert multisine_frequencies(WB, 10.0, 0.01)[0] == pytest.approx(4 * math.pi / 10)
    assert multisine_frequencies(WB, 100.0, 0.1)[-1] == pytest.approx(math.pi / 0.1 / 5)
    u = excitation("multisine", T, WB)
    # 12 unit tones: RMS √6 within the leakage of tones that are not on the record's bins
    assert np.sqrt(np.mean(u**2)) == pytest.approx(math.sqrt(6), rel=0.03)
    # the phases are spread: the peak stays well below the 12 of aligned tones (measured 8.5)
    assert np.max(np.abs(u)) < 0.75 * 12


def test_prbs_is_binary_reproducible_and_seeded():
    a, b = excitation("prbs", T, WB, seed=7), excitation("prbs", T, WB, seed=7)
    np.testing.assert_array_equal(a, b)
    assert set(np.unique(a)) == {-1.0, 1.0} and a[0] == 1.0
    assert not np.array_equal(a, excitation("prbs", T, WB, seed=8))
    # mean hold time 1/(2 ω_b) s: (1/6 s = 16.7 samples), within sampling error of ~600 holds
    holds = np.diff(np.flatnonzero(np.diff(a)))
    assert holds.mean() * 0.01 == pytest.approx(1 / (2 * WB), rel=0.15)


def test_chirp_sweeps_the_band_with_unit_amplitude():
    u = excitation("chirp", T, WB)
    assert np.max(np.abs(u)) <= 1.0 + 1e-12 and np.max(np.abs(u)) > 0.99
    # a logarithmic sweep from ω_b/10 to 10·ω_b: ω(t) = 0.3·100^(t/100) rad/s, read from the
    # half periods between zero crossings within 10 % (measured 7 %: a half period spans a
    # changing frequency, and crossings are located to the 10 ms grid)
    z = T[np.flatnonzero(np.diff(np.sign(u)))]
    w_half = math.pi / np.diff(z)
    w_ref = 0.3 * 100 ** ((z[1:] + z[:-1]) / 2 / 100)
    np.testing.assert_allclose(w_half, w_ref, rtol=0.1)
    assert z.size > 200


def test_unknown_kind_lists_the_kinds():
    with pytest.raises(ValueError, match="one of step, multisine, prbs, chirp or a CSV file"):
        excitation("sawtooth", T, WB)
    assert KINDS == ("step", "multisine", "prbs", "chirp")
