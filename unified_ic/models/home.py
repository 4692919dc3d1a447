r"""A home posture found for an arm: the tool pointing down, the probe where the scenarios'
motions stay reachable and well conditioned.

The search (:func:`find_home`) works on the Pinocchio model of the arm with its probe
(:mod:`unified_ic.robots.urdf` derives it). A candidate home :math:`q_h` is a posture whose
tool axis :math:`a` (the probe's direction from its mount, in the probe frame) points
straight down, :math:`R(q_h)\, a = -e_z`, found from a start posture by damped Newton steps
on that error alone (the probe's place and the rotation about the vertical stay free). From
it every motion (:class:`Motion`: probe offsets from the home position, the tool keeping its
home orientation) is followed by inverse kinematics (:func:`~unified_ic.models.reach.
follow_motion`). A motion fits if every posture along it is reached at least ``margin``
inside the joint limits, with the gravity torques at most ``gravity_fraction`` of the torque
limits and the joint origins over the table at least ``clearance`` above it. A candidate
scores, in this order, the motions that fit, how close the others come (:func:`_progress`),
and the smallest conditioning :math:`\sigma` (:mod:`unified_ic.models.reach`) along the
motions that fit.

The search draws ``starts`` postures uniformly inside the limits (a fixed seed; another
batch, up to :data:`BATCHES`, while none fits every motion), keeps the best few and improves
them by random steps (:func:`_improve`): it maximises the worst-case conditioning along the
motions, a sampled search, not a proof of the optimum.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models.coordinates import JointCoordinates
from unified_ic.models.reach import Reach, arm_length, follow_motion, motion_steps
from unified_ic.validation import FloatArray

__all__ = ["HomeProblem", "HomeSearch", "Motion", "find_home", "tool_down", "tool_tilt_deg"]

_DOWN = np.array([0.0, 0.0, -1.0])
#: At most this many batches of ``starts`` random start postures while no home reaches every
#: motion.
BATCHES = 8
_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Motion:
    """A motion of the probe: offsets [m] from its home position, reached in order, over a
    table: ``floor`` = (height, (x_min, x_max, y_min, y_max)) [m], offsets from the probe at
    home (``None``: no table)."""

    name: str
    offsets: tuple[tuple[float, float, float], ...]
    floor: tuple[float, tuple[float, float, float, float]] | None = None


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
    """

    model: pin.Model
    frame: int
    axis: FloatArray
    motions: tuple[Motion, ...]
    torque_limit: FloatArray | None = None
    clearance: float = 0.02
    margin: float = 0.1
    gravity_fraction: float = 0.8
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


@dataclass(frozen=True)
class HomeSearch:
    r"""What :func:`find_home` found.

    Attributes:
        posture: The home [rad].
        conditioning: The smallest :math:`\sigma` along the motions it reaches.
        reaches: Each motion's :class:`~unified_ic.models.reach.Reach`, by name.
        unreached: The motions it does not reach within the conditions (the search prefers
            a home that reaches more of them, then the better conditioned one).
        naive_conditioning: :attr:`conditioning` of a plain inverse kinematics: the first
            tool-down posture of the search (from the middle of the joint limits, then from
            the random starts) that reaches as many motions.
        length: The arm's length :math:`L` [m] of the conditioning.
    """

    posture: FloatArray
    conditioning: float
    reaches: dict[str, Reach]
    unreached: tuple[str, ...]
    naive_conditioning: float
    length: float


def tool_tilt_deg(problem: HomeProblem, q: FloatArray) -> float:
    """The angle [deg] of the tool axis off the downward vertical at ``q``."""
    data = problem.model.createData()
    pin.forwardKinematics(problem.model, data, problem.configuration(q))
    rotation = pin.updateFramePlacement(problem.model, data, problem.frame).rotation
    return float(np.degrees(np.arccos(np.clip(-(rotation @ problem.axis)[2], -1.0, 1.0))))


def tool_down(problem: HomeProblem, start: FloatArray, iterations: int = 100) -> FloatArray | None:
    """The posture near ``start`` within the limits whose tool axis points down (to 1e-9),
    or ``None``."""
    model, frame, axis = problem.model, problem.frame, problem.axis
    data, limits = model.createData(), problem.limits
    q = np.clip(np.array(start, dtype=float), *limits)
    for _ in range(iterations):
        configuration = problem.configuration(q)
        jacobian = pin.computeFrameJacobian(model, data, configuration, frame, _WORLD_ALIGNED)
        pointing = pin.updateFramePlacement(model, data, frame).rotation @ axis
        error = pointing - _DOWN
        if np.abs(error).max() < 1e-9:
            return q
        rate = -pin.skew(pointing) @ jacobian[3:]  # d(R a)/dq = -[R a]x J_w
        normal = rate @ rate.T + 1e-6 * np.eye(3)
        q = np.clip(q - rate.T @ np.linalg.solve(normal, error), *limits)
    return None


def _evaluate(
    problem: HomeProblem, q: FloatArray, length: float
) -> tuple[tuple[int, float, float], dict[str, Reach]]:
    """The score of the home ``q``: how many motions it reaches within the conditions, how
    far it gets along the others (the sum of their fractions of steps reached), and the
    smallest conditioning along the motions it reaches (0 if none)."""
    followed: dict[tuple[object, ...], Reach] = {}  # motions that are the same are one
    reaches = {}
    for motion in problem.motions:
        key = (motion.offsets, motion.floor)
        if key not in followed:
            followed[key] = follow_motion(
                problem.model, problem.frame, q, motion.offsets, problem.limits, length,
                motion.floor,
            )  # fmt: skip
        reaches[motion.name] = followed[key]
    fit = [reach for reach in reaches.values() if _fits(problem, reach)]
    progress = sum(
        _progress(problem, motion, reach)
        for motion, reach in zip(problem.motions, reaches.values(), strict=True)
        if not _fits(problem, reach)
    )
    return (len(fit), progress, min((reach.worst for reach in fit), default=0.0)), reaches


