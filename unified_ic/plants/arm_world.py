r"""The arm in PyBullet, torque-controlled at the sampling period, touching a table.

Set-up (see ../shared/notes/measured-facts.md for why each step is needed):

- the robot's derived URDF (absolute mesh paths, locked fingers, the probe) is loaded with
  the inertias of the file (``URDF_USE_INERTIA_FROM_FILE``); PyBullet's default joint and
  link damping are zeroed; the default velocity motors are disabled;
- joint friction: Coulomb friction by velocity motors with target 0 and maximum force
  :math:`F_{c,i}` (a constraint, so the arm truly sticks), viscous friction
  :math:`-c_{v,i} \dot q_i` added to the commanded torque;
- the table is a static box whose contact stiffness and damping are PyBullet's soft contact.
  The spherical probe touches it at a single point, so the probe feels the stiffness that is
  set (with ``contactSlop = 0``; the tests measure it). Patches are regions of the top with
  other properties: before every step the surface takes the properties of the point below
  the probe, so a patch is flush with the table and has no seams;
- the wrist force/torque sensor is PyBullet's joint reaction of the probe mount, tared for
  the probe's own weight, expressed in the world frame at the probe centre, and passed
  through the sensor model (delay, noise, bias) of :class:`WrenchSensor`.
"""

from __future__ import annotations

import contextlib
import math
import os

import numpy as np

from unified_ic.exceptions import DimensionError, InvalidParameterError, UnifiedICError
from unified_ic.models.robot import RobotModel
from unified_ic.plants import contacts
from unified_ic.plants._pybullet import pybullet
from unified_ic.plants.arm_body import load_arm, wrist_wrench
from unified_ic.plants.base import Plant
from unified_ic.plants.sensors import WrenchSensor
from unified_ic.plants.table import Table
from unified_ic.task import WrenchMeasurement
from unified_ic.validation import FloatArray, check_nonnegative, check_positive

__all__ = ["GRAVITY", "ArmTableWorld", "SimulatorError", "table_placement"]

#: Gravitational acceleration [m/s^2] along world z.
GRAVITY = -9.81


class SimulatorError(UnifiedICError, RuntimeError):
    """PyBullet could not be started or used as asked."""


def table_placement(table: Table | None) -> tuple[object, ...] | None:
    """A table's height, centre, size and thickness (what its body in PyBullet is built of)."""
    return None if table is None else (table.height, table.center, table.size, table.thickness)


