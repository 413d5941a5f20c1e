"""Shared plot helpers: closed outlines and saved figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from steadyarm.report.figures import closed, plt, save_figure


def test_closed_repeats_the_first_point() -> None:
    """An outline of k points comes back with k + 1, the last equal to the first."""
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    out = closed(square)
    assert out.shape == (5, 2)
    assert np.array_equal(out[-1], square[0]) and np.array_equal(out[:4], square)


def test_save_figure_writes_a_png_in_a_new_folder(tmp_path: Path) -> None:
    """save_figure creates the folder, writes a PNG and closes the figure."""
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = save_figure(fig, tmp_path / "new" / "line.png")
    assert path.read_bytes()[:4] == b"\x89PNG"
    assert not plt.fignum_exists(fig.number)
