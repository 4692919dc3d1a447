"""One angle per joint, and Pinocchio's configuration vector of a fixed-base arm."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import FloatArray

__all__ = ["JointCoordinates"]

_empty = np.empty


class JointCoordinates:
    r"""One angle (or displacement) per joint, as encoders and PyBullet give them, and
    Pinocchio's configuration vector: the same for revolute and prismatic joints, and
    :math:`(\cos\theta, \sin\theta)` for a continuous (unbounded revolute) joint, which makes
    Pinocchio's ``nq`` exceed ``nv``.

    Args:
        model: The Pinocchio model (fixed base, one-degree-of-freedom joints).

    Raises:
        InvalidParameterError: A joint that is not revolute, prismatic or continuous.
    """

    def __init__(self, model: pin.Model) -> None:
        plain_angle, plain_q, circle_angle, circle_q = [], [], [], []
        for index in range(1, model.njoints):
            joint = model.joints[index]
            if joint.nv != 1 or joint.nq not in (1, 2):
                raise InvalidParameterError(
                    f"joint {model.names[index]!r}", joint.shortname(),
                    "a revolute, prismatic or continuous joint (one degree of freedom)",
                )  # fmt: skip
            if joint.nq == 1:
                plain_angle.append(joint.idx_v)
                plain_q.append(joint.idx_q)
            else:
                circle_angle.append(joint.idx_v)
                circle_q.append(joint.idx_q)
        self.size, self.configuration_size = model.nv, model.nq
        self.identity = model.nq == model.nv  # no continuous joint: nothing to convert
        self._plain = (np.array(plain_angle, int), np.array(plain_q, int))
        self._circle = (np.array(circle_angle, int), np.array(circle_q, int))
        #: which joints are continuous (no position limits)
        self.continuous = np.zeros(model.nv, bool)
        self.continuous[self._circle[0]] = True

    def configuration(self, angles: FloatArray) -> FloatArray:
        """Pinocchio's configuration (``nq``) of the joint ``angles`` (``nv``) [rad or m]."""
        if self.identity:
            return angles
        q = _empty(self.configuration_size)
        plain_angle, plain_q = self._plain
        circle_angle, circle_q = self._circle
        q[plain_q] = angles[plain_angle]
        q[circle_q] = np.cos(angles[circle_angle])
        q[circle_q + 1] = np.sin(angles[circle_angle])
        return q

    def angles(self, configuration: FloatArray) -> FloatArray:
        """The joint angles (``nv``, continuous ones in (-pi, pi]) of Pinocchio's
        ``configuration`` (``nq``)."""
        if self.identity:
            return np.array(configuration, dtype=float)
        angles = _empty(self.size)
        plain_angle, plain_q = self._plain
        circle_angle, circle_q = self._circle
        angles[plain_angle] = configuration[plain_q]
        angles[circle_angle] = np.arctan2(configuration[circle_q + 1], configuration[circle_q])
        return angles
