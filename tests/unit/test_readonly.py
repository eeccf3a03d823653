"""fid.types.readonly / handover: result types hold read-only float64 arrays, copying only what
someone else could still write to."""

from __future__ import annotations

import numpy as np
import pytest

from fid.types import Signals, Source, handover, readonly


def test_a_handed_over_array_and_its_read_only_views_are_kept_without_a_copy():
    a = handover(np.arange(6.0).reshape(3, 2))
    assert not a.flags.writeable
    assert readonly(a) is a
    col = a[:, 1]  # a view made after the hand-over is read-only too
    assert readonly(col) is col and np.shares_memory(readonly(col), a)


@pytest.mark.parametrize(
    "make",
    [
        lambda: np.arange(4.0),  # writable: the caller could still change it
        lambda: np.arange(4),  # not float64
        lambda: [0.0, 1.0, 2.0],  # not an array
        lambda: np.frombuffer(np.arange(4.0).tobytes()),  # read-only, but a foreign buffer
    ],
)
def test_anything_else_is_copied(make):
    x = make()
    r = readonly(x)
    assert r.dtype == np.float64 and not r.flags.writeable
    assert not (isinstance(x, np.ndarray) and np.shares_memory(r, x))


def test_a_read_only_view_of_a_writable_array_is_copied():
    base = np.arange(4.0)
    view = base[1:]
    view.setflags(write=False)
    r = readonly(view)
    base[1] = 99.0  # the owner can still write: the result must not see it
    assert r[0] == 1.0


def test_signals_never_alias_the_callers_arrays():
    t, u = np.arange(3.0), np.ones(3)
    s = Signals(t, u, u, {"t": "t", "u": "u", "y": "y"}, Source("x", "0" * 64, "csv"), 1.0)
    u[0] = 5.0
    assert s.u[0] == 1.0 and s.y[0] == 1.0
