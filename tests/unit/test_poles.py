"""poles_of merges the spread np.roots gives a multiple root (found by the α = 1 scipy property
test: (λ + 1)³ came back as a conjugate pair snapped onto two equal real roots plus a third,
kept apart, so the partial fractions divided by zero)."""

from __future__ import annotations

import numpy as np
import pytest

from fid.fractional import poles_of


@pytest.mark.parametrize(
    "roots,expect",
    [
        ([-1.0, -1.0, -1.0], [(-1.0, 3)]),
        ([-2.0, -2.0, -2.0, -0.5], [(-2.0, 3), (-0.5, 1)]),
        ([-1.0, -1.0], [(-1.0, 2)]),
        ([-1.0, -1.001], [(-1.0, 1), (-1.001, 1)]),  # distinct roots stay distinct
    ],
)
def test_multiple_roots_are_merged(roots, expect):
    ps = poles_of(np.poly(roots))
    got = sorted((r.real, m) for r, m in zip(ps.roots, ps.mult, strict=True))
    assert [m for _, m in got] == [m for _, m in sorted(expect)]
    # the merged root is the mean of its cluster: eps-accurate for exact multiple roots
    np.testing.assert_allclose([r for r, _ in got], [r for r, _ in sorted(expect)], atol=1e-9)
