"""A simulated Franka for a scenario: franky-sim behind the libfranka protocol, on loopback.

Two clocks:

- **lock-step**: the physics steps once per torque command that answers the latest state
  (before the first command of a motion, and while no motion runs, the last state is sent
  again every millisecond without a step, as libfranka needs states to start a motion). A
  run is then the same whatever the machine's load: two runs give bit-identical logs.
- **realtime**: franky-sim's own 1 kHz wall clock, as a real robot: a tick processes the
  commands that arrived, steps and sends the state; a tick without a new command reuses the
  last one. franky-sim's tick costs about 0.75 ms of Python here, so the server, not the
  client, is the side that runs late (docs/robot.md).
"""

from __future__ import annotations

import select
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from unified_ic.exceptions import MissingDependencyError, RobotConnectionError
from unified_ic.franka.protocol import COMMAND_PORT
from unified_ic.franka.sim_scene import PROBE_BODY, add_scene, contact_force, set_surface
from unified_ic.models.robot import RobotModel
from unified_ic.plants.table import Table

__all__ = ["SimulatedFranka", "SimulationRecord", "franky_sim"]

_TICK = 1e-3  # [s] the robot's period


def franky_sim() -> Any:
    """The franky-sim package, or one line saying what to install."""
    try:
        import franky_sim as package
        from franky_sim.mujoco_simulator import MujocoSimulator  # noqa: F401
    except ImportError as error:
        raise MissingDependencyError(
            f"franky-sim is not installed ({error}): pip install 'unified-ic[franka]'"
        ) from None
    return package


@dataclass
class SimulationRecord:
    """What the simulated robot did, one row per physics step.

    Attributes:
        t: Robot time [s].
        q: Joint positions [rad].
        contact_force: The table's normal force on the probe [N] (the truth a client's
            estimate is compared with).
        penetration: The probe's depth in the table [m].
        torque_control: Whether the step was under a client's torque control.
        reused: Ticks (realtime) that stepped on a command already used, for lack of a new one.
        ticks: Physics steps in all.
    """

    t: list[float] = field(default_factory=list)
    q: list[np.ndarray] = field(default_factory=list)
    contact_force: list[float] = field(default_factory=list)
    penetration: list[float] = field(default_factory=list)
    torque_control: list[bool] = field(default_factory=list)
    reused: int = 0
    ticks: int = 0

    def arrays(self) -> dict[str, np.ndarray]:
        """The record as arrays (for ``np.savez``)."""
        return {
            "t": np.array(self.t),
            "q": np.array(self.q).reshape(len(self.t), 7),
            "contact_force": np.array(self.contact_force),
            "penetration": np.array(self.penetration),
            "torque_control": np.array(self.torque_control, dtype=bool),
            "reused": np.array(self.reused),
            "ticks": np.array(self.ticks),
        }


def _version(package: Any) -> str:
    """franky-sim's release (its distribution's version)."""
    import importlib.metadata

    try:
        return importlib.metadata.version("franky-sim")
    except importlib.metadata.PackageNotFoundError:
        return str(getattr(package, "__version__", "?"))


