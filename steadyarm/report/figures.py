"""What every PNG plot of the report shares: Matplotlib on its Agg backend, saving, outlines.

Agg draws without a display, so the reports are written on headless machines too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["closed", "plt", "save_figure"]


def save_figure(fig: Any, path: str | Path, dpi: int = 100) -> Path:
    """Lay out ``fig``, write it as a PNG at ``path`` (folders created) and close it.

    Args:
        fig: A Matplotlib figure.
        path: The PNG file.
        dpi: Resolution [dots per inch].

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def closed(points: np.ndarray) -> np.ndarray:
    """The outline ``points`` (k, 2) with its first point repeated at the end, to draw it shut."""
    return np.vstack([points, points[:1]])
