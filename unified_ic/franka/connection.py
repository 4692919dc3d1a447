"""Connecting to a Franka through pylibfranka, with every check before anything is sent.

The order: the robot file (7 joints), pylibfranka's protocol version, the host (reachable,
a Franka, that version: :func:`~unified_ic.franka.protocol.probe_robot`), then pylibfranka
connects and reads one state: the robot idle, its flange where the robot file's model puts
it at the robot's joint positions (the robot file describes this robot), and the arm at the
robot file's home. Only then is the tool's load set and torque control started.
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np

from unified_ic.exceptions import MissingDependencyError, RobotConnectionError
from unified_ic.franka.protocol import libfranka_server_version, probe_robot
from unified_ic.franka.wrench import _matrix
from unified_ic.models.robot import RobotModel

__all__ = [
    "FLANGE_TOLERANCE",
    "FRANKA_JOINTS",
    "HOME_TOLERANCE",
    "FrankaConnection",
    "check_robot_file",
    "pylibfranka",
]

#: A Franka's joints.
FRANKA_JOINTS = 7
#: The largest distance of any joint from the robot file's home at the start [rad].
HOME_TOLERANCE = 0.05
#: The largest distance of the robot's flange from the model's tool mount at the robot's q [m].
FLANGE_TOLERANCE = 0.005


def pylibfranka() -> Any:
    """The pylibfranka package, or one line saying what to install."""
    try:
        import pylibfranka as package
    except ImportError as error:
        raise MissingDependencyError(
            f"pylibfranka is not installed ({error}): pip install 'unified-ic[franka]'"
        ) from None
    return package


def check_robot_file(model: RobotModel) -> None:
    """The robot file drives a Franka: 7 arm joints."""
    settings = model.settings
    if settings.dof != FRANKA_JOINTS:
        raise RobotConnectionError(
            f"the robot file {settings.source or settings.name} has {settings.dof} arm joints "
            f"({', '.join(settings.arm_joints)}); a Franka has {FRANKA_JOINTS}: take a Franka's "
            "robot file (--robot fr3 or panda)"
        )


class FrankaConnection:
    """A connected Franka, checked against ``model`` (nothing is sent before the checks).

    Args:
        host: The robot's address.
        model: The controller's model (the robot file).
        realtime: libfranka's ``RealtimeConfig``: ``"enforce"`` (a real-time kernel is
            required, libfranka's default) or ``"ignore"``.
        timeout: Of each step of the protocol probe [s].

    Attributes:
        robot: The ``pylibfranka.Robot``.
        state: The first state read.
        version: The robot server version.
    """

    def __init__(
        self, host: str, model: RobotModel, realtime: str = "enforce", timeout: float = 3.0
    ) -> None:
        check_robot_file(model)
        package = pylibfranka()
        self.version = libfranka_server_version(package.__version__)
        probe_robot(host, self.version, timeout)
        self.package, self.host, self.model = package, host, model
        #: pylibfranka's exceptions (its bindings derive each from RuntimeError alone)
        self.errors: tuple[type[BaseException], ...] = tuple(
            getattr(package, name) for name in (
                "FrankaException", "NetworkException", "ControlException", "CommandException",
                "InvalidOperationException", "RealtimeException",
            ) if hasattr(package, name)
        )  # fmt: skip
        config = (
            package.RealtimeConfig.kEnforce if realtime == "enforce"
            else package.RealtimeConfig.kIgnore
        )  # fmt: skip
        try:
            self.robot = package.Robot(host, config)
        except package.RealtimeException as error:
            raise RobotConnectionError(
                f"{error} (on a machine without a real-time kernel: --realtime-config ignore)"
            ) from None
        except self.errors as error:
            raise RobotConnectionError(f"cannot connect to the robot at {host}: {error}") from None
        try:
            self.state = self.robot.read_once()
        except self.errors as error:
            raise RobotConnectionError(f"the robot at {host} sends no state: {error}") from None
        self._check_state()

    def _check_state(self) -> None:
        state, model, package = self.state, self.model, self.package
        q = np.asarray(state.q, dtype=float)
        if state.robot_mode != package.RobotMode.Idle:
            raise RobotConnectionError(
                f"the robot at {self.host} is in mode {state.robot_mode.name}, not Idle (in "
                "Desk: unlock the joints, release the stop button, recover from errors)"
            )
        # the flange of the robot (its pose O_T_EE times F_T_EE^-1) against the tool's mount
        flange = _matrix(state.O_T_EE) @ np.linalg.inv(_matrix(state.F_T_EE))
        mount = model.frame_pose(q, model.settings.tool.parent).translation
        distance = float(np.linalg.norm(flange[:3, 3] - mount))
        if distance > FLANGE_TOLERANCE:
            raise RobotConnectionError(
                f"the robot file {model.settings.name} does not describe the robot at "
                f"{self.host}: at its joint positions the robot's flange is {distance * 1e3:.1f}"
                f" mm from the model's {model.settings.tool.parent} (at most "
                f"{FLANGE_TOLERANCE * 1e3:g} mm)"
            )
        offset = np.abs(q - model.home)
        joint = int(np.argmax(offset))
        if offset[joint] > HOME_TOLERANCE:
            raise RobotConnectionError(
                f"the robot is {offset[joint]:.3f} rad from the robot file's home at joint "
                f"{joint + 1} (q = [{', '.join(f'{v:.3f}' for v in q)}]; at most "
                f"{HOME_TOLERANCE:g} rad): move it to its home first"
            )

    def set_tool_load(self) -> None:
        """Tell the robot the tool's mass, centre (in the flange frame) and inertia, so that
        its gravity compensation includes the tool (a solid sphere at the task frame)."""
        model, state = self.model, self.state
        tool = model.settings.tool
        flange = _matrix(state.O_T_EE) @ np.linalg.inv(_matrix(state.F_T_EE))
        centre = model.frame_pose(np.asarray(state.q, dtype=float)).translation
        in_flange = np.linalg.solve(flange, np.append(centre, 1.0))[:3]
        inertia = 0.4 * tool.mass * tool.radius**2
        self.robot.set_load(tool.mass, in_flange.tolist(), (inertia * np.eye(3)).ravel().tolist())

    def start_torque_control(self) -> Any:
        """Start torque control: the ``ActiveControlBase`` (``readOnce`` / ``writeOnce``)."""
        return self.robot.start_torque_control()

    def torques(self, torque: np.ndarray, finished: bool = False) -> Any:
        """A ``pylibfranka.Torques`` command."""
        command = self.package.Torques(torque.tolist())
        command.motion_finished = finished
        return command

    def stop(self) -> None:
        """Tell the robot to stop its motion (errors of a lost connection are swallowed)."""
        with contextlib.suppress(Exception):  # the connection may be gone: nothing more to say
            self.robot.stop()
