r"""How far joint friction holds the probe behind its reference when it presses down.

Under a target stiffness :math:`K_d` the probe stops where the task force :math:`K_d e`
no longer overcomes the joints' Coulomb friction. Approaching the table along :math:`v`
(straight down), every joint slides against its friction :math:`\tau_c`, with the sign of
its velocity :math:`J^+ v`; the part of that torque the task feels is the dynamically
consistent :math:`\bar J^T \tau = \Lambda J M^{-1} \tau` (the rest the null space takes), so
the probe lags its reference by

.. math::
    e = K_d^{-1}\, \Lambda J M^{-1} \left(\tau_c \odot \mathrm{sign}(J^+ v)\right)

(along z: :func:`friction_lag`). It is the estimate with every joint sliding; a joint that
sticks lags less. The probe misses the table when the lag exceeds how far the reference goes
into it (:func:`press_depth`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from unified_ic.models.base import symmetrize_upper
from unified_ic.validation import FloatArray

__all__ = ["FRICTION_CERTAIN", "FRICTION_WARNING", "friction_lag", "press_depth", "task_lag"]

#: The friction lag, in presses' depths, from which the probe stops short of the table for
#: certain (below it, from :data:`FRICTION_WARNING`, it may): a joint that sticks lags less
#: than the estimate (on the arms of docs/robots.md, the UR3's 1.35 depths kept impedance off
#: the table and let the hybrids from n = 0.5 touch it; at Talos' near-singular home, 5.6
#: depths, every controller missed it).
FRICTION_CERTAIN = 2.0
#: ... and from which it may: the estimate came within 2 % of the UR10's lag (14.7 mm
#: predicted, 15.0 mm measured, which just kept it off the table).
FRICTION_WARNING = 0.9
_DOWN = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def task_lag(
    jacobian: FloatArray,
    task_inertia: FloatArray,
    mass_matrix: FloatArray,
    coulomb: FloatArray,
    stiffness_z: float,
) -> float:
    """The lag along z [m] (the module docstring's :math:`e_z`, for a diagonal :math:`K_d`
    of z entry ``stiffness_z`` [N/m]) from the task Jacobian, :math:`\\Lambda` and
    :math:`M` at a posture and the joints' Coulomb friction [N m]."""
    sliding = np.sign(np.linalg.pinv(jacobian) @ _DOWN)
    wrench = task_inertia @ jacobian @ np.linalg.solve(mass_matrix, np.asarray(coulomb) * sliding)
    return abs(float(wrench[2])) / stiffness_z


def friction_lag(
    model: pin.Model,
    data: pin.Data,
    configuration: FloatArray,
    frame: int,
    coulomb: FloatArray,
    stiffness_z: float,
) -> float:
    """:func:`task_lag` at Pinocchio's ``configuration`` of ``model`` (the task frame
    ``frame``), its :math:`\\Lambda` unbounded."""
    jacobian = pin.computeFrameJacobian(model, data, configuration, frame, _WORLD_ALIGNED)
    mass = symmetrize_upper(pin.crba(model, data, configuration))
    inertia = np.linalg.inv(jacobian @ np.linalg.solve(mass, jacobian.T))
    return task_lag(jacobian, inertia, mass, coulomb, stiffness_z)


def press_depth(
    offsets: Sequence[Sequence[float]], floor_height: float, radius: float
) -> float | None:
    """How far [m] the motion's deepest offset takes the probe's centre below where it
    touches a table ``floor_height`` [m] below the probe at home (``None`` if it stays
    above)."""
    depth = floor_height + radius - min(offset[2] for offset in offsets)
    return float(depth) if depth > 0.0 else None
