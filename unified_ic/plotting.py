"""Plot helpers shared by the case-study and scenario figures (matplotlib, no pyplot)."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection

__all__ = ["shade_admittance"]


def shade_admittance(ax: Axes, t: np.ndarray, mode: np.ndarray) -> None:
    """Shade the samples with admittance causality (mode 1) on ``ax``, each run of them from
    its first sample's time to one period after its last, over the axes' full height.

    One collection of rectangles, not a patch per run: a run of table_press has hundreds of
    admittance intervals, and a patch each made the plot cost more than the simulation."""
    if len(t) < 2 or not np.any(mode == 1):
        return
    dt = float(t[1] - t[0])
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (mode == 1).astype(int), [0]])))
    starts, stops = t[edges[::2]], t[edges[1::2] - 1] + dt
    rectangles = [
        [(a, 0.0), (b, 0.0), (b, 1.0), (a, 1.0)] for a, b in zip(starts, stops, strict=True)
    ]
    shading = PolyCollection(
        rectangles, transform=ax.get_xaxis_transform(), facecolors="gold", alpha=0.25,
        linewidths=0,
    )  # fmt: skip
    ax.add_collection(shading, autolim=False)