class ArmTableWorld(Plant):
    """A torque-controlled arm with a probe, and a table with patches, in PyBullet.

    Args:
        robot: The robot (its derived URDF and settings); the simulation always uses the
            URDF's true inertias, whatever the ``inertia_scale`` of this model.
        table: The table, or ``None`` for free space.
        dt: Sampling period and physics time step [s].
        sensor: Model of the wrist sensor (6 axes); default ideal.
        friction: Simulate the robot's joint friction (from its settings).
        friction_scale: Factor on those friction torques, >= 0.
        payload_mass: Extra mass [kg] at the probe centre, unknown to the sensor tare and to
            the controller's model (model uncertainty).
        initial_posture: Posture [rad] of :meth:`reset` (default: the robot's home).
        gui: Open PyBullet's own window (needs a display).
        solver_residual: PyBullet's ``solverResidualThreshold`` (1e-9 removes the contact
            solver's limit cycle).
    """

    def __init__(
        self,
        robot: RobotModel,
        table: Table | None = None,
        *,
        dt: float = 1e-3,
        sensor: WrenchSensor | None = None,
        friction: bool = True,
        friction_scale: float = 1.0,
        payload_mass: float = 0.0,
        initial_posture: FloatArray | None = None,
        gui: bool = False,
        solver_residual: float = 1e-9,
    ) -> None:
        self.robot = robot
        self.settings = robot.settings
        self.table = table
        self.dt = check_positive("dt", dt)
        self.sensor = self._fitting(sensor if sensor is not None else WrenchSensor(self.dt, 6))
        self.friction_scale = (
            check_nonnegative("friction_scale", friction_scale) if friction else 0.0
        )
        self.payload_mass = check_nonnegative("payload_mass", payload_mass)
        dof = self.settings.dof
        self.initial_posture = np.array(
            self.settings.home if initial_posture is None else initial_posture, dtype=float
        )
        if self.initial_posture.shape != (dof,):
            raise DimensionError("initial_posture", self.initial_posture.shape, f"({dof},)")
        self.coulomb = self.friction_scale * np.array(self.settings.coulomb_friction)
        self.viscous = self.friction_scale * np.array(self.settings.viscous_friction)
        self._client = self._connect(gui)
        self._setup(check_positive("solver_residual", solver_residual), gui)
        self.reset()

    # -- set-up ------------------------------------------------------------------------
    def _connect(self, gui: bool) -> int:
        if gui and not os.environ.get("DISPLAY"):
            raise SimulatorError(
                "PyBullet's GUI needs a display (DISPLAY is not set); run headless"
            )
        client = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        if client < 0:
            raise SimulatorError("could not start a PyBullet physics server")
        return int(client)

    def _setup(self, solver_residual: float, visual: bool) -> None:
        client = self._client
        pybullet.resetSimulation(physicsClientId=client)
        pybullet.setGravity(0.0, 0.0, GRAVITY, physicsClientId=client)
        pybullet.setTimeStep(self.dt, physicsClientId=client)
        pybullet.setPhysicsEngineParameter(
            solverResidualThreshold=solver_residual, contactSlop=0.0, physicsClientId=client
        )
        self.body, self.arm_indices, self.tool_link, self.link_names = load_arm(
            client, self.robot, coulomb=self.coulomb, payload_mass=self.payload_mass,
            visual=visual,
        )  # fmt: skip
        self._queried_joints = [*self.arm_indices, self.tool_link]
        self.table_body = -1 if self.table is None else contacts.table_body(client, self.table)
        self._surface: tuple[float, float, float] | None = None
        self._tool_center: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._tool_weight = self.settings.tool.mass * GRAVITY  # its z component [N], a float
        self._built_state = pybullet.saveState(physicsClientId=client)

    @property
    def client(self) -> int:
        """PyBullet's physics client of this world (for queries beyond this interface)."""
        return self._client

    def _fitting(self, sensor: WrenchSensor) -> WrenchSensor:
        if sensor.dimension != 6 or abs(sensor.dt - self.dt) > 1e-12:
            raise InvalidParameterError(
                "sensor", f"{sensor.dimension} axes at dt {sensor.dt}",
                f"6 axes at the world's dt = {self.dt}",
            )  # fmt: skip
        return sensor

    def rebuild(self, table: Table | None, sensor: WrenchSensor) -> None:
        """Make this world the one a new build with ``table`` and ``sensor`` (and the same
        robot, friction, payload and time step) would make, at a fraction of its cost: the
        simulator goes back to the state saved when it was built (contact caches included),
        the table takes the new contact properties and patches, the sensor is replaced, and
        the arm is reset.

        Raises:
            InvalidParameterError: ``table`` is placed or sized differently, or the sensor
                does not fit the world.
        """
        built = table_placement(self.table)
        if table_placement(table) != built:
            raise InvalidParameterError(
                "table", table_placement(table), f"this world's placement and size {built}"
            )
        sensor = self._fitting(sensor)
        pybullet.restoreState(stateId=self._built_state, physicsClientId=self._client)
        self.table, self.sensor = table, sensor
        self.reset()

    # -- Plant interface ---------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._samples * self.dt

    def reset(self, posture: FloatArray | None = None, velocity: FloatArray | None = None) -> None:
        """Put the arm at ``posture`` (default: ``initial_posture``) with joint ``velocity``
        (default: at rest) at time 0."""
        q0 = self.initial_posture if posture is None else np.asarray(posture, dtype=float)
        if q0.shape != self.initial_posture.shape:
            raise DimensionError("posture", q0.shape, f"{self.initial_posture.shape}")
        v0 = np.zeros_like(q0) if velocity is None else np.asarray(velocity, dtype=float)
        if v0.shape != q0.shape:
            raise DimensionError("velocity", v0.shape, f"{q0.shape}")
        for index, angle, rate in zip(self.arm_indices, q0, v0, strict=True):
            pybullet.resetJointState(
                self.body, index, float(angle), float(rate), physicsClientId=self._client
            )
        self._samples = 0
        self._surface = None
        self.sensor.reset()
        self._read(stepped=False)

    def step(self, command: FloatArray) -> None:
        """Apply joint torques ``command`` [N m] (held over one step) and advance ``dt``."""
        torque = np.asarray(command, dtype=float)
        if torque.shape != self._velocity.shape:
            raise DimensionError("command", torque.shape, f"{self._velocity.shape}")
        applied = (torque - self.viscous * self._velocity).tolist()
        if not math.isfinite(sum(applied)):  # a nan or inf anywhere makes the sum non-finite
            raise InvalidParameterError("command", torque.tolist(), "finite joint torques")
        if self.table is not None:
            self._update_surface()
        pybullet.setJointMotorControlArray(
            self.body, self.arm_indices, pybullet.TORQUE_CONTROL, forces=applied,
            physicsClientId=self._client,
        )  # fmt: skip
        pybullet.stepSimulation(physicsClientId=self._client)
        self._samples += 1
        self._read()

    def read_state(self) -> tuple[FloatArray, FloatArray]:
        """Joint positions [rad] and velocities [rad/s] (copies)."""
        return self._position.copy(), self._velocity.copy()

    def read_sensor(self) -> WrenchMeasurement:
        """The wrist sensor's wrench on the probe, world frame, at the probe centre."""
        return self._measurement

    def close(self) -> None:
        """Disconnect from the physics server."""
        if self._client >= 0 and pybullet.isConnected(physicsClientId=self._client):
            pybullet.disconnect(physicsClientId=self._client)
        self._client = -1

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # interpreter shutdown
            self.close()

    # -- ground truth ------------------------------------------------------------------
    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """Probe centre [m] and orientation (3 x 3) in the world, from the simulator."""
        state = pybullet.getLinkState(
            self.body, self.tool_link, computeForwardKinematics=True, physicsClientId=self._client
        )
        rotation = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        return np.array(state[4]), rotation

    def contact_wrench(self) -> FloatArray:
        """True wrench of the table on the probe (world frame, at the probe centre) [N, N m],
        summed over PyBullet's contact points (none before the first step after a reset:
        PyBullet computes contacts in a step, and would still report the last run's)."""
        if self.table_body < 0 or self._samples == 0:
            return np.zeros(6)
        return contacts.probe_wrench(
            self._client, self.body, self.table_body, self.tool_link, self.tool_pose()[0]
        )

    def table_contact(self) -> tuple[FloatArray, float, dict[str, float]]:
        """From the last step, in one query: the true contact force of the table on the probe
        (world frame) [N], the probe's penetration [m], and the table's normal force [N] on
        each robot link other than the probe that touches it (by link name; empty when only
        the probe does). Cheaper than :meth:`contact_wrench`. Before the first step after a
        reset there is no contact force yet (PyBullet computes contacts in a step, and would
        still report those of the run before a reset)."""
        if self.table is None:
            return np.zeros(3), 0.0, {}
        if self._samples == 0:
            return np.zeros(3), self._depth(self._tool_center[2]), {}
        force, others = contacts.table_forces(
            self._client, self.body, self.table_body, self.tool_link
        )
        names = self.link_names
        return (
            force, self._depth(self._tool_center[2]),
            {names[link]: value for link, value in others.items()} if others else {},
        )  # fmt: skip

    def probe_contact(self) -> tuple[FloatArray, float]:
        """The first two of :meth:`table_contact`: the probe's contact force and depth."""
        force, depth, _ = self.table_contact()
        return force, depth

    def other_contacts(self) -> dict[str, float]:
        """The last of :meth:`table_contact`: the normal force on each other link."""
        return self.table_contact()[2]

    def penetration(self) -> float:
        """Depth [m] of the probe in the surface (0 when not touching)."""
        return 0.0 if self.table is None else self._depth(float(self.tool_pose()[0][2]))

    def _depth(self, center_height: float) -> float:
        assert self.table is not None
        return max(0.0, self.table.height + self.settings.tool.radius - center_height)

    # -- internals ---------------------------------------------------------------------
    def _update_surface(self) -> None:
        assert self.table is not None  # only called with a table
        if self._surface is not None and not self.table.patches:
            return  # a uniform table (frozen): its properties are set already
        surface = self.table.properties_at(self._tool_center[0], self._tool_center[1])
        if surface != self._surface:
            stiffness, damping, friction = surface
            pybullet.changeDynamics(
                self.table_body, -1, contactStiffness=stiffness, contactDamping=damping,
                lateralFriction=friction, physicsClientId=self._client,
            )  # fmt: skip
            self._surface = surface

    def _read(self, *, stepped: bool = True) -> None:
        reaction, orientation = self._query(stepped=stepped)
        self._sense(reaction, orientation, stepped=stepped)

    def _query(self, *, stepped: bool = True) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Read the simulator after a step: the joint state, the probe mount's reaction and
        the probe's pose (its centre kept; the reaction and orientation returned)."""
        client = self._client
        # one query for the arm joints and the probe mount (whose reaction is the sensor)
        states = pybullet.getJointStates(self.body, self._queried_joints, physicsClientId=client)
        positions, velocities, reactions, _ = zip(*states, strict=True)
        self._position = np.array(positions[:-1])
        self._velocity = np.array(velocities[:-1])
        # after a step PyBullet's link frames are current; after a reset they must be computed
        state = pybullet.getLinkState(
            self.body, self.tool_link, computeForwardKinematics=not stepped, physicsClientId=client
        )
        self._tool_center = state[4]
        return reactions[-1], state[5]

    def _sense(
        self, reaction: tuple[float, ...], orientation: tuple[float, ...], *, stepped: bool = True
    ) -> None:
        """The wrist sensor's sample from the mount's ``reaction`` (probe frame) and the probe's
        ``orientation`` (quaternion): tared, in the world frame, through the sensor model."""
        # PyBullet reports reactions only after a step: before, the sensor reads the arm at
        # rest, the untared payload's weight alone (as after a step at rest)
        if stepped:
            wrench = wrist_wrench(reaction, orientation, self._tool_weight)
        else:
            wrench = np.zeros(6)
            wrench[2] = self.payload_mass * GRAVITY
        self._tared_wrench = wrench
        self._measurement = self.sensor.measure(wrench)

    def __repr__(self) -> str:
        table = "no table" if self.table is None else f"table k = {self.table.stiffness:g} N/m"
        return f"ArmTableWorld({self.settings.name}, {table}, dt = {self.dt:g} s)"
