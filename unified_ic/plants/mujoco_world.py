r"""The arm in MuJoCo, torque-controlled at the sampling period, touching a table.

The same world as PyBullet's :class:`~unified_ic.plants.arm_world.ArmTableWorld`, built from
the same derived URDF and robot file (:mod:`unified_ic.plants.mujoco_model`):

- one ``mj_step`` per sample (semi-implicit Euler: the velocity first, then the position
  with the new velocity, as PyBullet's step), the joint torque applied as
  ``qfrc_applied``; viscous joint friction :math:`-c_{v,i} \dot q_i` added to it, Coulomb
  friction MuJoCo's ``frictionloss`` constraint;
- the table is a static box touched by every collision geom of the arm through explicit
  contact pairs whose ``solref``/``solimp`` realise its stiffness and damping exactly on
  each body (:class:`~unified_ic.plants.mujoco_contact.ContactRealisation`), with Coulomb
  friction on MuJoCo's elliptic cone. Before every step the surface takes the properties of
  the point below the probe (patches), as on PyBullet;
- the wrist force/torque sensor is the probe mount's constraint force (MuJoCo's
  ``cfrc_int`` of the probe body), tared for the probe's own weight, in the world frame at
  the probe centre, through the sensor model of :class:`WrenchSensor`.

The contact forces and the sensor of a step are MuJoCo's of the state at the step's start
(MuJoCo computes the forces, then integrates; PyBullet's soft contact acts as an implicit
spring-damper on the state at the step's end: each engine's analysis models its own), and
the probe centre of :meth:`table_contact`'s depth is the step's start, as on PyBullet.
"""

from __future__ import annotations

import mujoco
import numpy as np

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models.robot import RobotModel
from unified_ic.plants.base import ArmWorld
from unified_ic.plants.mujoco_contact import (
    DEFAULT_CONTACT_IMPEDANCE,
    DEFAULT_IMPRATIO,
    ContactRealisation,
    check_contact_impedance,
    direct_solref,
    friction_solref,
    solimp,
)
from unified_ic.plants.mujoco_model import build_scene, prepared_urdf, wrench_at
from unified_ic.plants.sensors import WrenchSensor
from unified_ic.plants.table import Table
from unified_ic.robots.urdf import source_urdf
from unified_ic.validation import FloatArray, check_positive

__all__ = ["MujocoArmWorld"]


