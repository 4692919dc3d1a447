r"""Environment stiffness along a direction: known profiles and an online estimate."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from unified_ic.exceptions import InvalidParameterError
from unified_ic.task import TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray, check_nonnegative, check_positive

__all__ = ["KnownStiffness", "RecursiveStiffnessEstimator", "StiffnessSource"]


class StiffnessSource(ABC):
    """Something that tells the environment stiffness [N/m] at time t."""

    def reset(self) -> None:  # noqa: B027 - optional hook
        """Forget what was observed."""

    def observe(self, t: float, state: TaskState, measurement: WrenchMeasurement) -> None:  # noqa: B027
        """Take one sample of measured motion and force into account."""

    @abstractmethod
    def estimate(self, t: float) -> float:
        """The stiffness [N/m] believed at time ``t`` [s]."""


class KnownStiffness(StiffnessSource):
    """A stiffness known in advance: a constant or a function of time [N/m].

    This is the paper's assumption for Fig. 15 ("if we assume that the environment stiffness
    is known").
    """

    def __init__(self, stiffness: float | Callable[[float], float]) -> None:
        if callable(stiffness):
            self._profile: Callable[[float], float] = stiffness
        else:
            value = check_nonnegative("stiffness", stiffness)
            self._profile = lambda t: value

    def estimate(self, t: float) -> float:
        return float(self._profile(t))


class RecursiveStiffnessEstimator(StiffnessSource):
    r"""Online least-squares stiffness along a direction, with exponential forgetting.

    The environment is taken as a spring at a known rest position :math:`x_r` along the unit
    direction :math:`u`: :math:`-u^T F_{ext} = k\, u^T (x - x_r)`. With deflection
    :math:`\phi = u^T (x - x_r)` and force :math:`y = -u^T F_{ext}`, the estimate is

    .. math::
        \hat k = \frac{\sum_j \lambda^{N-j} y_j \phi_j + \epsilon k_0}
                      {\sum_j \lambda^{N-j} \phi_j^2 + \epsilon},
        \qquad \lambda = e^{-\Delta t / \tau}

    clipped to :math:`[0, k_{max}]`; :math:`\epsilon` is a small regularization toward the
    prior :math:`k_0` that keeps the estimate defined before any deflection is seen.

    Args:
        dt: Sampling period [s].
        direction: Unit direction :math:`u` of the contact normal, shape (d,).
        rest_position: :math:`x_r` [m], shape (d,) or scalar.
        time_constant: Forgetting time :math:`\tau` [s].
        prior: :math:`k_0` [N/m].
        regularization: :math:`\epsilon` [m^2 s] (weight of the prior, in deflection^2 samples).
        max_stiffness: :math:`k_{max}` [N/m].
    """

    def __init__(
        self,
        dt: float,
        direction: npt.ArrayLike = 1.0,
        rest_position: npt.ArrayLike = 0.0,
        *,
        time_constant: float = 0.05,
        prior: float = 0.0,
        regularization: float = 1e-8,
        max_stiffness: float = 1e7,
    ) -> None:
        self.dt = check_positive("dt", dt)
        unit = np.atleast_1d(np.asarray(direction, dtype=float))
        norm = float(np.linalg.norm(unit))
        if not math.isfinite(norm) or norm == 0.0:
            raise InvalidParameterError("direction", direction, "a non-zero finite vector")
        self.direction: FloatArray = unit / norm
        self.rest_position: FloatArray = np.broadcast_to(
            np.asarray(rest_position, dtype=float), self.direction.shape
        ).copy()
        self.time_constant = check_positive("time_constant", time_constant)
        self.prior = check_nonnegative("prior", prior)
        self.regularization = check_positive("regularization", regularization)
        self.max_stiffness = check_positive("max_stiffness", max_stiffness)
        self._forgetting = math.exp(-self.dt / self.time_constant)
        self.reset()

    def reset(self) -> None:
        self._cross = 0.0
        self._square = 0.0

    def observe(self, t: float, state: TaskState, measurement: WrenchMeasurement) -> None:
        deflection = float(self.direction @ (state.position - self.rest_position))
        force = -float(self.direction @ measurement.wrench)
        self._cross = self._forgetting * self._cross + force * deflection
        self._square = self._forgetting * self._square + deflection * deflection

    def estimate(self, t: float) -> float:
        value = (self._cross + self.regularization * self.prior) / (
            self._square + self.regularization
        )
        return min(max(value, 0.0), self.max_stiffness)
