"""Plot helpers shared by the case-study and scenario figures (matplotlib, no pyplot)."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

__all__ = ["shade_admittance"]


def shade_admittance(ax: Axes, t: np.ndarray, mode: np.ndarray) -> None:
    """Shade the samples with admittance causality (mode 1) on ``ax``."""
    if len(t) < 2 or not np.any(mode == 1):
        return
    dt = float(t[1] - t[0])
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (mode == 1).astype(int), [0]])))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        ax.axvspan(t[start], t[stop - 1] + dt, color="gold", alpha=0.25, linewidth=0)
