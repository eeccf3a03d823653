"""Windows of a log and the pieces between its gaps (``--window``, ``--split-gaps``; issue 23):
Signals.window and fid.prefilter.gap_windows, exact by construction (index arithmetic)."""

import numpy as np
import pytest

from fid.errors import DataError
from fid.prefilter import GAP_FACTOR, gap_windows
from fid.types import Signals, Source


def log(t, dt=None):
    t = np.asarray(t, dtype=float)
    u = np.sin(t)
    return Signals(t, u, 2 * u, {"t": "t", "u": "u", "y": "y"}, Source("x.csv", "0" * 64, "csv"),
                   dt, t0=100.0, reference=u + 1)  # fmt: skip


def test_a_window_is_a_log_of_its_own():
    s = log(0.1 * np.arange(101), dt=0.1)
    w = s.window(2.0, 5.0)
    assert w.n_samples == 31 and w.t[0] == 0.0 and w.t[-1] == pytest.approx(3.0)
    np.testing.assert_array_equal(w.u, s.u[20:51])
    np.testing.assert_array_equal(w.y, s.y[20:51])
    np.testing.assert_array_equal(w.reference, s.reference[20:51])
    assert w.t0 == pytest.approx(102.0) and w.dt == 0.1
    assert w.source.selection == {"window": [2.0, 5.0]} and s.source.selection == {}
    assert w.notes[-1] == "window 2:5 s: samples 21 … 51 of 101"
    with pytest.raises(
        DataError, match=r"window 20:30 s holds 0 sample\(s\); the log spans 0 … 10 s"
    ):
        s.window(20.0, 30.0)


def test_the_pieces_between_gaps_are_uniform_logs():
    t = np.concatenate([0.1 * np.arange(50), 20.0 + 0.1 * np.arange(30)])
    s = log(t)
    pieces = gap_windows(s)
    assert pieces == ((0.0, pytest.approx(4.9)), (20.0, pytest.approx(22.9)))
    parts = [s.window(a, b) for a, b in pieces]
    assert [p.n_samples for p in parts] == [50, 30]
    assert [p.dt for p in parts] == [pytest.approx(0.1), pytest.approx(0.1)]  # uniform again
    # an interval of GAP_FACTOR medians is not a gap; just over it is
    t2 = np.concatenate([0.1 * np.arange(10), 0.9 + GAP_FACTOR * 0.1 + 0.1 * np.arange(10)])
    assert len(gap_windows(log(t2))) == 1
    t3 = np.concatenate([0.1 * np.arange(10), 0.9 + GAP_FACTOR * 0.1 + 1e-6 + 0.1 * np.arange(10)])
    assert len(gap_windows(log(t3))) == 2