def _progress(problem: HomeProblem, motion: Motion, reach: Reach) -> float:
    """How close a motion that does not fit comes to fitting, up to 1: the fraction of its
    steps reached; reached, 1 less the gravity torque's excess over its bound and the
    clearance missing (in units of the clearance)."""
    if not reach.reached:
        return len(reach.postures) / len(motion_steps(motion.offsets))
    missing = max(0.0, 1.0 - reach.lowest_joint_clearance / problem.clearance)
    excess = max(0.0, _gravity_ratio(problem, reach.postures) - problem.gravity_fraction)
    return 1.0 - min(1.0, missing + excess)


def _fits(problem: HomeProblem, reach: Reach) -> bool:
    """A motion reached within the conditions."""
    if not reach.reached or reach.lowest_joint_clearance < problem.clearance:
        return False
    return _gravity_ratio(problem, reach.postures) <= problem.gravity_fraction


def _gravity_ratio(problem: HomeProblem, postures: Sequence[FloatArray]) -> float:
    """The largest gravity torque over its limit at ``postures`` (0 without limits)."""
    if problem.torque_limit is None:
        return 0.0
    data, ratio = problem.model.createData(), 0.0
    for q in postures:
        gravity = pin.computeGeneralizedGravity(problem.model, data, problem.configuration(q))
        ratio = max(ratio, float(np.max(np.abs(gravity) / problem.torque_limit)))
    return ratio


_Candidate = tuple[tuple[int, float, float], FloatArray, dict[str, Reach]]


def _reach_key(candidate: _Candidate) -> tuple[int, float, float]:
    """More motions reached, then further along the others, then better conditioned."""
    return candidate[0]


def _home_key(candidate: _Candidate) -> tuple[int, float]:
    """More motions reached, then better conditioned along them."""
    return candidate[0][0], candidate[0][2]


def _candidate(problem: HomeProblem, start: FloatArray, length: float) -> _Candidate | None:
    q = tool_down(problem, start)
    if q is None:
        return None
    score, reaches = _evaluate(problem, q, length)
    return score, q, reaches


def find_home(
    problem: HomeProblem, *, starts: int = 48, keep: int = 3, steps: int = 60, seed: int = 0
) -> HomeSearch:
    """The best home the search finds (see the module docstring).

    Raises:
        InvalidParameterError: No start led to a tool-down posture that reaches a motion
            within the conditions.
    """
    rng = np.random.default_rng(seed)
    lower, upper = problem.limits
    low = np.where(np.isfinite(lower), lower, -np.pi)
    high = np.where(np.isfinite(upper), upper, np.pi)
    middle = 0.5 * (low + high)
    length = arm_length(problem.model, problem.frame, problem.configuration(middle))
    found = [_candidate(problem, middle, length)]
    for _ in range(BATCHES):  # more starts while no home reaches every motion
        found += [
            _candidate(problem, low + (high - low) * rng.uniform(size=low.size), length)
            for _ in range(starts)
        ]
        if max((c[0][0] for c in found if c is not None), default=0) == len(problem.motions):
            break
    ranked = sorted((c for c in found if c is not None and c[0][0] > 0), key=_reach_key)
    if not ranked:
        raise InvalidParameterError(
            "--tool", problem.model.frames[problem.frame].name,
            f"a probe that can point down and follow a scenario's motion "
            f"({', '.join(m.name for m in problem.motions)}) inside the joint limits from one of "
            f"{len(found)} start postures (no tool-down posture found: try another --tool, "
            "--offset or --arm-joints)",
        )  # fmt: skip
    improved = [_improve(problem, c, length, rng, steps) for c in ranked[::-1][:keep]]
    score, posture, reaches = max(improved, key=_home_key)
    plain = [c[0][2] for c in found if c is not None and c[0][0] == score[0]]
    return HomeSearch(
        posture=posture,
        conditioning=score[2],
        reaches=reaches,
        unreached=tuple(name for name, reach in reaches.items() if not _fits(problem, reach)),
        naive_conditioning=plain[0] if plain else 0.0,
        length=length,
    )


def _improve(
    problem: HomeProblem,
    candidate: _Candidate,
    length: float,
    rng: np.random.Generator,
    steps: int,
) -> _Candidate:
    """Random steps from ``candidate``'s home, each kept when it raises the score: first wide
    ones toward more of the motions (from 1 rad, shrinking after each failure), then a (1+1)
    evolution strategy toward the best conditioning (from 0.2 rad, growing after a success,
    shrinking after a failure)."""
    for scale, grow, key in ((1.0, 1.0, _reach_key), (0.2, 1.5, _home_key)):
        for _ in range(steps // 2):
            step = scale * rng.normal(size=candidate[1].size)
            trial = _candidate(problem, candidate[1] + step, length)
            if trial is not None and key(trial) > key(candidate):
                candidate, scale = trial, min(grow * scale, 1.0)
            else:
                scale *= 0.85
    return candidate
