"""The interfaces of simulated plants: :class:`Plant` (the 1-DoF mass and the arms), and
:class:`ArmWorld`, an arm with a probe and a table in a physics engine (PyBullet's
:class:`~unified_ic.plants.arm_world.ArmTableWorld`, MuJoCo's
:class:`~unified_ic.plants.mujoco_world.MujocoArmWorld`): the runner, the sweeps, the checks
and the metrics see only this interface, so they never know which engine runs."""

from __future__ import annotations

import contextlib
import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from unified_ic.exceptions import DimensionError, InvalidParameterError
from unified_ic.plants.sensors import WrenchSensor
from unified_ic.plants.table import Table
from unified_ic.task import WrenchMeasurement
from unified_ic.validation import FloatArray, check_nonnegative, check_positive

if TYPE_CHECKING:
    from unified_ic.models.robot import RobotModel

__all__ = ["GRAVITY", "ArmWorld", "Plant", "table_placement"]

#: Gravitational acceleration [m/s^2] along world z (every engine's).
GRAVITY = -9.81


class Plant(ABC):
    """A simulated system stepped at the controller's sampling period.

    The command is held over one sample (zero-order hold). The sensor is read once per
    sample: :meth:`read_sensor` returns the measurement taken at the current time.

    Attributes:
        dt: Sampling period [s].
    """

    dt: float

    @property
    @abstractmethod
    def time(self) -> float:
        """Simulated time [s]."""

    @abstractmethod
    def reset(self) -> None:
        """Return to the initial state and time 0."""

    @abstractmethod
    def step(self, command: FloatArray) -> None:
        """Advance one sample with ``command`` held."""

    @abstractmethod
    def read_state(self) -> tuple[FloatArray, FloatArray]:
        """Measured (position, velocity) of the plant."""

    @abstractmethod
    def read_sensor(self) -> WrenchMeasurement:
        """The force sensor's measurement at the current sample."""


def table_placement(table: Table | None) -> tuple[object, ...] | None:
    """A table's height, centre, size and thickness (what its body in an engine is built of:
    a world keeps them when it is rebuilt)."""
    return None if table is None else (table.height, table.center, table.size, table.thickness)


