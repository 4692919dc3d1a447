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

import os

import numpy as np

from unified_ic.exceptions import UnifiedICError
from unified_ic.models.robot import RobotModel
from unified_ic.plants import contacts
from unified_ic.plants._pybullet import pybullet
from unified_ic.plants.arm_body import load_arm, wrist_wrench
from unified_ic.plants.base import GRAVITY, ArmWorld, table_placement
from unified_ic.plants.engines import DEFAULT_SOLVER_RESIDUAL
from unified_ic.plants.sensors import WrenchSensor
from unified_ic.plants.table import Table
from unified_ic.validation import FloatArray, check_positive

__all__ = ["GRAVITY", "ArmTableWorld", "SimulatorError", "table_placement"]


class SimulatorError(UnifiedICError, RuntimeError):
    """PyBullet could not be started or used as asked."""


class ArmTableWorld(ArmWorld):
    """A torque-controlled arm with a probe, and a table with patches, in PyBullet.

    Args:
        robot, table, dt, sensor, friction, friction_scale, payload_mass, initial_posture:
            As :class:`~unified_ic.plants.base.ArmWorld`.
        gui: Open PyBullet's own window (needs a display).
        solver_residual: PyBullet's ``solverResidualThreshold`` (1e-9 removes the contact
            solver's limit cycle).
    """

    engine = "pybullet"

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
        solver_residual: float = DEFAULT_SOLVER_RESIDUAL,
    ) -> None:
        super().__init__(
            robot, table, dt=dt, sensor=sensor, friction=friction, friction_scale=friction_scale,
            payload_mass=payload_mass, initial_posture=initial_posture,
        )  # fmt: skip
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
        self._built_state = pybullet.saveState(physicsClientId=client)

    @property
    def client(self) -> int:
        """PyBullet's physics client of this world (for queries beyond this interface)."""
        return self._client

    def _restore(self) -> None:
        """Back to the state saved when the world was built (contact caches included)."""
        pybullet.restoreState(stateId=self._built_state, physicsClientId=self._client)

    # -- Plant interface ---------------------------------------------------------------
    def reset(self, posture: FloatArray | None = None, velocity: FloatArray | None = None) -> None:
        """Put the arm at ``posture`` (default: ``initial_posture``) with joint ``velocity``
        (default: at rest) at time 0."""
        q0, v0 = self._reset_state(posture, velocity)
        for index, angle, rate in zip(self.arm_indices, q0, v0, strict=True):
            pybullet.resetJointState(
                self.body, index, float(angle), float(rate), physicsClientId=self._client
            )
        self._read(stepped=False)

    def step(self, command: FloatArray) -> None:
        """Apply joint torques ``command`` [N m] (held over one step) and advance ``dt``."""
        applied = self._applied(command)
        if self.table is not None:
            self._update_surface()
        pybullet.setJointMotorControlArray(
            self.body, self.arm_indices, pybullet.TORQUE_CONTROL, forces=applied,
            physicsClientId=self._client,
        )  # fmt: skip
        pybullet.stepSimulation(physicsClientId=self._client)
        self._samples += 1
        self._read()

    def close(self) -> None:
        """Disconnect from the physics server."""
        if self._client >= 0 and pybullet.isConnected(physicsClientId=self._client):
            pybullet.disconnect(physicsClientId=self._client)
        self._client = -1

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

    def joint_terms(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """PyBullet's mass matrix and gravity torques at posture ``q`` [rad]."""
        angles = np.asarray(q, dtype=float).tolist()
        client, zeros = self._client, [0.0] * len(angles)
        mass = pybullet.calculateMassMatrix(self.body, angles, physicsClientId=client)
        gravity = pybullet.calculateInverseDynamics(
            self.body, angles, zeros, zeros, physicsClientId=client
        )
        return np.array(mass), np.array(gravity)

    # -- internals ---------------------------------------------------------------------
    def _set_surface(self, stiffness: float, damping: float, friction: float) -> None:
        pybullet.changeDynamics(
            self.table_body, -1, contactStiffness=stiffness, contactDamping=damping,
            lateralFriction=friction, physicsClientId=self._client,
        )  # fmt: skip

    def _read(self, *, stepped: bool = True) -> None:
        reaction, orientation = self._query(stepped=stepped)
        # PyBullet reports reactions only after a step: the sensor reads 0 before
        wrench = (
            wrist_wrench(reaction, orientation, self._tool_weight) if stepped
            else self._resting_wrench()
        )  # fmt: skip
        self._sense(wrench)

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

    def __repr__(self) -> str:
        table = "no table" if self.table is None else f"table k = {self.table.stiffness:g} N/m"
        return f"ArmTableWorld({self.settings.name}, {table}, dt = {self.dt:g} s)"
