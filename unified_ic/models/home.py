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
limits and the links over the table (boxes around their collision shapes, or the joint
origins) at least ``clearance`` above it. A candidate
scores, in this order, the motions that fit, how close the others come (:func:`_progress`),
and the smallest conditioning :math:`\sigma` (:mod:`unified_ic.models.reach`) along the
motions that fit.

The search draws ``starts`` postures uniformly inside the limits (a fixed seed; another
batch, up to :data:`BATCHES`, while none fits every motion), keeps the best few and improves
them by random steps (:func:`_improve`): it maximises the worst-case conditioning along the
motions, a sampled search, not a proof of the optimum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models.home_problem import HomeProblem, Motion, Score, evaluate, fits
from unified_ic.models.reach import Reach, arm_length
from unified_ic.validation import FloatArray

__all__ = ["HomeProblem", "HomeSearch", "Motion", "find_home", "tool_down", "tool_tilt_deg"]

_DOWN = np.array([0.0, 0.0, -1.0])
#: At most this many batches of ``starts`` random start postures while no home reaches every
#: motion.
BATCHES = 8
_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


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


_Candidate = tuple[Score, FloatArray, dict[str, Reach]]


def _score(candidate: _Candidate) -> Score:
    return candidate[0]


def _candidate(problem: HomeProblem, start: FloatArray, length: float) -> _Candidate | None:
    q = tool_down(problem, start)
    if q is None:
        return None
    score, reaches = evaluate(problem, q, length)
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
    ranked = sorted((c for c in found if c is not None and c[0][0] > 0), key=_score)
    if not ranked:
        raise InvalidParameterError(
            "--tool", problem.model.frames[problem.frame].name,
            f"a probe that can point down and follow a scenario's motion "
            f"({', '.join(m.name for m in problem.motions)}) inside the joint limits from one of "
            f"{len(found)} start postures (no tool-down posture found: try another --tool, "
            "--offset or --arm-joints)",
        )  # fmt: skip
    improved = [_improve(problem, c, length, rng, steps) for c in ranked[::-1][:keep]]
    score, posture, reaches = max(improved, key=_score)
    plain = [c[0][3] for c in found if c is not None and c[0][0] == score[0]]
    return HomeSearch(
        posture=posture,
        conditioning=score[3],
        reaches=reaches,
        unreached=tuple(m.name for m in problem.motions if not fits(problem, reaches[m.name])),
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
    ones (from 1 rad, shrinking after each failure: other regions, other motions), then a
    (1+1) evolution strategy (from 0.2 rad, growing after a success, shrinking after a
    failure)."""
    for scale, grow in ((1.0, 1.0), (0.2, 1.5)):
        for _ in range(steps // 2):
            step = scale * rng.normal(size=candidate[1].size)
            trial = _candidate(problem, candidate[1] + step, length)
            if trial is not None and trial[0] > candidate[0]:
                candidate, scale = trial, min(grow * scale, 1.0)
            else:
                scale *= 0.85
    return candidate
