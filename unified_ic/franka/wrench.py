"""Where the wrench of the admittance law comes from on a Franka: the robot's estimate, or a
momentum observer.

Both give the external wrench *on* the robot at the task frame's origin (the probe centre),
in world (base) axes: what the simulated wrist sensor measures, so that the controller's
sensor monitor and laws take it as they take a sensor's. The stamp of each sample is the
robot's time in milliseconds: a state the robot sends again is not fresh.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from unified_ic.franka import WRENCH_SOURCES
from unified_ic.franka.observer import MomentumObserver
from unified_ic.models.robot import RobotModel
from unified_ic.task import WrenchMeasurement
from unified_ic.validation import FloatArray

__all__ = [
    "WRENCH_SOURCES",
    "ObserverWrench",
    "RobotState",
    "RobotWrench",
    "WrenchSource",
    "robot_wrench",
    "wrench_source",
]


class RobotState(Protocol):
    """The fields of libfranka's robot state the wrench sources read (``pylibfranka``'s
    ``RobotState`` has them)."""

    q: list[float]
    dq: list[float]
    tau_J: list[float]  # noqa: N815 - libfranka's names
    O_F_ext_hat_K: list[float]
    O_T_EE: list[float]
    EE_T_K: list[float]


class WrenchSource(Protocol):
    """A wrench per robot state."""

    name: str

    def reset(self) -> None:
        """Start again (a new motion)."""

    def measure(self, state: RobotState, stamp: int) -> WrenchMeasurement:
        """The wrench [N, N m] of ``state``, stamped ``stamp``."""
        ...


def _matrix(column_major: list[float]) -> FloatArray:
    """A 4 x 4 homogeneous transform from libfranka's 16 numbers (column-major)."""
    return np.asarray(column_major, dtype=float).reshape(4, 4).T


def robot_wrench(
    O_F_ext_hat_K: FloatArray, O_T_EE: FloatArray, EE_T_K: FloatArray, point: FloatArray
) -> FloatArray:
    r"""The external wrench on the robot at ``point`` [m] (base frame) from libfranka's
    ``O_F_ext_hat_K``: the estimated wrench on the stiffness frame K, in base axes, with
    libfranka's sign ("forces applied by the robot to the environment are positive"), so
    :math:`F = -\hat F_K` and the moment moves from K's origin to ``point``:
    :math:`m = m_K + (p_K - p) \times f`. ``O_T_EE`` and ``EE_T_K`` are 4 x 4."""
    estimate = -np.asarray(O_F_ext_hat_K, dtype=float)
    origin = (np.asarray(O_T_EE) @ np.asarray(EE_T_K))[:3, 3]
    force, moment = estimate[:3], estimate[3:]
    return np.concatenate([force, moment + np.cross(origin - np.asarray(point), force)])


class RobotWrench:
    """The robot's own estimate ``O_F_ext_hat_K`` (:func:`robot_wrench`), at the probe.

    Args:
        model: The controller's model (where the probe is at the state's q).
    """

    name = "robot"

    def __init__(self, model: RobotModel) -> None:
        self.model = model

    def reset(self) -> None:
        """Nothing to reset: each state carries its estimate."""

    def measure(self, state: RobotState, stamp: int) -> WrenchMeasurement:
        """The estimate of ``state`` at the probe."""
        point = self.model.frame_pose(np.asarray(state.q, dtype=float)).translation
        wrench = robot_wrench(
            np.asarray(state.O_F_ext_hat_K), _matrix(state.O_T_EE), _matrix(state.EE_T_K), point
        )
        return WrenchMeasurement(wrench, None, stamp)


class ObserverWrench:
    """A :class:`~unified_ic.franka.observer.MomentumObserver` on q, dq and ``tau_J``, the
    joint torque of the last period (measured by a Franka's joint torque sensors; on
    franky-sim the applied command plus its gravity torque).

    Args:
        model: The controller's model.
        dt: The sampling period [s].
        gain: The observer's gain [1/s] (default
            :data:`~unified_ic.franka.observer.DEFAULT_OBSERVER_GAIN`).
    """

    name = "observer"

    def __init__(self, model: RobotModel, dt: float, gain: float | None = None) -> None:
        self.observer = (
            MomentumObserver(model, dt) if gain is None else MomentumObserver(model, dt, gain)
        )

    def reset(self) -> None:
        """Start the observer again."""
        self.observer.reset()

    def measure(self, state: RobotState, stamp: int) -> WrenchMeasurement:
        """The observed wrench at the probe after ``state``."""
        q = np.asarray(state.q, dtype=float)
        self.observer.update(q, np.asarray(state.dq, dtype=float), np.asarray(state.tau_J))
        return WrenchMeasurement(self.observer.wrench(q), None, stamp)


def wrench_source(name: str, model: RobotModel, dt: float) -> WrenchSource:
    """The wrench source ``name`` (one of :data:`WRENCH_SOURCES`)."""
    if name == "observer":
        return ObserverWrench(model, dt)
    if name == "robot":
        return RobotWrench(model)
    from unified_ic.exceptions import UnknownNameError

    raise UnknownNameError("wrench source", name, WRENCH_SOURCES)
