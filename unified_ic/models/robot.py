"""A robot arm as a task model, computed with Pinocchio."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import DimensionError, InvalidParameterError, UnknownNameError
from unified_ic.kernels import task_inertia_terms_into as _task_inertia_terms_into
from unified_ic.models.base import (
    TaskInertiaBound,
    TaskModel,
    TaskSpaceDynamics,
    symmetrize_upper,
)
from unified_ic.models.coordinates import JointCoordinates
from unified_ic.models.robot_checks import check_home, check_joints
from unified_ic.validation import FloatArray, check_positive

if TYPE_CHECKING:  # the robots package imports this module
    from unified_ic.robots.settings import RobotSettings

__all__ = ["HOME_INERTIA_FACTOR", "JointCoordinates", "RobotModel"]

_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_empty = np.empty  # a module global: one lookup less per sample

#: Default bound on the task inertia, as a multiple of the home posture's largest apparent mass
#: and rotational inertia (see :class:`~unified_ic.models.TaskInertiaBound`). On the Panda:
#: 113 kg and 10.4 kg m^2. With the admittance loop's K_p = omega^2 Lambda at omega = 100 rad/s,
#: a 1 mm error then stays within the joint torque limits on the way into the elbow and
#: shoulder singularities (at most 86 % of a limit), where 30 or 100 would exceed them.
HOME_INERTIA_FACTOR = 10.0


class RobotModel(TaskModel):
    r"""A fixed-base arm whose task is the pose of one frame (the probe).

    The task Jacobian is expressed in ``LOCAL_WORLD_ALIGNED``: the linear velocity of the
    task frame's origin and the angular velocity, both in world axes, so that task errors
    and wrenches are world-frame vectors at the task frame's origin.

    Joint positions ``q`` are one angle (or displacement) per joint, so ``nq == nv``; the
    model maps them to Pinocchio's configuration, where a continuous joint takes two
    coordinates (:class:`JointCoordinates`, :meth:`configuration`).

    The task inertia is bounded near singularities by
    :math:`\Lambda \preceq \mathrm{diag}(m_{max} I_3, I_{max} I_3)`
    (:class:`~unified_ic.models.TaskInertiaBound`); away from them it is the exact
    :math:`(J M^{-1} J^T)^{-1}`.

    Args:
        settings: The robot's settings.
        model: The Pinocchio model, built from the derived URDF.
        urdf_path: That URDF (also what PyBullet loads).
        inertia_scale: Factor applied to every link's mass and inertia (model uncertainty:
            the controller's model of an arm whose true inertias are the URDF's).
        max_task_mass: :math:`m_{max}` [kg], the largest apparent mass of the task frame;
            default :data:`HOME_INERTIA_FACTOR` times the largest eigenvalue of the
            translational block of :math:`\Lambda` at the home posture.
        max_task_inertia: :math:`I_{max}` [kg m^2], the largest apparent rotational inertia;
            default :data:`HOME_INERTIA_FACTOR` times that of the rotational block at home.

    Attributes:
        model: The ``pinocchio.Model``.
        data: Its ``pinocchio.Data``.
        task_frame: Name of the task frame.
        task_inertia_bound: The :class:`~unified_ic.models.TaskInertiaBound` in use.
    """

    def __init__(
        self,
        settings: RobotSettings,
        model: pin.Model,
        urdf_path: Path,
        *,
        inertia_scale: float = 1.0,
        max_task_mass: float | None = None,
        max_task_inertia: float | None = None,
    ) -> None:
        self.settings = settings
        self.urdf_path = urdf_path
        self.inertia_scale = check_positive("inertia_scale", inertia_scale)
        if self.inertia_scale != 1.0:
            model = model.copy()
            for index in range(1, model.njoints):
                inertia = model.inertias[index]
                model.inertias[index] = pin.Inertia(
                    inertia.mass * self.inertia_scale,
                    inertia.lever,
                    inertia.inertia * self.inertia_scale,
                )
        self.model = model
        self.data = model.createData()
        self._lazy_data = model.createData()  # for M and g on demand, apart from the hot path
        # the joint coordinates are one angle per joint (nq = nv here, whatever Pinocchio's nq)
        self.coordinates = JointCoordinates(model)
        self._configuration = self.coordinates.configuration
        self.nq, self.nv, self.dimension = model.nv, model.nv, 6
        where = Path(settings.source).name or settings.name
        check_joints(model, settings, where, self.dimension)
        check_home(settings, self.lower_limits, self.upper_limits, where)
        self.task_frame = settings.task_frame
        self.task_frame_id = self.frame_id(settings.task_frame)
        self._zero = np.zeros(self.nv)
        self._shapes = ((self.nq,), (self.nv,))
        # Pinocchio 3+ returns M^-1 (and M) with both triangles filled; older bindings filled
        # only the upper one. Check once here instead of symmetrizing every sample.
        probe = pin.computeMinverse(model, self.data, self._configuration(self.home + 0.1))
        self._minverse_upper_only = not np.array_equal(probe, probe.T)
        home_inertia = self._home_task_inertia(where)
        self.home_task_mass = float(np.linalg.eigvalsh(home_inertia[:3, :3])[-1])
        self.home_task_inertia = float(np.linalg.eigvalsh(home_inertia[3:, 3:])[-1])
        mass = (
            HOME_INERTIA_FACTOR * self.home_task_mass
            if max_task_mass is None
            else check_positive("max_task_mass", max_task_mass)
        )
        rotational = (
            HOME_INERTIA_FACTOR * self.home_task_inertia
            if max_task_inertia is None
            else check_positive("max_task_inertia", max_task_inertia)
        )
        self.task_inertia_bound = TaskInertiaBound.for_pose(mass, rotational)
        self._bounded_task_inertia = self.task_inertia_bound.task_inertia
        self._inverse_bound = self.task_inertia_bound.inverse_diagonal
        self._joint_terms = self.joint_terms

    def _home_task_inertia(self, where: str) -> FloatArray:
        """:math:`\\Lambda` at home, unbounded; a home where the task frame cannot move in
        every direction (a singular posture) is the robot file's error."""
        inverse = self._unbounded_inverse_inertia(self.home)
        values = np.linalg.eigvalsh(inverse) if np.all(np.isfinite(inverse)) else [np.nan]
        if not values[0] > 1e-12 * max(values[-1], 1e-300):
            raise InvalidParameterError(
                f"joints.home of {where}", list(self.settings.home),
                "a posture where the task frame can move in all 6 directions (its task inertia "
                "is singular at this one: a singular posture)",
            )  # fmt: skip
        return np.linalg.inv(inverse)

    @property
    def name(self) -> str:
        return self.settings.name

    @property
    def frame_names(self) -> list[str]:
        """All frame names of the model."""
        return [frame.name for frame in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Index of frame ``name``: the link's (body) frame of that name if there is one (a
        URDF may give a joint the name of a link: the SO-100's ``gripper``), else the one
        frame of that name; an unknown name lists the frames."""
        matches = [i for i, frame in enumerate(self.model.frames) if frame.name == name]
        bodies = [i for i in matches if self.model.frames[i].type == pin.FrameType.BODY]
        if len(bodies) == 1:
            return bodies[0]
        if len(matches) == 1:
            return matches[0]
        if not matches:
            raise UnknownNameError(f"frame of robot {self.name!r}", name, self.frame_names)
        kinds = ", ".join(str(self.model.frames[i].type).rsplit(".", 1)[-1] for i in matches)
        raise InvalidParameterError(
            f"frame of robot {self.name!r}", name, f"a name one frame has (frames {kinds} share it)"
        )

    @property
    def home(self) -> FloatArray:
        """Home posture [rad]."""
        return np.array(self.settings.home)

    @property
    def lower_limits(self) -> FloatArray:
        """Lower joint limits [rad or m] (``-inf`` for a continuous joint)."""
        return self._limits(self.model.lowerPositionLimit, -np.inf)

    @property
    def upper_limits(self) -> FloatArray:
        """Upper joint limits [rad or m] (``inf`` for a continuous joint)."""
        return self._limits(self.model.upperPositionLimit, np.inf)

    def _limits(self, configuration_limits: FloatArray, unbounded: float) -> FloatArray:
        limits = self.coordinates.angles(np.asarray(configuration_limits, dtype=float))
        limits[self.coordinates.continuous] = unbounded
        return limits

    def configuration(self, q: FloatArray) -> FloatArray:
        """Pinocchio's configuration vector (``model.nq``) of the joint angles ``q``."""
        return np.array(self._configuration(self._check("q", q, self.nq)), dtype=float)

    def _check(self, name: str, value: FloatArray, size: int) -> FloatArray:
        array = np.asarray(value, dtype=float)
        if array.shape != (size,):
            raise DimensionError(name, array.shape, f"({size},)")
        return array

    def frame_pose(self, q: FloatArray, frame: str | None = None) -> pin.SE3:
        """World pose of ``frame`` (default: the task frame) at posture ``q``."""
        frame_index = self.task_frame_id if frame is None else self.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, self.configuration(q))
        return pin.updateFramePlacement(self.model, self.data, frame_index).copy()

    def _unbounded_inverse_inertia(self, q: FloatArray) -> FloatArray:
        """:math:`J M^{-1} J^T` at ``q`` (own data: not for the hot path)."""
        data = self.model.createData()
        configuration = self.configuration(q)
        jacobian = pin.computeFrameJacobian(
            self.model, data, configuration, self.task_frame_id, _WORLD_ALIGNED
        )
        mass = symmetrize_upper(pin.crba(self.model, data, configuration))
        return jacobian @ np.linalg.solve(mass, jacobian.T)

    def joint_terms(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:math:`(M, g)` at posture ``q`` [kg m^2, N m] (computed apart from the hot path)."""
        model, lazy, configuration = self.model, self._lazy_data, self._configuration(q)
        # symmetrize: a no-op where both triangles are set
        mass = symmetrize_upper(pin.crba(model, lazy, configuration))
        return mass, pin.computeGeneralizedGravity(model, lazy, configuration)

    def rigid_body_terms(
        self, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        r"""Pinocchio's part of :meth:`compute`: the task frame's pose ``[R | p]`` (3 x 4), its
        Jacobian :math:`J` (world-aligned), :math:`\dot J v` (classical), :math:`C v + g` and
        :math:`M^{-1}` (symmetric), fresh arrays; without the task inertia."""
        return self._rigid_body_terms(self._check("q", q, self.nq), self._check("v", v, self.nv))

    def _rigid_body_terms(
        self, q: FloatArray, v: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        model, data, frame = self.model, self.data, self.task_frame_id
        q = self._configuration(q)
        pin.forwardKinematics(model, data, q, v, self._zero)
        pin.computeJointJacobians(model, data)
        pose = pin.updateFramePlacement(model, data, frame).homogeneous[:3]
        jacobian = pin.getFrameJacobian(model, data, frame, _WORLD_ALIGNED)
        bias = pin.getFrameClassicalAcceleration(model, data, frame, _WORLD_ALIGNED).vector
        nonlinear = pin.nonLinearEffects(model, data, q, v)
        inverse = pin.computeMinverse(model, data, q)
        if self._minverse_upper_only:
            symmetrize_upper(inverse)
        return pose, jacobian, bias, nonlinear, inverse

    def compute(self, q: FloatArray, v: FloatArray) -> TaskSpaceDynamics:
        r"""Task pose, Jacobian, :math:`\dot J v`, :math:`M^{-1}`, C v + g, Lambda and the
        task twist :math:`J v` (M and g on demand).

        The arrays returned are fresh (Pinocchio's bindings copy out of ``data``): a later
        call does not change them.
        """
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        if q.shape != self._shapes[0] or v.shape != self._shapes[1]:
            q, v = self._check("q", q, self.nq), self._check("v", v, self.nv)
        pose, jacobian, bias, nonlinear, inverse = self._rigid_body_terms(q, v)
        # J M^-1 J^T, Lambda where it is below the bound, and J v, in one compiled call that
        # writes into fresh arrays made here (cheaper than arrays the kernel returns)
        rows = jacobian.shape[0]
        inverse_inertia: FloatArray = _empty((rows, rows))
        task_inertia: FloatArray = _empty((rows, rows))
        twist: FloatArray = _empty(rows)
        regular = _task_inertia_terms_into(
            jacobian, inverse, v, self._inverse_bound, inverse_inertia, task_inertia, twist
        )
        bounded = not regular
        if bounded:  # near a singularity (or a model that is not positive definite)
            task_inertia, inverse_inertia, bounded = self._bounded_task_inertia(inverse_inertia)
        return TaskSpaceDynamics(
            pose[:, 3],
            pose[:, :3],
            jacobian,
            bias,
            inverse,
            nonlinear,
            task_inertia,
            inverse_inertia,
            self._joint_terms,
            q.copy(),
            pose,
            bounded,
            twist,
        )