class ArmWorld(Plant):
    """A torque-controlled arm with a probe and a table with patches, in a physics engine.

    What every engine does alike lives here: the settings and their checks, the joint
    friction torques, the surface under the probe switched before each step (patches), the
    wrist sensor's model, the probe's depth. An engine provides the set-up, the step, the
    state, the raw wrist wrench and the contact forces.

    Before the first step after a reset no contact force is known (an engine computes
    contacts in a step): the sensor reads zero and :meth:`table_contact` no force.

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

    Attributes:
        engine: The engine's name (``world.engine`` of a scenario).
        coulomb, viscous: The joint friction levels [N m] and coefficients [N m s/rad]
            simulated (the robot file's, scaled by ``friction_scale``).
    """

    engine: ClassVar[str]
    _position: FloatArray  # the joint state after the last step or reset (engines set them)
    _velocity: FloatArray
    _tared_wrench: FloatArray  # the wrist wrench before the sensor model
    _measurement: WrenchMeasurement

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
        self._surface: tuple[float, float, float] | None = None
        self._tool_center: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._tool_weight = self.settings.tool.mass * GRAVITY  # its z component [N], a float
        self._samples = 0

    def _fitting(self, sensor: WrenchSensor) -> WrenchSensor:
        if sensor.dimension != 6 or abs(sensor.dt - self.dt) > 1e-12:
            raise InvalidParameterError(
                "sensor", f"{sensor.dimension} axes at dt {sensor.dt}",
                f"6 axes at the world's dt = {self.dt}",
            )  # fmt: skip
        return sensor

    # -- what an engine provides -------------------------------------------------------
    @abstractmethod
    def _restore(self) -> None:
        """Go back to the state saved when the world was built (see :meth:`rebuild`)."""

    @abstractmethod
    def _set_surface(self, stiffness: float, damping: float, friction: float) -> None:
        """Give the table the contact ``stiffness`` [N/m], ``damping`` [N s/m] and Coulomb
        ``friction`` coefficient that the probe is to feel."""

    @abstractmethod
    def reset(self, posture: FloatArray | None = None, velocity: FloatArray | None = None) -> None:
        """Put the arm at ``posture`` (default: ``initial_posture``) with joint ``velocity``
        (default: at rest) at time 0."""

    @abstractmethod
    def close(self) -> None:
        """Release the engine (idempotent)."""

    @abstractmethod
    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """Probe centre [m] and orientation (3 x 3) in the world, from the simulator."""

    @abstractmethod
    def contact_wrench(self) -> FloatArray:
        """True wrench of the table on the probe (world frame, at the probe centre) [N, N m]
        of the last step (zero before the first step after a reset)."""

    @abstractmethod
    def table_contact(self) -> tuple[FloatArray, float, dict[str, float]]:
        """From the last step, in one query: the true contact force of the table on the probe
        (world frame) [N], the probe's penetration [m], and the table's normal force [N] on
        each robot link other than the probe that touches it (by link name; empty when only
        the probe does). No force before the first step after a reset."""

    @abstractmethod
    def joint_terms(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The engine's own joint-space mass matrix and gravity torques at posture ``q``
        [rad] (to check it against the controller's model)."""

    # -- shared ------------------------------------------------------------------------
    def rebuild(self, table: Table | None, sensor: WrenchSensor) -> None:
        """Make this world the one a new build with ``table`` and ``sensor`` (and the same
        robot, friction, payload and time step) would make, at a fraction of its cost: the
        simulator goes back to the state saved when it was built, the table takes the new
        contact properties and patches, the sensor is replaced, and the arm is reset.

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
        self._restore()
        self.table, self.sensor = table, sensor
        self.reset()

    @property
    def time(self) -> float:
        return self._samples * self.dt

    def read_state(self) -> tuple[FloatArray, FloatArray]:
        """Joint positions [rad] and velocities [rad/s] (copies)."""
        return self._position.copy(), self._velocity.copy()

    def read_sensor(self) -> WrenchMeasurement:
        """The wrist sensor's wrench on the probe, world frame, at the probe centre."""
        return self._measurement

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

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # interpreter shutdown
            self.close()

    def _reset_state(
        self, posture: FloatArray | None, velocity: FloatArray | None
    ) -> tuple[FloatArray, FloatArray]:
        """The checked posture and velocity of :meth:`reset`; time 0, no surface set yet,
        the sensor emptied."""
        q0 = self.initial_posture if posture is None else np.asarray(posture, dtype=float)
        if q0.shape != self.initial_posture.shape:
            raise DimensionError("posture", q0.shape, f"{self.initial_posture.shape}")
        v0 = np.zeros_like(q0) if velocity is None else np.asarray(velocity, dtype=float)
        if v0.shape != q0.shape:
            raise DimensionError("velocity", v0.shape, f"{q0.shape}")
        self._samples = 0
        self._surface = None
        self.sensor.reset()
        return q0, v0

    def _applied(self, command: FloatArray) -> list[float]:
        """The joint torques [N m] the engine applies for ``command``: with the viscous joint
        friction of the current velocity (the Coulomb friction is the engine's constraint)."""
        torque = np.asarray(command, dtype=float)
        if torque.shape != self._velocity.shape:
            raise DimensionError("command", torque.shape, f"{self._velocity.shape}")
        applied: list[float] = (torque - self.viscous * self._velocity).tolist()
        if not math.isfinite(sum(applied)):  # a nan or inf anywhere makes the sum non-finite
            raise InvalidParameterError("command", torque.tolist(), "finite joint torques")
        return applied

    def _update_surface(self) -> None:
        """Before a step: the table takes the properties of the point below the probe (a
        patch is flush with the table and has no seams)."""
        assert self.table is not None  # only called with a table
        if self._surface is not None and not self.table.patches:
            return  # a uniform table (frozen): its properties are set already
        surface = self.table.properties_at(self._tool_center[0], self._tool_center[1])
        if surface != self._surface:
            self._set_surface(*surface)
            self._surface = surface

    def _depth(self, center_height: float) -> float:
        assert self.table is not None
        return max(0.0, self.table.height + self.settings.tool.radius - center_height)

    def _resting_wrench(self) -> FloatArray:
        """What the wrist sensor reads before the first step (no reaction is computed yet):
        the arm at rest, so the untared payload's weight alone, as after a step at rest."""
        wrench = np.zeros(6)
        wrench[2] = self.payload_mass * GRAVITY
        return wrench

    def _sense(self, wrench: FloatArray) -> None:
        """The wrist sensor's sample of the tared ``wrench`` (world frame, at the probe
        centre) through the sensor model."""
        self._tared_wrench = wrench
        self._measurement = self.sensor.measure(wrench)
