r"""The 1-DoF case-study plant of Section IV-A: a mass against a spring, with friction.

.. math::
    m \ddot x = F + F_{ext} + F_f, \qquad F_{ext} = -k_e(t)\,(x - x_r), \qquad
    F_f = -\operatorname{sign}(\dot x)(c_v |\dot x| + F_c)          \quad (26), (27)

Integration. The command :math:`F` is held over a sample (zero-order hold). A constant
:math:`k_e` is integrated in one piece per sample; a time-varying one is frozen at the midpoint
of each of ``substeps`` pieces. Within a piece the motion is integrated **exactly**: in slip the
dynamics are the linear ODE :math:`m\ddot x + c_v \dot x + k_e x = F + k_e x_r \mp F_c`, solved
in closed form, and the first instant where the velocity vanishes is also found in closed form
(:func:`first_velocity_zero`), so the work per sample does not depend on the stiffness. At zero
velocity the mass sticks while the applied force satisfies :math:`|F - k_e (x - x_r)| \le F_c`
(Coulomb stiction at the sliding level, the standard set-valued reading of sign(0)), and
otherwise slips in the direction of that force. For a constant :math:`k_e` the result is exact
up to round-off; for a time-varying one it converges at second order as the pieces shrink
(see the tests).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from unified_ic.exceptions import InvalidParameterError, UnifiedICError
from unified_ic.plants.base import Plant
from unified_ic.plants.linear_motion import first_velocity_zero, propagate_linear
from unified_ic.plants.sensors import WrenchSensor
from unified_ic.task import WrenchMeasurement
from unified_ic.validation import FloatArray, check_nonnegative, check_positive

__all__ = ["MassSpringPlant", "SimulationError", "first_velocity_zero", "propagate_linear"]

_MAX_EVENTS_PER_PIECE = 10_000


class SimulationError(UnifiedICError, RuntimeError):
    """The simulation cannot continue as asked (for example: endless stick-slip events)."""


class MassSpringPlant(Plant):
    """The mass of eq. (26) against a (possibly time-varying) linear spring, with friction (27).

    Args:
        mass: :math:`m` [kg].
        stiffness: :math:`k_e` [N/m], a constant or a function of time [s] -> [N/m].
        viscous_friction: :math:`c_v` [N s/m].
        coulomb_friction: :math:`F_c` [N].
        rest_position: :math:`x_r` [m], where the spring is relaxed (0 in the paper).
        dt: Sampling period [s] of the command.
        substeps: Pieces per sample over which a time-varying stiffness is frozen.
        initial_position: :math:`x(0)` [m].
        initial_velocity: :math:`\\dot x(0)` [m/s].
        sensor: Force sensor model; default an ideal sensor.
    """

    def __init__(
        self,
        mass: float,
        stiffness: float | Callable[[float], float],
        *,
        viscous_friction: float = 0.0,
        coulomb_friction: float = 0.0,
        rest_position: float = 0.0,
        dt: float = 1e-3,
        substeps: int = 1,
        initial_position: float = 0.0,
        initial_velocity: float = 0.0,
        sensor: WrenchSensor | None = None,
    ) -> None:
        self.mass = check_positive("mass", mass)
        if callable(stiffness):
            self._stiffness: Callable[[float], float] = stiffness
            self.stiffness_is_constant = False
        else:
            constant = check_nonnegative("k_e", stiffness)
            self._stiffness = lambda t: constant
            self.stiffness_is_constant = True
        self.viscous_friction = check_nonnegative("c_v", viscous_friction)
        self.coulomb_friction = check_nonnegative("F_c", coulomb_friction)
        self.rest_position = float(rest_position)
        self.dt = check_positive("dt", dt)
        if int(substeps) != substeps or substeps < 1:
            raise InvalidParameterError("substeps", substeps, "an integer >= 1")
        self.substeps = int(substeps)
        self.initial_position = float(initial_position)
        self.initial_velocity = float(initial_velocity)
        self.sensor = sensor if sensor is not None else WrenchSensor(self.dt)
        if abs(self.sensor.dt - self.dt) > 1e-12:
            raise InvalidParameterError("sensor.dt", self.sensor.dt, f"the plant's dt = {self.dt}")
        self.reset()

    # -- environment -------------------------------------------------------------------
    def stiffness(self, t: float) -> float:
        """:math:`k_e(t)` [N/m]."""
        value = float(self._stiffness(t))
        if not value >= 0.0 or not math.isfinite(value):
            raise InvalidParameterError("k_e", value, f"a finite stiffness >= 0 (at t = {t} s)")
        return value

    def external_wrench(self) -> FloatArray:
        """The true :math:`F_{ext} = -k_e (x - x_r)` [N] now, shape (1,)."""
        return np.array([-self.stiffness(self._time) * (self._position - self.rest_position)])

    def external_wrench_rate(self) -> FloatArray:
        r"""The true :math:`\dot F_{ext} = -k_e \dot x - \dot k_e (x - x_r)` [N/s] now."""
        t, h = self._time, 1e-6
        stiffness_rate = 0.0
        if not self.stiffness_is_constant:
            stiffness_rate = (self.stiffness(t + h) - self.stiffness(max(t - h, 0.0))) / (
                t + h - max(t - h, 0.0)
            )
        rate = -self.stiffness(t) * self._velocity - stiffness_rate * (
            self._position - self.rest_position
        )
        return np.array([rate])

    # -- Plant interface ---------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._time

    def reset(self) -> None:
        self._position = self.initial_position
        self._velocity = self.initial_velocity
        self._samples = 0
        self._time = 0.0
        self.sensor.reset()
        self._sample_sensor()

    def read_state(self) -> tuple[FloatArray, FloatArray]:
        return np.array([self._position]), np.array([self._velocity])

    def read_sensor(self) -> WrenchMeasurement:
        return self._measurement

    def step(self, command: FloatArray) -> None:
        force = float(np.asarray(command).reshape(-1)[0])
        if not math.isfinite(force):
            raise InvalidParameterError("command", force, "a finite force")
        start = self._time
        pieces = 1 if self.stiffness_is_constant else self.substeps
        stiffness_now = self.stiffness(start + 0.5 * self.dt)
        piece = self.dt / pieces
        for index in range(pieces):
            middle = start + (index + 0.5) * piece
            stiffness = stiffness_now if pieces == 1 else self.stiffness(middle)
            self._advance_piece(force, stiffness, piece)
        self._samples += 1
        self._time = self._samples * self.dt
        self._sample_sensor()

    # -- internals ---------------------------------------------------------------------
    def _sample_sensor(self) -> None:
        rate = self.external_wrench_rate() if self.sensor.provide_rate else None
        self._measurement = self.sensor.measure(self.external_wrench(), rate)

    def _advance_piece(self, force: float, stiffness: float, duration: float) -> None:
        m, c, fc, xr = self.mass, self.viscous_friction, self.coulomb_friction, self.rest_position
        x, v = self._position, self._velocity
        remaining = duration
        if fc == 0.0:
            self._position, self._velocity = propagate_linear(
                x, v, remaining, m, c, stiffness, force + stiffness * xr
            )
            return
        for _ in range(_MAX_EVENTS_PER_PIECE):
            if v == 0.0:
                applied = force - stiffness * (x - xr)
                if abs(applied) <= fc:
                    break  # stuck for the rest of the piece: F and k_e are constant over it
                direction = 1.0 if applied > 0.0 else -1.0
            else:
                direction = 1.0 if v > 0.0 else -1.0
            drive = force + stiffness * xr - direction * fc
            crossing = first_velocity_zero(x, v, m, c, stiffness, drive)
            if crossing >= remaining:
                x, v = propagate_linear(x, v, remaining, m, c, stiffness, drive)
                if direction * v < 0.0:  # round-off at the end of the piece
                    v = 0.0
                break
            x = propagate_linear(x, v, crossing, m, c, stiffness, drive)[0]
            v = 0.0
            remaining -= crossing
        else:
            raise SimulationError(
                f"more than {_MAX_EVENTS_PER_PIECE} stick-slip events in one piece at "
                f"t = {self._time:g} s: reduce dt or use more substeps"
            )
        self._position, self._velocity = x, v