class SimulatedFranka:
    """franky-sim's FR3 at ``host`` with ``robot``'s probe and ``table``
    (:mod:`unified_ic.franka.sim_scene`).

    Args:
        robot: The robot file's model (its home, its tool, its friction).
        table: The table in world coordinates (the robot's base at the origin).
        host: The loopback address to listen on.
        port: The TCP port (libfranka always connects to 1337: another port only for clients
            that can be told one; run several robots on other addresses of 127.0.0.0/8).
        friction_scale: Factor on the robot file's joint friction.
    """

    def __init__(
        self,
        robot: RobotModel,
        table: Table,
        host: str = "127.0.0.1",
        port: int = COMMAND_PORT,
        friction_scale: float = 1.0,
    ) -> None:
        package = franky_sim()
        from franky_sim.franka_robot_server import FrankaRobotServer
        from franky_sim.mujoco_simulator import MujocoSimulator

        self.table, self.host, self.port = table, host, port
        self.record = SimulationRecord()
        sim = MujocoSimulator()
        sim.init()
        franka = sim.add_robot(initial_q=tuple(float(v) for v in robot.home))
        franka._BaseRobot__has_gripper = False  # no gripper server: the probe is welded on
        add_scene(sim.scene, sim.worldbody, robot, table)
        self.sim, self.franka = sim, franka
        server = FrankaRobotServer(franka, [host])
        server._FrankaServer__command_port = port
        try:
            server.init()
        except OSError as error:
            raise RobotConnectionError(
                f"cannot listen on {host}:{port}: {error} (another simulated robot there? "
                "take another address of 127.0.0.0/8)"
            ) from None
        self.server = server
        sim.start()
        model = sim.model
        import mujoco

        dofs = [
            int(model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)])
            for name in (f"robot0_fr3_joint{i}" for i in range(1, 8))
        ]
        settings = robot.settings
        model.dof_frictionloss[dofs] = friction_scale * np.array(settings.coulomb_friction)
        model.dof_damping[dofs] = friction_scale * np.array(settings.viscous_friction)
        self._probe = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PROBE_BODY))
        self._surface: tuple[float, float, float] | None = None
        sim.register_pre_step_callback(lambda _: self._update_surface())
        sim.register_post_step_callback(lambda _: self._record())
        self._answered: int | None = None
        handle = server._handle_udp_command

        def note(data: bytes) -> None:  # the message id a command answers
            self._answered = int.from_bytes(data[:8], "little")
            handle(data)

        server._handle_udp_command = note
        self.version = _version(package)

    def _update_surface(self) -> None:
        x, y = (float(v) for v in self.sim.data.xpos[self._probe][:2])
        surface = self.table.properties_at(x, y)
        if surface != self._surface:
            set_surface(self.sim.model, *surface)
            self._surface = surface

    def _record(self) -> None:
        record, data = self.record, self.sim.data
        force, depth = contact_force(self.sim.model, data)
        record.ticks += 1
        record.t.append(record.ticks * _TICK)
        record.q.append(np.array(self.franka.inner_state.q))
        record.contact_force.append(force)
        record.penetration.append(depth)
        record.torque_control.append(self._in_torque_motion())

    @property
    def _next_id(self) -> int:
        next_id: int = self.server._FrankaServer__message_id
        return next_id

    def _in_torque_motion(self) -> bool:
        from franky_sim.franka_robot_server import ControlMode

        mode = self.server._FrankaRobotServer__control_mode
        return bool(self.server.current_motion_id) and mode == ControlMode.TORQUE

    def serve(self, *, lockstep: bool, until: float | None = None) -> None:
        """Serve until ``until`` (a ``time.monotonic()`` value) or an exception (Ctrl-C)."""
        if lockstep:
            self._serve_lockstep(until)
        else:
            self._serve_realtime(until)

    def _serve_realtime(self, until: float | None) -> None:
        server, sim = self.server, self.sim
        while until is None or time.monotonic() < until:
            start = time.perf_counter()
            server.process_commands()
            if self._in_torque_motion() and not server._FrankaRobotServer__has_new_command:
                self.record.reused += 1
            sim.step()
            server.send_state()
            time.sleep(max(0.0, _TICK - (time.perf_counter() - start)))

    def _serve_lockstep(self, until: float | None) -> None:
        server, sim = self.server, self.sim
        server.process_commands()
        sim.step()  # franky-sim's state components exist from the first step on
        sent = -1.0
        stepped_in_motion = False
        while until is None or time.monotonic() < until:
            server.process_commands()
            motion = self._in_torque_motion()
            if motion and self._answered is not None and self._answered == self._next_id - 1:
                sim.step()
                server.send_state()
                self._answered, sent, stepped_in_motion = None, time.perf_counter(), True
                continue
            if not motion:  # a command of an ended motion answers nothing any more
                stepped_in_motion, self._answered = False, None
            if not stepped_in_motion and time.perf_counter() - sent >= _TICK:
                server.send_state()  # the same state again: no step
                sent = time.perf_counter()
                continue
            self._wait(max(0.0, _TICK - (time.perf_counter() - sent)))

    def _wait(self, timeout: float) -> None:
        """Until a command may have come (a datagram or a TCP message), at most ``timeout``."""
        sockets = [
            s
            for s in (
                self.server._FrankaServer__udp_socket,
                self.server._FrankaServer__tcp_socket,
                self.server._FrankaServer__server_socket,
            )
            if s is not None
        ]
        if sockets:
            select.select(sockets, [], [], min(timeout, 5e-4))
        else:
            time.sleep(min(timeout, 5e-4))

    def close(self) -> None:
        """Close the sockets and the simulation."""
        try:
            self.server.cleanup()
        finally:
            self.sim.cleanup()
