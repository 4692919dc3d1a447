r"""Environment stiffness along a direction: known profiles and an online estimate."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from unified_ic.exceptions import InvalidParameterError
from unified_ic.spaces import TaskSpace
from unified_ic.task import TaskState, WrenchMeasurement
from unified_ic.validation import FloatArray, check_nonnegative, check_positive

__all__ = [
    "ContactStiffnessEstimator",
    "KnownStiffness",
    "RecursiveStiffnessEstimator",
    "StiffnessSource",
]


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
        space: Task space whose :meth:`~unified_ic.spaces.TaskSpace.translation` gives the
            point :math:`x` (default: the task position itself).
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
        space: TaskSpace | None = None,
    ) -> None:
        self.dt = check_positive("dt", dt)
        self.space = space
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
        point = state.position if self.space is None else self.space.translation(state.position)
        size = self.direction.size
        deflection = float(self.direction @ (point - self.rest_position))
        force = -float(self.direction @ measurement.wrench[:size])
        self._cross = self._forgetting * self._cross + force * deflection
        self._square = self._forgetting * self._square + deflection * deflection

    def estimate(self, t: float) -> float:
        value = (self._cross + self.regularization * self.prior) / (
            self._square + self.regularization
        )
        return min(max(value, 0.0), self.max_stiffness)


class ContactStiffnessEstimator(StiffnessSource):
    r"""Online stiffness along a contact normal whose rest point is unknown.

    In contact the environment acts as :math:`y = k\,\phi + c`, with the deflection
    coordinate :math:`\phi = u^T x` along the unit normal :math:`u` (pointing into the
    environment), the force :math:`y = -u^T F_{ext}`, and an unknown offset :math:`c`
    (:math:`-k\, u^T x_{rest}`). Recursive least squares with exponential forgetting
    estimates :math:`(k, c)`. The covariance is bounded so that a long steady press, which
    carries no information on :math:`k`, does not wind it up.

    - Out of contact (:math:`y` below ``contact_force``) the estimate is 0 N/m: free space.
    - At each contact onset the estimator restarts from the conservative ``prior``. With the
      adaptive schedule this means the first period in contact runs with the smallest n,
      that is, mostly impedance.
    - The estimate moves toward the data as the deflection varies.

    Args:
        dt: Sampling period [s].
        direction: Unit normal :math:`u` into the environment, shape (k,) in the space's
            translation coordinates (for the table: (0, 0, -1)).
        time_constant: Forgetting time [s].
        prior: Stiffness assumed at contact onset [N/m].
        prior_weight: Confidence in the prior, as a number of equivalent samples of 1 mm of
            deflection spread.
        contact_force: Force along the normal [N] above which the probe is in contact.
        max_stiffness: Upper clip [N/m].
        space: Task space whose translation gives the point (default: the position itself).
    """

    def __init__(
        self,
        dt: float,
        direction: npt.ArrayLike,
        *,
        time_constant: float = 0.05,
        prior: float = 5e4,
        prior_weight: float = 1.0,
        contact_force: float = 1.0,
        max_stiffness: float = 1e7,
        space: TaskSpace | None = None,
    ) -> None:
        self.dt = check_positive("dt", dt)
        unit = np.atleast_1d(np.asarray(direction, dtype=float))
        norm = float(np.linalg.norm(unit))
        if not math.isfinite(norm) or norm == 0.0:
            raise InvalidParameterError("direction", direction, "a non-zero finite vector")
        self.direction: FloatArray = unit / norm
        self.time_constant = check_positive("time_constant", time_constant)
        self.prior = check_nonnegative("prior", prior)
        self.prior_weight = check_positive("prior_weight", prior_weight)
        self.contact_force = check_positive("contact_force", contact_force)
        self.max_stiffness = check_positive("max_stiffness", max_stiffness)
        self.space = space
        self._forgetting = math.exp(-self.dt / self.time_constant)
        self.reset()

    def reset(self) -> None:
        self._in_contact = False
        self._theta: FloatArray = np.array([self.prior, 0.0])
        self._covariance: FloatArray = np.eye(2)
        self._limit = 1.0

    @property
    def in_contact(self) -> bool:
        """Whether the last sample was in contact."""
        return self._in_contact

    def _restart(self, deflection: float, force: float) -> None:
        # the prior line through the onset point; the spread of 1 mm sets the scale of k
        self._theta = np.array([self.prior, force - self.prior * deflection])
        spread = 1e-3
        information = self.prior_weight * np.array(
            [[spread**2 + deflection**2, deflection], [deflection, 1.0]]
        )
        self._covariance = np.linalg.inv(information)
        self._limit = 10.0 * float(np.trace(self._covariance))

    def observe(self, t: float, state: TaskState, measurement: WrenchMeasurement) -> None:
        point = state.position if self.space is None else self.space.translation(state.position)
        size = self.direction.size
        deflection = float(self.direction @ point)
        force = -float(self.direction @ measurement.wrench[:size])
        if force < self.contact_force:
            self._in_contact = False
            return
        if not self._in_contact:
            self._in_contact = True
            self._restart(deflection, force)
            return
        regressor = np.array([deflection, 1.0])
        covariance = self._covariance
        gain = covariance @ regressor / (self._forgetting + regressor @ covariance @ regressor)
        self._theta = self._theta + gain * (force - regressor @ self._theta)
        covariance = (covariance - np.outer(gain, regressor @ covariance)) / self._forgetting
        trace = float(np.trace(covariance))
        if trace > self._limit:  # no excitation: keep the covariance bounded
            covariance *= self._limit / trace
        self._covariance = covariance

    def estimate(self, t: float) -> float:
        if not self._in_contact:
            return 0.0
        return min(max(float(self._theta[0]), 0.0), self.max_stiffness)
