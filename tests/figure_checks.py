"""What a test can check of a written figure without a reference image: that it is a PNG of a
sensible size with data drawn on it. Axes, ticks, labels and grids are black, white or grey; what
matplotlib draws data with (lines, markers, filled maps, colour bars) is coloured. So a figure whose
plotting call drew nothing (empty axes, a frame with only its labels) has almost no coloured pixel
and fails, where a file-size check passes it (an empty 6 x 4 inch axes with its labels and grid
at 100 dpi is 10.7 kB, over the 10 kB the tests used to ask; it has no coloured pixel, one line 0.6 %)."""

from pathlib import Path

import numpy as np
from matplotlib import image

#: a pixel is coloured when its channels spread by more than this (0-1 scale): anti-aliased grey
#: text spreads by < 0.02
_CHROMA = 0.08
#: the least coloured fraction of the image: one default line across a 600 x 400 px figure is 0.6 %
#: (tests/test_figure_checks.py), a single marker with its legend entry 0.04 %
MIN_COLOURED = 0.002


def coloured_fraction(png: Path) -> float:
    """The fraction of the image's pixels that are coloured (not black, white or grey)."""
    img = image.imread(str(png))[..., :3]
    return float(np.mean(img.max(axis=-1) - img.min(axis=-1) > _CHROMA))


def assert_plotted(png: Path, min_coloured: float = MIN_COLOURED):
    """`png` is a PNG at least 300 x 200 px with data drawn on it (see the module's note)."""
    png = Path(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{png.name}: not a PNG"
    h, w = image.imread(str(png)).shape[:2]
    assert w >= 300 and h >= 200, f"{png.name}: {w} x {h} px"
    frac = coloured_fraction(png)
    assert frac >= min_coloured, f"{png.name}: {frac:.4%} of its pixels coloured: nothing plotted?"
