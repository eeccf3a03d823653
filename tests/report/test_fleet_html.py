"""The fleet report's figures are embedded as PNG data: each ``<img>`` of the HTML carries the
base64 of a PNG file (its signature decodes) and the CSS width ``png()`` reported, not the repr
of the (data, width) pair ``png()`` returns."""

import base64
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from fid.report._figures import png  # noqa: E402
from fid.report._fleet import _html  # noqa: E402


def test_fleet_figures_are_embedded_as_png_data():
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    data, width = png(fig)
    plt.close(fig)
    page = _html([], None, [("Forest plot of a1", (data, width))], 0.01)
    imgs = re.findall(
        r"<img alt='([^']*)' width='(\d+)' src='data:image/png;base64,([^']*)'>", page
    )
    assert imgs == [("Forest plot of a1", str(width), data)]
    assert base64.b64decode(imgs[0][2], validate=True)[:8] == b"\x89PNG\r\n\x1a\n"
