"""What the home search (:mod:`unified_ic.models.home`) looks for, and how it scores a
candidate home: the motions, the conditions a motion fits within, the progress toward those
that do not fit yet."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models.coordinates import JointCoordinates
from unified_ic.models.friction_lag import FRICTION_WARNING, friction_lag, press_depth
from unified_ic.models.reach import CONDITIONING_WARNING, Reach, follow_motion, motion_steps
from unified_ic.robots.collision_shapes import LinkBox
from unified_ic.validation import FloatArray

__all__ = ["HomeProblem", "Motion", "Score", "evaluate", "fits"]


@dataclass(frozen=True)
class Motion:
    """A motion of the probe: offsets [m] from its home position, reached in order, over a
    table: ``floor`` = (height, (x_min, x_max, y_min, y_max)) [m], offsets from the probe at
    home (``None``: no table)."""

    name: str
    offsets: tuple[tuple[float, float, float], ...]
    floor: tuple[float, tuple[float, float, float, float]] | None = None
    #: the target stiffness along z [N/m] that presses the probe into the table, and the
    #: scale of the joint friction (a motion that presses: see :class:`HomeProblem`)
    press_stiffness: float | None = None
    friction_scale: float = 1.0


@dataclass(frozen=True, eq=False)
class HomeProblem:
    """What :func:`find_home` looks for.

    Attributes:
        model: The arm with its probe (fixed base; only the arm's joints move).
        frame: The probe's frame.
        axis: The unit vector of the probe frame that points down at home.
        motions: The motions the home must reach.
        torque_limit: |tau| limits [N m] (``None``: gravity not checked).
        clearance: Least height of a joint origin over the table [m].
        margin: Least distance of every posture from the joint limits [rad or m].
        gravity_fraction: Largest gravity torque over its limit at any posture.
        bodies: Boxes around the moving links' collision shapes, kept ``clearance`` above
            the table (``None``: the joint origins are).
        friction: The joints' Coulomb friction [N m]: a home is better if a motion that
            presses (its ``press_stiffness``) keeps the friction lag at its deepest posture
            (:func:`~unified_ic.models.friction_lag.friction_lag`) below
            :data:`~unified_ic.models.friction_lag.FRICTION_WARNING` of the press's depth,
            else the less the lag exceeds it (``None``: not weighed).
        probe_radius: The probe's radius [m] (where it touches the table).
    """

    model: pin.Model
    frame: int
    axis: FloatArray
    motions: tuple[Motion, ...]
    torque_limit: FloatArray | None = None
    clearance: float = 0.02
    margin: float = 0.1
    gravity_fraction: float = 0.8
    bodies: tuple[LinkBox, ...] | None = None
    friction: FloatArray | None = None
    probe_radius: float = 0.0
    coordinates: JointCoordinates = field(init=False)

    def __post_init__(self) -> None:
        axis = np.asarray(self.axis, dtype=float)
        if not np.linalg.norm(axis) > 0.0:
            raise InvalidParameterError("tool axis", list(axis), "a non-zero vector")
        object.__setattr__(self, "axis", axis / np.linalg.norm(axis))
        object.__setattr__(self, "coordinates", JointCoordinates(self.model))

    @property
    def limits(self) -> tuple[FloatArray, FloatArray]:
        """The joint limits less the margin (a continuous joint has none: infinite)."""
        lower = self.coordinates.angles(np.asarray(self.model.lowerPositionLimit, float))
        upper = self.coordinates.angles(np.asarray(self.model.upperPositionLimit, float))
        continuous = self.coordinates.continuous
        margin = np.minimum(self.margin, 0.25 * (upper - lower))
        lower, upper = lower + margin, upper - margin
        lower[continuous], upper[continuous] = -np.inf, np.inf
        return lower, upper

    def configuration(self, q: FloatArray) -> FloatArray:
        """Pinocchio's configuration of the joint angles ``q``."""
        return np.asarray(self.coordinates.configuration(np.asarray(q, dtype=float)))


Score = tuple[int, int, float, float]


def evaluate(problem: HomeProblem, q: FloatArray, length: float) -> tuple[Score, dict[str, Reach]]:
    """The score of the home ``q``, compared in this order: how many motions fit (reached
    within the limits, gravity and clearance), how many of those also keep the friction lag
    below its bound, how close the others come (:func:`_progress`, summed), and the smallest
    conditioning along the motions that fit (0 if none)."""
    followed: dict[tuple[object, ...], Reach] = {}  # motions that are the same are one
    reaches = {}
    for motion in problem.motions:
        key = (motion.offsets, motion.floor)
        if key not in followed:
            followed[key] = follow_motion(
                problem.model, problem.frame, q, motion.offsets, problem.limits, length,
                motion.floor, problem.bodies,
            )  # fmt: skip
        reaches[motion.name] = followed[key]
    pairs = list(zip(problem.motions, reaches.values(), strict=True))
    fit = [(motion, reach) for motion, reach in pairs if fits(problem, reach)]
    lags = [_lag_ratio(problem, motion, reach) for motion, reach in fit]
    progress = sum(_progress(problem, m, r) for m, r in pairs if not fits(problem, r))
    over = [lag - FRICTION_WARNING for lag in lags if lag >= FRICTION_WARNING]
    progress += sum(1.0 - min(1.0, excess) for excess in over)
    worst = min((reach.worst for _, reach in fit), default=0.0)
    return (len(fit), len(lags) - len(over), progress, worst), reaches


def _progress(problem: HomeProblem, motion: Motion, reach: Reach) -> float:
    """How close a motion that does not fit comes to fitting, up to 1: the fraction of its
    steps reached; reached, 1 less the gravity torque's excess over its bound and the
    clearance and conditioning missing (in units of their bounds)."""
    if not reach.reached:
        return len(reach.postures) / len(motion_steps(motion.offsets))
    missing = max(0.0, 1.0 - reach.lowest_joint_clearance / problem.clearance)
    missing += max(0.0, 1.0 - reach.worst / CONDITIONING_WARNING)
    excess = max(0.0, _gravity_ratio(problem, reach.postures) - problem.gravity_fraction)
    return 1.0 - min(1.0, missing + excess)


def fits(problem: HomeProblem, reach: Reach) -> bool:
    """A motion reached within the joint limits, the gravity bound and the clearance, its
    conditioning at least :data:`~unified_ic.models.reach.CONDITIONING_WARNING`."""
    if not reach.reached or reach.lowest_joint_clearance < problem.clearance:
        return False
    if reach.worst < CONDITIONING_WARNING:
        return False
    return _gravity_ratio(problem, reach.postures) <= problem.gravity_fraction


def _lag_ratio(problem: HomeProblem, motion: Motion, reach: Reach) -> float:
    """The friction lag at the motion's deepest posture over the press's depth (0 without a
    press or friction)."""
    if problem.friction is None or motion.press_stiffness is None or motion.floor is None:
        return 0.0
    depth = press_depth(motion.offsets, motion.floor[0], problem.probe_radius)
    if depth is None:
        return 0.0
    steps = motion_steps(motion.offsets)
    deepest = reach.postures[int(np.argmin([step[2] for step in steps]))]
    data = problem.model.createData()
    lag = friction_lag(
        problem.model, data, problem.configuration(deepest), problem.frame,
        motion.friction_scale * problem.friction, motion.press_stiffness,
    )  # fmt: skip
    return lag / depth


def _gravity_ratio(problem: HomeProblem, postures: Sequence[FloatArray]) -> float:
    """The largest gravity torque over its limit at ``postures`` (0 without limits)."""
    if problem.torque_limit is None:
        return 0.0
    data, ratio = problem.model.createData(), 0.0
    for q in postures:
        gravity = pin.computeGeneralizedGravity(problem.model, data, problem.configuration(q))
        ratio = max(ratio, float(np.max(np.abs(gravity) / problem.torque_limit)))
    return ratio
