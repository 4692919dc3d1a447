r"""Stability borders along the environment stiffness: where :math:`\rho(\Phi)` crosses 1.

For a fixed controller (n, delta) the spectral radius is a function of :math:`k_e` alone. Its
crossings of 1 are found by a scan on a log-spaced grid followed by bisection of every sign
change (in :math:`\log k_e`) to a relative tolerance. A stable (or unstable) interval narrower
than one scan step can be missed: the scan's resolution is part of the result.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import check_positive

__all__ = ["StabilityBorders", "stability_borders"]

#: Scan points per decade of k_e before the bisection.
SCAN_POINTS_PER_DECADE = 40


@dataclass(frozen=True)
class StabilityBorders:
    """Where a closed loop is stable between two stiffnesses.

    Attributes:
        ke_min, ke_max: The range examined [N/m].
        first_unstable_ke: The smallest unstable stiffness in the range [N/m]
            (``ke_min`` itself if it is unstable there), ``None`` if the whole range is stable.
        stable_intervals: The stable sub-ranges ``[lo, hi]`` [N/m], ascending; an interval
            that reaches an end of the range ends there.
        rtol: Relative tolerance of each border.
        scan_step: Ratio between two scan points (an interval narrower than it can be missed).
    """

    ke_min: float
    ke_max: float
    first_unstable_ke: float | None
    stable_intervals: list[list[float]]
    rtol: float
    scan_step: float

    def to_dict(self) -> dict[str, object]:
        """JSON-ready content."""
        return {
            "ke_min": self.ke_min,
            "ke_max": self.ke_max,
            "first_unstable_ke": self.first_unstable_ke,
            "stable_intervals": self.stable_intervals,
            "rtol": self.rtol,
            "scan_step": self.scan_step,
        }


@threadpool_limits.wrap(limits=1, user_api="blas")  # small matrices: one BLAS thread
def stability_borders(
    radius_of: Callable[[float], float],
    ke_min: float,
    ke_max: float,
    *,
    rtol: float = 1e-4,
    points_per_decade: int = SCAN_POINTS_PER_DECADE,
    progress: Callable[[int, int], object] | None = None,
) -> StabilityBorders:
    """The borders of ``radius_of(k) < 1`` on ``[ke_min, ke_max]``.

    ``radius_of`` is the spectral radius at stiffness ``k`` (a non-finite value counts as
    unstable). Each border is bisected until its bracket ``[lo, hi]`` has ``hi / lo - 1 <=
    rtol``; the border reported is the bracket's unstable end for a stable-to-unstable
    crossing (so ``first_unstable_ke`` is unstable) and the stable end for the reverse, so
    every reported interval is stable at both its ends.

    ``progress(done, expected)`` is called after each evaluation of ``radius_of``: ``done``
    so far of ``expected`` (the scan's points, and once the scan has found its crossings,
    their bisections too: the last call has ``done == expected``)."""
    ke_min = check_positive("ke_min", ke_min)
    ke_max = check_positive("ke_max", ke_max)
    if ke_max <= ke_min:
        raise InvalidParameterError("ke_max", ke_max, f"> ke_min = {ke_min:g}")
    rtol = check_positive("rtol", rtol)

    decades = math.log10(ke_max / ke_min)
    count = max(2, math.ceil(decades * points_per_decade) + 1)
    grid = np.geomspace(ke_min, ke_max, count)
    evaluations = [0, count]  # done, expected

    def stable(k: float) -> bool:
        radius = radius_of(k)
        evaluations[0] += 1
        if progress is not None:
            progress(*evaluations)
        return math.isfinite(radius) and radius < 1.0

    states = [stable(float(k)) for k in grid]
    changes = [i for i in range(1, count) if states[i] != states[i - 1]]
    # each bisection halves log(hi / lo) from one scan step until hi / lo - 1 <= rtol
    steps, ratio = 0, float(grid[1] / grid[0])
    while ratio - 1.0 > rtol:
        ratio, steps = math.sqrt(ratio), steps + 1
    evaluations[1] += len(changes) * steps

    def crossing(lo: float, hi: float, lo_state: bool) -> tuple[float, float]:
        """Bisect in log k between lo and hi, whose states differ."""
        while hi / lo - 1.0 > rtol:
            middle = math.sqrt(lo * hi)
            if stable(middle) == lo_state:
                lo = middle
            else:
                hi = middle
        return lo, hi

    intervals: list[list[float]] = []
    start = ke_min if states[0] else None
    first_unstable = None if states[0] else ke_min
    for index in changes:
        lo, hi = crossing(float(grid[index - 1]), float(grid[index]), states[index - 1])
        if states[index - 1]:  # stable -> unstable: the interval ends at lo
            assert start is not None
            intervals.append([start, lo])
            start = None
            if first_unstable is None:
                first_unstable = hi
        else:  # unstable -> stable: a new interval starts at hi
            start = hi
    if start is not None:
        intervals.append([start, ke_max])
    if progress is not None and evaluations[0] != evaluations[1]:  # a rounding's extra step
        progress(evaluations[0], evaluations[0])
    return StabilityBorders(
        ke_min, ke_max, first_unstable, intervals, rtol, float(grid[1] / grid[0])
    )
