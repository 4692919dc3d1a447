r"""The arm controller's torque terms: the null-space posture and the torque limits."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from unified_ic.controllers.defaults import DEFAULT_NULLSPACE_DAMPING, DEFAULT_NULLSPACE_STIFFNESS
from unified_ic.controllers.model_gains import home_nullspace_gains
from unified_ic.exceptions import DimensionError, InvalidParameterError
from unified_ic.kernels import saturate as _saturate
from unified_ic.validation import FloatArray, as_vector

if TYPE_CHECKING:
    from unified_ic.models.robot import RobotModel

__all__ = ["NullspacePosture", "TorqueLimits", "home_nullspace", "packed_torque_terms"]


@dataclass(frozen=True, eq=False, init=False)
class NullspacePosture:
    """Joint-space PD toward a posture, applied through the null-space projector.

    Attributes:
        posture: :math:`q_n` [rad].
        stiffness: :math:`K_n` per joint [N m/rad].
        damping: :math:`D_n` per joint [N m s/rad].
    """

    posture: FloatArray
    stiffness: FloatArray
    damping: FloatArray

    def __init__(
        self,
        posture: npt.ArrayLike,
        stiffness: npt.ArrayLike = DEFAULT_NULLSPACE_STIFFNESS,
        damping: npt.ArrayLike = DEFAULT_NULLSPACE_DAMPING,
    ) -> None:
        q = np.asarray(posture, dtype=float).reshape(-1)
        object.__setattr__(self, "posture", as_vector("nullspace.posture", q, q.size))
        for name, value in (("stiffness", stiffness), ("damping", damping)):
            vector = as_vector(f"nullspace.{name}", value, q.size)
            if np.any(vector < 0.0):
                raise InvalidParameterError(f"nullspace.{name}", value, "values >= 0")
            object.__setattr__(self, name, vector)

    def torque(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """:math:`\\tau_0` [N m]."""
        return self.stiffness * (self.posture - q) - self.damping * v


@dataclass(frozen=True, eq=False, init=False)
class TorqueLimits:
    r"""Per-joint torque and torque-rate limits.

    .. math::
        \tau = \mathrm{clip}\big(\mathrm{clip}(\tau_{raw},\; \tau_{prev} \pm
        \dot\tau_{max} \Delta t),\; \pm\tau_{max}\big)

    Attributes:
        torque: :math:`|\tau_i| \le \tau_{max,i}` [N m].
        rate: :math:`|\dot\tau_i| \le \dot\tau_{max,i}` [N m/s] (``None``: no rate limit).
    """

    torque: FloatArray
    rate: FloatArray | None
    _step: list[Any] = field(repr=False)

    def __init__(self, torque: npt.ArrayLike, rate: npt.ArrayLike | None = None) -> None:
        limit = np.array(torque, dtype=float).reshape(-1)
        if limit.size == 0 or np.any(np.isnan(limit)) or np.any(limit <= 0.0):
            raise InvalidParameterError("torque_limit", torque, "values > 0 (inf: no limit)")
        limit.setflags(write=False)
        object.__setattr__(self, "torque", limit)
        object.__setattr__(self, "_step", [float("nan"), None])  # (dt, packed limits) of last call
        if rate is None:
            object.__setattr__(self, "rate", None)
        else:
            rates = np.array(as_vector("torque_rate_limit", rate, limit.size), dtype=float)
            if np.any(rates <= 0.0):
                raise InvalidParameterError("torque_rate_limit", rate, "values > 0")
            rates.setflags(write=False)
            object.__setattr__(self, "rate", rates)

    def apply(self, torque: FloatArray, previous: FloatArray | None, dt: float) -> FloatArray:
        """Saturate ``torque`` [N m]: its rate against ``previous`` (if given), then its
        magnitude; ``dt`` is the sample period [s]. Returns a new array."""
        torque = np.ascontiguousarray(torque, dtype=float)
        packed = self.packed(dt)
        if packed.shape[1] != torque.size:  # one limit for every joint, as NumPy broadcasts it
            if packed.shape[1] != 1 or torque.ndim != 1:
                raise DimensionError("torque", torque.shape, f"({packed.shape[1]},)")
            packed = np.repeat(packed, torque.size, axis=1)
        if previous is None:
            return _saturate(torque, torque, False, packed)[0]
        last = np.ascontiguousarray(np.broadcast_to(np.asarray(previous, float), torque.shape))
        return _saturate(torque, last, True, packed)[0]

    def packed(self, dt: float) -> FloatArray:
        r"""The limits as the compiled kernels take them: a (2, n) array of
        :math:`\tau_{max}` and the rate step :math:`\dot\tau_{max} \Delta t` (``inf``
        without a rate limit) for the sample period ``dt`` [s]."""
        cache = self._step
        if cache[0] != dt:
            step = np.full(self.torque.size, np.inf) if self.rate is None else self.rate * dt
            packed = np.vstack([self.torque, step])
            packed.setflags(write=False)
            cache[0], cache[1] = dt, packed
        packed_limits: FloatArray = cache[1]
        return packed_limits


def packed_torque_terms(
    nv: int,
    nullspace: NullspacePosture | None,
    limits: TorqueLimits | None,
    torque_limit: tuple[float, ...],
    torque_rate_limit: tuple[float, ...],
    dt: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The posture PD and the limits as the compiled torque mapping takes them
    (:func:`~unified_ic.kernels.arm_torque_into`): ``(posture (3, nv), limits (2, nv), the safe
    stop's limits (2, nv))``. Zero gains without posture control, infinite limits without
    saturation; a safe stop limits the torque rate to the robot's (``torque_rate_limit``),
    whatever the run's limits."""
    posture = np.zeros((3, nv))
    if nullspace is not None:
        posture[:] = (nullspace.posture, nullspace.stiffness, nullspace.damping)
    run = np.full((2, nv), np.inf) if limits is None else limits.packed(dt)
    stop = TorqueLimits(torque_limit if limits is None else limits.torque, torque_rate_limit)
    return posture, run, stop.packed(dt)


def home_nullspace(model: RobotModel, dt: float) -> NullspacePosture:
    """The null-space posture toward ``model``'s home with the scenarios' gains: the
    defaults, lowered where the arm's null-space inertia cannot hold them at the sampling
    period ``dt`` [s] (:func:`~unified_ic.controllers.model_gains.home_nullspace_gains`, a
    scenario's ``"auto"``)."""
    return NullspacePosture(model.home, *home_nullspace_gains(model, dt))
