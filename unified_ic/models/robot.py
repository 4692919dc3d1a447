"""A robot arm as a task model, computed with Pinocchio."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import DimensionError, InvalidParameterError, UnknownNameError
from unified_ic.models.base import (
    TaskModel,
    TaskSpaceDynamics,
    regularized_task_inertia,
    symmetrize_upper,
)
from unified_ic.validation import FloatArray, check_positive

if TYPE_CHECKING:  # the robots package imports this module
    from unified_ic.robots.settings import RobotSettings

__all__ = ["RobotModel"]

_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotModel(TaskModel):
    """A fixed-base arm whose task is the pose of one frame (the probe).

    The task Jacobian is expressed in ``LOCAL_WORLD_ALIGNED``: the linear velocity of the
    task frame's origin and the angular velocity, both in world axes, so that task errors
    and wrenches are world-frame vectors at the task frame's origin.

    Args:
        settings: The robot's settings.
        model: The Pinocchio model, built from the derived URDF.
        urdf_path: That URDF (also what PyBullet loads).
        inertia_scale: Factor applied to every link's mass and inertia (model uncertainty:
            the controller's model of an arm whose true inertias are the URDF's).
        singularity_tolerance: Relative eigenvalue floor for :math:`\\Lambda`.

    Attributes:
        model: The ``pinocchio.Model``.
        data: Its ``pinocchio.Data``.
        task_frame: Name of the task frame.
    """

    def __init__(
        self,
        settings: RobotSettings,
        model: pin.Model,
        urdf_path: Path,
        *,
        inertia_scale: float = 1.0,
        singularity_tolerance: float = 1e-8,
    ) -> None:
        self.settings = settings
        self.urdf_path = urdf_path
        self.inertia_scale = check_positive("inertia_scale", inertia_scale)
        self.singularity_tolerance = check_positive("singularity_tolerance", singularity_tolerance)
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
        self.nq, self.nv, self.dimension = model.nq, model.nv, 6
        names = [model.names[i] for i in range(1, model.njoints)]
        if names != list(settings.arm_joints):
            raise InvalidParameterError(
                "joints.arm", list(settings.arm_joints), f"the model's joints {names}"
            )
        self.task_frame = settings.task_frame
        self.task_frame_id = self.frame_id(settings.task_frame)
        self._zero = np.zeros(self.nv)

    @property
    def name(self) -> str:
        return self.settings.name

    @property
    def frame_names(self) -> list[str]:
        """All frame names of the model."""
        return [frame.name for frame in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Index of frame ``name``; an unknown name lists the frames."""
        if not self.model.existFrame(name):
            raise UnknownNameError(f"frame of robot {self.name!r}", name, self.frame_names)
        return int(self.model.getFrameId(name))

    @property
    def home(self) -> FloatArray:
        """Home posture [rad]."""
        return np.array(self.settings.home)

    @property
    def lower_limits(self) -> FloatArray:
        return np.array(self.model.lowerPositionLimit)

    @property
    def upper_limits(self) -> FloatArray:
        return np.array(self.model.upperPositionLimit)

    def _check(self, name: str, value: FloatArray, size: int) -> FloatArray:
        array = np.asarray(value, dtype=float)
        if array.shape != (size,):
            raise DimensionError(name, array.shape, f"({size},)")
        return array

    def frame_pose(self, q: FloatArray, frame: str | None = None) -> pin.SE3:
        """World pose of ``frame`` (default: the task frame) at posture ``q``."""
        frame_index = self.task_frame_id if frame is None else self.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, self._check("q", q, self.nq))
        return pin.updateFramePlacement(self.model, self.data, frame_index).copy()

    def compute(self, q: FloatArray, v: FloatArray) -> TaskSpaceDynamics:
        """Task pose, Jacobian, :math:`\\dot J v`, :math:`M^{-1}`, C v + g and Lambda
        (M and g on demand)."""
        q = self._check("q", q, self.nq)
        v = self._check("v", v, self.nv)
        model, data, frame = self.model, self.data, self.task_frame_id
        pin.forwardKinematics(model, data, q, v, self._zero)
        pin.computeJointJacobians(model, data)
        placement = pin.updateFramePlacement(model, data, frame)
        jacobian = pin.getFrameJacobian(model, data, frame, _WORLD_ALIGNED)
        bias = pin.getFrameClassicalAcceleration(model, data, frame, _WORLD_ALIGNED).vector
        nonlinear = pin.nonLinearEffects(model, data, q, v).copy()
        inverse = symmetrize_upper(pin.computeMinverse(model, data, q).copy())
        task_inertia, inverse_inertia = regularized_task_inertia(
            jacobian @ inverse @ jacobian.T, self.singularity_tolerance
        )
        posture = q.copy()

        def joint_terms() -> tuple[FloatArray, FloatArray]:
            lazy = self._lazy_data
            mass = symmetrize_upper(pin.crba(model, lazy, posture).copy())
            return mass, pin.computeGeneralizedGravity(model, lazy, posture).copy()

        return TaskSpaceDynamics(
            position=placement.translation.copy(),
            rotation=placement.rotation.copy(),
            jacobian=jacobian,
            jacobian_dot_v=bias,
            mass_matrix_inverse=inverse,
            nonlinear_effects=nonlinear,
            task_inertia=task_inertia,
            task_inertia_inverse=inverse_inertia,
            joint_terms=joint_terms,
        )
