"""report.html's long time series are drawn from per-pixel-column envelopes (``trace``): the
PNG must be the one the full line gives.

Reference: the same figure with ``ax.plot(t, y)`` through all 20 000 samples (about 25 per
pixel column), rendered by the same Agg at the report's 2× resolution.

Tolerances, and why:
- smooth series (solid or dashed), drawn through their M4 samples: no pixel differs by more
  than 1/4 of full scale. M4 keeps each column's first, last, min and max sample, which is
  what a continuous line's pixels depend on; only antialiasing round-off differs (mean
  difference below 1e-3).
- noisy series, drawn as the filled min–max band with a stroked edge: the pixels more than
  half covered are the same up to a shift of 2 image pixels across (1 CSS pixel: a spike is
  drawn at its column's centre, not at its sample's time) and 1 up or down (antialiasing of
  the outline); mean difference below 0.01.
- a dashed noisy series goes through M4 too, but the dash phase follows the path length,
  which decimation changes: the same amount of ink (within 2 %) and mean difference below
  0.01.
"""

import io

import numpy as np
import pytest

pytest.importorskip("matplotlib")


def _render(draw):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fid.report._figures import DPI, SCALE

    fig, ax = plt.subplots(figsize=(4, 2))
    draw(fig, ax)
    ax.set_xlim(0, 20)
    ax.set_ylim(-3, 3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI * SCALE)
    plt.close(fig)
    return plt.imread(io.BytesIO(buf.getvalue()))[..., :3]


N = 20_000
T = np.linspace(0, 20, N)
RNG = np.random.default_rng(1)
NOISY = np.sin(T) + 0.3 * RNG.standard_normal(N)
SMOOTH = np.sin(3 * T) * np.cos(0.3 * T)
GAPPY = SMOOTH.copy()
GAPPY[5000:5200] = np.nan  # a gap: the line breaks there, and so does the envelope's


def _pair(y, style):
    from fid.report._figures import _columns, trace

    full = _render(lambda fig, ax: ax.plot(T, y, style, color="C0", lw=1))
    env = _render(lambda fig, ax: trace(ax, T, y, style, columns=_columns(fig), color="C0"))
    return full, env


@pytest.mark.parametrize(
    "y, style", [(SMOOTH, "-"), (SMOOTH, "--"), (GAPPY, "-")], ids=["solid", "dashed", "gap"]
)
def test_smooth_series_draw_the_full_lines_pixels(y, style):
    full, env = _pair(y, style)
    d = np.abs(full - env).max(axis=2)
    assert d.max() <= 0.25 and d.mean() < 1e-3, (d.max(), d.mean())


def test_noisy_series_ink_the_same_pixels_up_to_one_css_pixel():
    from scipy import ndimage

    full, env = _pair(NOISY, "-")
    d = np.abs(full - env).max(axis=2)
    a, b = full.min(axis=2) < 0.5, env.min(axis=2) < 0.5  # more than half covered
    assert a.mean() > 0.1  # the band is drawn: a sixth of the image
    near = np.ones((3, 5), dtype=bool)  # ±2 image pixels across, ±1 up and down
    assert not (a & ~ndimage.binary_dilation(b, near)).any()
    assert not (b & ~ndimage.binary_dilation(a, near)).any()
    assert d.mean() < 0.01, d.mean()


def test_noisy_dashed_series_keep_their_ink():
    full, env = _pair(NOISY, "--")
    d = np.abs(full - env).max(axis=2)
    a, b = full.min(axis=2) < 0.5, env.min(axis=2) < 0.5
    assert abs(int(b.sum()) - int(a.sum())) < 0.02 * a.sum()
    assert d.mean() < 0.01, d.mean()


def test_m4_keeps_first_last_min_max_of_each_column():
    from fid.report._figures import m4

    t = np.arange(12, dtype=float)
    y = np.array([0, 5, -1, 2, 3, 3, 9, 1, 1, 1, np.nan, 2], dtype=float)
    # 3 columns of 4 samples: [0, 4) [4, 8) [8, 11]
    assert m4(t, y, 3).tolist() == [0, 1, 2, 3, 4, 6, 7, 8, 11]


def test_short_series_are_drawn_as_they_are():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fid.report._figures import trace

    fig, ax = plt.subplots()
    line = trace(ax, T[:400], NOISY[:400], "-", columns=100)
    np.testing.assert_array_equal(line.get_ydata(), NOISY[:400])
    plt.close(fig)


@pytest.mark.parametrize(
    "y, style", [(SMOOTH, "-"), (SMOOTH, "--"), (GAPPY, "-"), (NOISY, "-"), (NOISY, "--")]
)
def test_autoscaled_limits_are_the_full_lines(y, style):
    # the figures of report.html autoscale: a decimated line must set the axes' limits as the
    # full one does (a smooth series once left them at ±0.05 around 0: a blank whole-record
    # plot in the sample data's report)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fid.report._figures import _columns, trace

    limits = []
    for draw in (
        lambda fig, ax: ax.plot(T, y, style),
        lambda fig, ax: trace(ax, T, y, style, columns=_columns(fig)),
    ):
        fig, ax = plt.subplots(figsize=(4, 2))
        draw(fig, ax)
        limits.append((ax.get_xlim(), ax.get_ylim()))
        plt.close(fig)
    (fx, fy), (ex, ey) = limits
    # M4 keeps the first and last sample: the same x range; the band spans its columns'
    # centres, half a column (here 1/1600 of the range) inside; both keep every column's min
    # and max: the same y range, up to the margins' share of it
    np.testing.assert_allclose(ex, fx, rtol=0, atol=0.01 * (fx[1] - fx[0]))
    np.testing.assert_allclose(ey, fy, rtol=0, atol=0.02 * (fy[1] - fy[0]))
