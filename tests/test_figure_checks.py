"""The figure check the output tests use (figure_checks.assert_plotted) fails on a figure with nothing
drawn, which the file-size check it replaced passed."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from figure_checks import assert_plotted  # noqa: E402


def _figure(path, plot: bool):
    fig, ax = plt.subplots(figsize=(6, 4))
    if plot:
        ax.plot([0.0, 1.0], [0.0, 1.0])
    ax.set(xlabel="elevation [deg]", ylabel="range [m]", title="a figure")
    ax.grid(True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def test_an_empty_axes_passes_the_old_size_check_and_fails_this_one(tmp_path):
    empty = _figure(tmp_path / "empty.png", plot=False)
    assert empty.stat().st_size > 10_000  # what the tests used to ask
    with pytest.raises(AssertionError, match="nothing plotted"):
        assert_plotted(empty)
    assert_plotted(_figure(tmp_path / "line.png", plot=True))