class MujocoArmWorld(ArmWorld):
    """A torque-controlled arm with a probe, and a table with patches, in MuJoCo.

    Args:
        robot, table, dt, sensor, friction, friction_scale, payload_mass, initial_posture:
            As :class:`~unified_ic.plants.base.ArmWorld`.
        gui: Must be False (this world has no window of its own: use the Meshcat viewer).
        contact_impedance: MuJoCo's impedance :math:`d` of the table's contacts (its added
            contact mass grows with it).
        impratio: MuJoCo's ``impratio`` (how much harder the friction is than the normal
            direction: sticking creeps less with a larger one).
    """

    engine = "mujoco"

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
        contact_impedance: float = DEFAULT_CONTACT_IMPEDANCE,
        impratio: float = DEFAULT_IMPRATIO,
    ) -> None:
        if gui:
            raise InvalidParameterError("gui", gui, "False: the MuJoCo world has no window")
        super().__init__(
            robot, table, dt=dt, sensor=sensor, friction=friction, friction_scale=friction_scale,
            payload_mass=payload_mass, initial_posture=initial_posture,
        )  # fmt: skip
        self.contact_impedance = check_contact_impedance(contact_impedance)
        self.impratio = check_positive("impratio", impratio)
        source = source_urdf(self.settings)
        scene = build_scene(
            prepared_urdf(robot.urdf_path, source), source,
            arm_joints=tuple(self.settings.arm_joints), tool=self.settings.tool.name,
            table=table, dt=self.dt, coulomb=self.coulomb, payload_mass=self.payload_mass,
            impratio=self.impratio,
        )  # fmt: skip
        self.scene = scene
        self._model = scene.model
        self._data = mujoco.MjData(self._model)
        self._scratch = mujoco.MjData(self._model)  # for queries that leave the state alone
        self._probe = scene.probe_body
        self._is_table_geom = np.zeros(self._model.ngeom + 1, dtype=bool)
        self._is_table_geom[scene.table_geom] = scene.table_geom >= 0
        self._views()
        self.reset()

    def _views(self) -> None:
        """Views of the data's arrays the step reads and writes (MuJoCo allocates them once:
        a view costs nothing to read, an attribute of the data a new array each time)."""
        data, scene, probe = self._data, self.scene, self._probe
        count = len(scene.qpos)
        contiguous = np.array_equal(scene.qpos, np.arange(count)) and np.array_equal(
            scene.dofs, np.arange(count)
        )
        arm = slice(0, count) if contiguous else None
        self._arm = arm
        self._qpos = data.qpos[arm] if arm is not None else data.qpos
        self._qvel = data.qvel[arm] if arm is not None else data.qvel
        self._torque = data.qfrc_applied[arm] if arm is not None else data.qfrc_applied
        self._center = data.xpos[probe]
        self._mount = data.cfrc_int[probe]  # torque, force about the subtree's com
        self._external = data.cfrc_ext[probe]  # the contacts' wrench on the probe, likewise
        self._com = data.subtree_com[int(self._model.body_rootid[probe])]

    @property
    def model(self) -> mujoco.MjModel:
        """MuJoCo's model of this world (for queries beyond this interface)."""
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        """MuJoCo's data of this world (its state; change it only through this interface)."""
        return self._data

    def realisation(self, stiffness: float, damping: float, friction: float) -> ContactRealisation:
        """How a surface of ``stiffness`` [N/m], ``damping`` [N s/m] and ``friction`` is
        realised at the probe (its added mass, its sticking damping...)."""
        return ContactRealisation(
            stiffness, damping, friction, float(self._model.body_invweight0[self._probe, 0]),
            self.contact_impedance, self.impratio, self.dt,
        )  # fmt: skip

    def _restore(self) -> None:
        """Back to the state of a new build: MuJoCo's data reset (its solver's warm start
        included); the contact parameters are set again at the first step."""
        mujoco.mj_resetData(self._model, self._data)

    # -- Plant interface ---------------------------------------------------------------
    def reset(self, posture: FloatArray | None = None, velocity: FloatArray | None = None) -> None:
        """Put the arm at ``posture`` (default: ``initial_posture``) with joint ``velocity``
        (default: at rest) at time 0."""
        q0, v0 = self._reset_state(posture, velocity)
        model, data = self._model, self._data
        mujoco.mj_resetData(model, data)
        data.qpos[self.scene.qpos] = q0
        data.qvel[self.scene.dofs] = v0
        mujoco.mj_kinematics(model, data)
        self._read(stepped=False)

    def step(self, command: FloatArray) -> None:
        """Apply joint torques ``command`` [N m] (held over one step) and advance ``dt``."""
        applied = self._applied(command)
        if self.table is not None:
            self._update_surface()
        if self._arm is not None:
            self._torque[:] = applied
        else:
            self._torque[self.scene.dofs] = applied
        mujoco.mj_step(self._model, self._data)
        self._samples += 1
        self._read()

    def close(self) -> None:
        """Nothing to release (MuJoCo runs in this process); kept for the interface."""

    # -- ground truth ------------------------------------------------------------------
    def _kinematics(self) -> mujoco.MjData:
        """The scratch data at the current state with its kinematics computed."""
        scratch = self._scratch
        scratch.qpos[:] = self._data.qpos
        mujoco.mj_kinematics(self._model, scratch)
        return scratch

    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """Probe centre [m] and orientation (3 x 3) in the world, at the current state."""
        scratch = self._kinematics()
        return scratch.xpos[self._probe].copy(), scratch.xmat[self._probe].reshape(3, 3).copy()

    def _contacts(self) -> list[tuple[int, FloatArray, FloatArray, float]]:
        """Each contact of the last step with the table: the arm's body, the table's force on
        it (world) [N], the contact point [m] and the normal force [N]."""
        data = self._data
        result = []
        for index in range(data.ncon):
            contact = data.contact[index]
            first, second = contact.geom
            address = contact.efc_address
            if address < 0 or not (self._is_table_geom[first] or self._is_table_geom[second]):
                continue
            normal, one, two = data.efc_force[address : address + 3]
            frame = contact.frame
            force = normal * frame[0:3] + one * frame[3:6] + two * frame[6:9]  # on `second`
            arm = second
            if self._is_table_geom[second]:
                arm, force = first, -force
            result.append((int(self._model.geom_bodyid[arm]), force, contact.pos.copy(), normal))
        return result

    def contact_wrench(self) -> FloatArray:
        """True wrench of the table on the probe (world frame, at the probe centre) [N, N m]
        of the last step (none before the first step after a reset): MuJoCo's sum of the
        contact forces on the probe body (``cfrc_ext``)."""
        if self.table is None or self._samples == 0:
            return np.zeros(6)
        return wrench_at(self._external.tolist(), self._com.tolist(), self._tool_center)

    def table_contact(self) -> tuple[FloatArray, float, dict[str, float]]:
        """From the last step: the true contact force of the table on the probe (world frame)
        [N], the probe's penetration [m], and the table's normal force [N] on each robot link
        other than the probe that touches it (by link name). No force before the first step
        after a reset."""
        if self.table is None:
            return np.zeros(3), 0.0, {}
        depth = self._depth(self._tool_center[2])
        count = self._data.ncon
        if self._samples == 0 or count == 0:
            return np.zeros(3), depth, {}
        force = self._external[3:].copy()  # all contacts on the probe, summed (cfrc_ext)
        if count == 1 and force.any():  # the probe's single contact (a sphere on a box)
            return force, depth, {}
        force[:] = 0.0
        others: dict[str, float] = {}
        names = self.scene.body_names
        for body, on_body, _, normal in self._contacts():
            if body == self._probe:
                force += on_body
            else:
                others[names[body]] = others.get(names[body], 0.0) + float(normal)
        return force, depth, others

    def joint_terms(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """MuJoCo's mass matrix and gravity torques at posture ``q`` [rad]."""
        model, scratch = self._model, self._scratch
        mujoco.mj_resetData(model, scratch)
        scratch.qpos[self.scene.qpos] = np.asarray(q, dtype=float)
        mujoco.mj_forward(model, scratch)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, scratch, full)
        dofs = self.scene.dofs
        return full[np.ix_(dofs, dofs)], scratch.qfrc_bias[dofs].copy()

    # -- internals ---------------------------------------------------------------------
    def _set_surface(self, stiffness: float, damping: float, friction: float) -> None:
        """Every pair takes the surface, realised on its own body (per contact point, as
        PyBullet's soft contact)."""
        model, impedance = self._model, self.contact_impedance
        spring, damper = direct_solref(
            stiffness, damping, self.scene.pair_inverse_weights, impedance
        )
        model.pair_solref[:, 0], model.pair_solref[:, 1] = spring, damper
        model.pair_solimp[:] = solimp(impedance)
        model.pair_solreffriction[:] = friction_solref(impedance, self.dt)
        model.pair_friction[:, :2] = friction
        model.pair_friction[:, 2:] = 0.0

    def _read(self, *, stepped: bool = True) -> None:
        """The joint state after a step (or a reset), the probe centre of the step's start
        and the wrist sensor's sample."""
        if self._arm is not None:
            self._position = self._qpos.copy()
            self._velocity = self._qvel.copy()
        else:
            self._position = self._qpos[self.scene.qpos]
            self._velocity = self._qvel[self.scene.dofs]
        x, y, z = self._center.tolist()
        self._tool_center = (x, y, z)
        self._sense(self._mount_wrench() if stepped else self._resting_wrench())

    def _mount_wrench(self) -> FloatArray:
        """The environment's wrench on the probe sensed at its mount: minus the mount's
        constraint force on the probe (``cfrc_int``, computed with ``cfrc_ext`` by
        ``mj_rnePostConstraint``), moved to the probe centre, minus the probe's weight."""
        mujoco.mj_rnePostConstraint(self._model, self._data)
        wrench = -wrench_at(self._mount.tolist(), self._com.tolist(), self._tool_center)
        wrench[2] -= self._tool_weight
        return wrench

    def __repr__(self) -> str:
        table = "no table" if self.table is None else f"table k = {self.table.stiffness:g} N/m"
        return f"MujocoArmWorld({self.settings.name}, {table}, dt = {self.dt:g} s)"
