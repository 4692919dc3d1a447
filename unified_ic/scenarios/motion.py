r"""Motion of the virtual equilibrium: waypoints joined by minimum-jerk segments."""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from unified_ic.exceptions import InvalidParameterError
from unified_ic.spaces import pose_array
from unified_ic.task import TaskReference
from unified_ic.validation import FloatArray

__all__ = ["Waypoint", "WaypointMotion"]


@dataclass(frozen=True)
class Waypoint:
    """The virtual equilibrium's position at a time.

    Attributes:
        time: [s], increasing along the motion.
        position: Probe-centre position (x, y, z) [m], relative to the start or in the world.
    """

    time: float
    position: tuple[float, float, float]


class WaypointMotion:
    r"""A pose reference whose position passes through waypoints, orientation fixed.

    Between consecutive waypoints the position follows the minimum-jerk profile
    :math:`s(\tau) = 10\tau^3 - 15\tau^4 + 6\tau^5`, so velocity and acceleration are zero at
    every waypoint and continuous everywhere; before the first and after the last waypoint
    it rests.

    Args:
        waypoints: At least one waypoint, strictly increasing in time.
        origin: Added to every waypoint position (the start position for relative motions).
        rotation: The reference orientation (3 x 3), fixed.
    """

    def __init__(
        self, waypoints: Sequence[Waypoint], origin: FloatArray, rotation: FloatArray
    ) -> None:
        if not waypoints:
            raise InvalidParameterError("motion.waypoints", [], "at least one waypoint")
        times = np.array([w.time for w in waypoints], dtype=float)
        if np.any(np.diff(times) <= 0.0) or not np.all(np.isfinite(times)):
            raise InvalidParameterError(
                "motion.waypoints.time", times.tolist(), "finite, strictly increasing times"
            )
        self.times = times
        self.points = np.array([w.position for w in waypoints], dtype=float) + np.asarray(origin)
        self.rotation = np.array(rotation, dtype=float)
        zero = np.zeros(6)
        # the references at rest: before the first and after the last waypoint, and on holds
        # between equal waypoints (the same objects are returned: treat them as read-only)
        self._rest = [TaskReference(pose_array(self.rotation, p), zero, zero) for p in self.points]
        self._time_list = [float(t) for t in times]
        self._point_list = self.points.tolist()
        self._holds = [bool(np.array_equal(a, b)) for a, b in itertools.pairwise(self.points)]
        # the pose of a moving reference, whose last column is overwritten at each sample
        self._pose_template = pose_array(self.rotation, self.points[0])

    def _segment(self, t: float, index: int) -> tuple[list[float], list[float], list[float]]:
        """Position, velocity and acceleration at ``t`` on segment ``index``, in plain
        floats: the same operations in the same order as on arrays, at a fraction of the
        cost for three values."""
        times, points = self._time_list, self._point_list
        start, end = points[index], points[index + 1]  # (x, y, z) lists
        span = times[index + 1] - times[index]
        tau = (t - times[index]) / span
        shape = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        rate = 30.0 * tau * tau * (1.0 - tau) ** 2 / span
        curvature = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (span * span)
        (x, y, z), (x_end, y_end, z_end) = start, end
        dx, dy, dz = x_end - x, y_end - y, z_end - z
        return (
            [x + shape * dx, y + shape * dy, z + shape * dz],
            [rate * dx, rate * dy, rate * dz],
            [curvature * dx, curvature * dy, curvature * dz],
        )

    def position(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position [m], velocity [m/s] and acceleration [m/s^2] at ``t`` [s]."""
        times, points = self._time_list, self.points
        if t <= times[0]:
            return points[0], np.zeros(3), np.zeros(3)
        if t >= times[-1]:
            return points[-1], np.zeros(3), np.zeros(3)
        position, velocity, acceleration = self._segment(t, bisect.bisect_right(times, t) - 1)
        return np.array(position), np.array(velocity), np.array(acceleration)

    def __call__(self, t: float) -> TaskReference:
        times = self._time_list
        if t <= times[0]:
            return self._rest[0]
        if t >= times[-1]:
            return self._rest[-1]
        index = bisect.bisect_right(times, t) - 1
        if self._holds[index]:
            return self._rest[index]
        position, velocity, acceleration = self._segment(t, index)
        pose = self._pose_template.copy()
        pose[:, 3] = position
        return TaskReference(
            pose, np.array([*velocity, 0.0, 0.0, 0.0]), np.array([*acceleration, 0.0, 0.0, 0.0])
        )
