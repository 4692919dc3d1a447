r"""The switched system as the controllers run it: sampled, with zero-order hold.

The continuous analysis of :mod:`unified_ic.analysis.hybrid_system` is the paper's. The
controllers, however, run at a sampling period :math:`\Delta t`; with the paper's stiff
position loop (:math:`\sqrt{k_p/m}\,\Delta t = 1` at 1 kHz) the sampled closed loop differs
noticeably. This module builds the exact discrete-time model of the implementation on the
ideal plant (the spring environment, no friction, no noise):

- plant: :math:`z = (e, \dot e)` advanced by the exact zero-order-hold discretization;
- measured force :math:`\tilde F_k = -K_e e_{k - N_d}` with a delay of :math:`N_d` samples,
  and its backward difference :math:`(\tilde F_k - \tilde F_{k-1}) / \Delta t`: the state
  carries the history :math:`h_k = (e_{k-1}, \dots, e_{k-N_d-1})`;
- impedance samples: :math:`F_k` from eq. (3); admittance samples: the filter state
  :math:`w = (e_d, \dot e_d)` advanced by the same exact discretization as
  :class:`~unified_ic.controllers.AdmittanceFilter`, :math:`F_k` from eq. (4);
- the period: the first :math:`N_i = \lfloor (1-n) N + 1/2 \rfloor` of :math:`N = \delta/\Delta t`
  samples are impedance samples; at sample :math:`N_i` the filter is reset by the
  controllers' own law (11) from the sample's state, then :math:`N - N_i` admittance samples;
- with a handover of :math:`N_h` samples (``handover_samples``), the samples around each
  switch back that the controller gives to it
  (:func:`~unified_ic.controllers.hybrid.handover_split`) blend the laws with the
  controller's weights (:func:`~unified_ic.controllers.hybrid.handover_weight`): before the
  switch :math:`(1-\alpha_j) F_a + \alpha_j F_i` with the filter running; at the switch the
  filter is dropped and that sample's admittance force :math:`h` held; after it
  :math:`\alpha_j F_i + (1-\alpha_j) h` (the state carries :math:`h` until the handover
  ends).

The one-period map :math:`\Phi_s` acts on :math:`\xi = (z, h)`; the sampled closed loop is
exponentially stable iff :math:`\rho(\Phi_s) < 1`. As :math:`\Delta t \to 0` (no delay)
:math:`\rho(\Phi_s) \to \rho(\Phi)` of the continuous analysis (tests check it).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
from threadpoolctl import threadpool_limits

from unified_ic.analysis.hybrid_system import LinearHybridSystem
from unified_ic.analysis.sampled_plants import SampledPlant, SpringPlant
from unified_ic.analysis.stability_map import StabilityMap, admittance_limit
from unified_ic.controllers.admittance_filter import discrete_filter
from unified_ic.controllers.hybrid import handover_split, handover_weight, impedance_samples
from unified_ic.controllers.laws import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
    position_loop_force,
    reset_admittance_state,
)
from unified_ic.exceptions import InvalidParameterError
from unified_ic.kernels import trapezoid_step
from unified_ic.validation import FloatArray, check_fraction, check_positive, samples_in

__all__ = [
    "MAX_DELAY_SAMPLES",
    "SampledHybridSystem",
    "period_maps",
    "sampled_stability_map",
    "spectral_radius_of",
]


#: Delayed samples the sampled analysis accepts: its state keeps the measured force (wrench)
#: of every delayed sample, so the work per stiffness grows with the cube of the delay (the
#: Panda's: 0.3 s at 100 samples, 1.9 s at 200; its border evaluates a few hundred).
MAX_DELAY_SAMPLES = 200


@dataclass(frozen=True, eq=False)
class SampledHybridSystem:
    """The sampled implementation of the switched system for one environment.

    Attributes:
        continuous: The laws' parameters (model inertia, target impedance, position-loop
            gains), and the plant and environment when ``plant`` is ``None``.
        dt: Sampling period [s].
        delay_samples: Delay of the force measurement [samples].
        plant: One sample of the plant (:mod:`unified_ic.analysis.sampled_plants`); default
            the continuous system's mass on its spring, integrated exactly.
        handover_samples: :math:`N_h`, the samples of the handover from the admittance to
            the impedance force at each switch back (the hybrid controller's
            ``handover_samples``; 0: the paper's law).
    """

    continuous: LinearHybridSystem
    dt: float
    delay_samples: int = 0
    plant: SampledPlant | None = None
    handover_samples: int = 0

    def __post_init__(self) -> None:
        check_positive("dt", self.dt)
        for name in ("delay_samples", "handover_samples"):
            value = getattr(self, name)
            if int(value) != value or value < 0:
                raise InvalidParameterError(name, value, "an integer >= 0")
        if self.delay_samples > MAX_DELAY_SAMPLES:
            raise InvalidParameterError(
                "delay_samples", self.delay_samples, f"at most {MAX_DELAY_SAMPLES}"
            )
        if self.plant is not None and self.plant.dimension != self.continuous.dimension:
            raise InvalidParameterError(
                "plant", f"dimension {self.plant.dimension}",
                f"the laws' dimension {self.continuous.dimension}",
            )  # fmt: skip

    # -- sizes ---------------------------------------------------------------------------
    @property
    def dimension(self) -> int:
        return self.continuous.dimension

    @property
    def history(self) -> int:
        """Wrenches kept: the present one, the delay's, and one more for the measured force's
        backward difference."""
        return self.delay_samples + 2

    @property
    def state_size(self) -> int:
        """Size of :math:`\\xi = (e, \\dot e, w_k, w_{k-1}, \\dots, w_{k-N_d-1})`."""
        return (2 + self.history) * self.dimension

    # -- building blocks -----------------------------------------------------------------
    @cached_property
    def _plant(self) -> tuple[FloatArray, FloatArray]:
        """``(A, B)``: (e+, de+, w+) from (e, de) and the held force."""
        plant = self.plant
        if plant is None:
            system = self.continuous
            plant = SpringPlant(
                system.plant_inertia, system.environment_stiffness, system.plant_damping
            )
        return plant.step_matrices(self.dt)

    @cached_property
    def _filter(self) -> tuple[FloatArray, FloatArray]:
        """``(T, U)``: the filter's (e_d, de_d) one sample later from (e_d, de_d) and the
        measured wrench, by the discretization the controllers use: exact with a fixed
        :math:`M_d`, the trapezoidal rule with :math:`M_d = \\Lambda`."""
        system, d = self.continuous, self.dimension
        target = system.target
        if target.inertia is not None:
            return discrete_filter(target.inertia, target.damping, target.stiffness, self.dt)
        quarter = 0.25 * self.dt * self.dt
        trapezoid = 0.5 * self.dt * target.damping + quarter * target.stiffness

        def step(z: FloatArray) -> FloatArray:
            error, rate = trapezoid_step(
                system.model_inertia, trapezoid, target.stiffness, z[:d].copy(),
                z[d : 2 * d].copy(), z[2 * d :].copy(), self.dt,
            )  # fmt: skip
            return np.concatenate([error, rate])

        columns = np.column_stack([step(basis) for basis in np.eye(3 * d)])
        return columns[:, : 2 * d], columns[:, 2 * d :]

    def _measured(self, xi: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Measured wrench now and one sample ago, from the state's wrench history."""
        d, delay = self.dimension, self.delay_samples
        now = xi[(2 + delay) * d : (3 + delay) * d]
        before = xi[(3 + delay) * d : (4 + delay) * d]
        return now, before

    def _impedance_force(self, xi: FloatArray) -> FloatArray:
        d, system = self.dimension, self.continuous
        wrench, _ = self._measured(xi)
        return impedance_force(
            xi[:d], xi[d : 2 * d], wrench, system.inertia_ratio, system.model_inertia,
            np.zeros(d), system.target.damping, system.target.stiffness,
        )  # fmt: skip

    def _basis_map(self, function: object, rows: int) -> FloatArray:
        columns = []
        for j in range(self.state_size):
            basis = np.zeros(self.state_size)
            basis[j] = 1.0
            columns.append(function(basis))  # type: ignore[operator]
        return np.column_stack(columns).reshape(rows, self.state_size)

    def _advance(self, force: FloatArray) -> FloatArray:
        """Rows of the next :math:`\\xi` given the rows ``force`` (d, columns) of the held
        force in terms of the same columns: the plant's step and the history's shift."""
        d, size = self.dimension, self.state_size
        columns = force.shape[1]
        plant, plant_input = self._plant
        result = np.zeros((size, columns))
        stepped = plant_input @ force
        stepped[:, : 2 * d] += plant
        result[: 3 * d] = stepped  # e+, de+, and w+ as the newest wrench
        for i in range(1, self.history):  # w_{k+1-i} = the w_{k-(i-1)} of now
            rows = slice((2 + i) * d, (3 + i) * d)
            result[rows, (1 + i) * d : (2 + i) * d] = np.eye(d)
        return result

    # -- per-sample transitions ------------------------------------------------------------
    @cached_property
    def impedance_step(self) -> FloatArray:
        """:math:`\\xi_{k+1} = A_{imp} \\xi_k` for an impedance sample."""
        return self._advance(self._impedance_rows)

    @cached_property
    def admittance_step(self) -> FloatArray:
        """:math:`(\\xi, w)_{k+1} = A_{adm} (\\xi, w)_k` for an admittance sample."""
        return self._admittance_step(0.0)

    def handover(self, before: int, after: int) -> FloatArray:
        """The map from :math:`(\\xi, w)` at the first sample of a handover of ``before``
        samples before the switch back and ``after`` samples after it to :math:`\\xi` at
        its end: admittance samples commanding :math:`(1-\\alpha_j) F_a + \\alpha_j F_i`,
        then at the switch back the admittance force :math:`h = F_a` of that sample held and
        the filter dropped, then impedance samples commanding
        :math:`\\alpha_j F_i + (1-\\alpha_j) h`."""
        key = (before, after)
        if key not in self._handovers:
            d, size, length = self.dimension, self.state_size, before + after
            product = np.eye(size + 2 * d)
            for j in range(1, before + 1):
                product = self._admittance_step(handover_weight(j, length)) @ product
            hold = np.zeros((size + d, size + 2 * d))
            hold[:size, :size] = np.eye(size)
            hold[size:] = self._position_loop_force
            product = hold @ product
            for j in range(before + 1, length + 1):
                product = self._held_step(handover_weight(j, length)) @ product
            self._handovers[key] = product[:size]
        return self._handovers[key]

    @cached_property
    def _handovers(self) -> dict[tuple[int, int], FloatArray]:
        return {}

    @cached_property
    def _position_loop_force(self) -> FloatArray:
        """The position loop (4) on :math:`(\\xi, w)`, (d, size + 2d), from the law itself."""
        d, size = self.dimension, self.state_size
        gains = self.continuous.position_gains
        return np.column_stack([
            position_loop_force(
                z[:d], z[d : 2 * d], z[size : size + d], gains.stiffness, gains.damping
            )
            for z in np.eye(size + 2 * d)
        ])  # fmt: skip

    @cached_property
    def _impedance_rows(self) -> FloatArray:
        """The impedance law (3) on :math:`\\xi`, (d, size)."""
        return self._basis_map(self._impedance_force, self.dimension)

    def _held_step(self, weight: float) -> FloatArray:
        """An impedance sample of a handover on :math:`(\\xi, h)`: it commands
        :math:`\\alpha F_i + (1 - \\alpha) h` with :math:`\\alpha` = ``weight``; ``h`` is
        kept."""
        d, size = self.dimension, self.state_size
        force = np.zeros((d, size + d))
        force[:, :size] = weight * self._impedance_rows
        force[:, size:] = (1.0 - weight) * np.eye(d)
        step = np.zeros((size + d, size + d))
        step[:size] = self._advance(force)
        step[size:, size:] = np.eye(d)
        return step

    def _admittance_step(self, weight: float) -> FloatArray:
        """An admittance sample commanding :math:`(1 - \\alpha) F_a + \\alpha F_i` with
        :math:`\\alpha` = ``weight``."""
        d, size = self.dimension, self.state_size
        filter_transition, filter_input = self._filter
        step = np.zeros((size + 2 * d, size + 2 * d))
        force = self._position_loop_force
        if weight:  # blended with the impedance law (3) of the same sample
            force = (1.0 - weight) * force
            force[:, :size] += weight * self._impedance_rows
        step[:size] = self._advance(force)
        measured = self._basis_map(lambda xi: self._measured(xi)[0], d)
        step[size:, :size] = filter_input @ measured
        step[size:, size:] = filter_transition
        return step

    @cached_property
    def reset(self) -> FloatArray:
        """:math:`(\\xi, w) = R\\, \\xi` at the switch: the law (11) from the sample's state."""
        d, system = self.dimension, self.continuous
        gains = system.position_gains
        inverse = np.linalg.inv(system.model_inertia)

        def filter_state(xi: FloatArray) -> FloatArray:
            wrench, previous = self._measured(xi)
            force = self._impedance_force(xi)
            accel = error_acceleration(force, wrench, system.model_inertia, np.zeros(d), inverse)
            rate = impedance_force_rate(
                xi[d : 2 * d], accel, (wrench - previous) / self.dt, system.inertia_ratio,
                system.target.damping, system.target.stiffness,
            )  # fmt: skip
            desired, desired_rate = reset_admittance_state(
                xi[:d], xi[d : 2 * d], force, rate, accel, gains.stiffness, gains.damping
            )
            return np.concatenate([desired, desired_rate])

        return np.vstack([np.eye(self.state_size), self._basis_map(filter_state, 2 * d)])

    # -- one period ------------------------------------------------------------------------
    def monodromy(self, n: float, delta: float) -> FloatArray:
        """:math:`\\Phi_s`: the state :math:`\\xi` one period later, from the period's start
        (from the end of the handover, where the filter is dropped, with a handover: the same
        nonzero eigenvalues, as the two are cyclic products of the same sample maps)."""
        n = check_fraction("n", n)
        period = samples_in("delta", delta, self.dt)
        impedance = impedance_samples(n, period)
        return self._period_map(
            impedance,
            period - impedance,
            lambda exponent: np.linalg.matrix_power(self.impedance_step, exponent),
            lambda exponent: np.linalg.matrix_power(self.admittance_step, exponent),
        )

    def _period_map(
        self,
        impedance: int,
        admittance: int,
        impedance_power: Callable[[int], FloatArray],
        admittance_power: Callable[[int], FloatArray],
    ) -> FloatArray:
        """The period map for phases of ``impedance`` and ``admittance`` samples, from the
        powers of the per-sample matrices that the callables give."""
        if admittance == 0:
            return impedance_power(impedance)
        before, after = handover_split(self.handover_samples, impedance, admittance)
        phase = admittance_power(admittance - before) @ self.reset
        ending = self.handover(before, after) if before + after else None
        phase = phase[: self.state_size] if ending is None else ending @ phase
        return phase @ impedance_power(impedance - after)

    def spectral_radius(self, n: float, delta: float) -> float:
        """:math:`\\rho(\\Phi_s)`; the sampled closed loop is stable iff it is < 1."""
        return float(np.max(np.abs(np.linalg.eigvals(self.monodromy(n, delta)))))

    def is_stable(self, n: float, delta: float) -> bool:
        return self.spectral_radius(n, delta) < 1.0

    def impedance_is_stable(self) -> bool:
        r"""Plain impedance control, sampled: :math:`\rho(A_{imp}) < 1`."""
        return float(np.max(np.abs(np.linalg.eigvals(self.impedance_step)))) < 1.0

    def admittance_is_stable(self) -> bool:
        r"""Plain (never reset) admittance control, sampled: :math:`\rho(A_{adm}) < 1`."""
        return self.admittance_margin() < 0.0

    def admittance_margin(self) -> float:
        r"""Plain admittance control's growth rate [1/s], :math:`\ln \rho(A_{adm}) / \Delta
        t`: negative when it is stable (the sampled counterpart of
        :meth:`LinearHybridSystem.admittance_margin`)."""
        radius = float(np.max(np.abs(np.linalg.eigvals(self.admittance_step))))
        return math.log(radius) / self.dt if radius > 0.0 else -math.inf


def period_maps(
    system: SampledHybridSystem, periods: list[int], ns: FloatArray
) -> list[FloatArray]:
    """:math:`\\Phi_s` for every (period, n), periods outer: each power of the per-sample
    matrices computed once (by squaring), then a product with the reset."""
    powers: dict[tuple[bool, int], FloatArray] = {}

    def power(impedance: bool, exponent: int) -> FloatArray:
        if (impedance, exponent) not in powers:
            step = system.impedance_step if impedance else system.admittance_step
            powers[impedance, exponent] = np.linalg.matrix_power(step, exponent)
        return powers[impedance, exponent]

    matrices = []
    for period in periods:
        for n in ns:
            impedance = impedance_samples(check_fraction("n", float(n)), period)
            matrices.append(
                system._period_map(
                    impedance,
                    period - impedance,
                    lambda exponent: power(True, exponent),
                    lambda exponent: power(False, exponent),
                )
            )
    return matrices


def spectral_radius_of(matrix: FloatArray) -> float:
    """:math:`\\max |\\lambda|` of ``matrix``; ``inf`` if it overflowed floating point."""
    if not np.all(np.isfinite(matrix)):
        return math.inf
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))


@threadpool_limits.wrap(limits=1, user_api="blas")  # small matrices: one BLAS thread
def sampled_stability_map(
    system_for: Callable[[float], SampledHybridSystem],
    stiffnesses: npt.ArrayLike,
    ns: npt.ArrayLike,
    deltas: npt.ArrayLike,
    *,
    radius_of: Callable[[FloatArray], float] = spectral_radius_of,
    progress: Callable[[int], object] | None = None,
) -> StabilityMap:
    """:math:`\\rho(\\Phi_s)` on the grid deltas x ns x stiffnesses (spectral radius of shape
        (D, N, K)), with the stiffness where plain sampled admittance control loses stability.
    Where a period map overflows floating point (violently unstable) the radius is ``inf``.

        Per stiffness the per-sample matrices are fixed; every (n, delta) is a product of a power
        of each (computed once, by squaring) and the reset.
    """
    k_values = np.asarray(stiffnesses, dtype=float).reshape(-1)
    n_values = np.asarray(ns, dtype=float).reshape(-1)
    d_values = np.asarray(deltas, dtype=float).reshape(-1)
    radius = np.empty((d_values.size, n_values.size, k_values.size))
    admittance_stable = np.empty(k_values.size, dtype=bool)
    for index, stiffness in enumerate(k_values):
        system = system_for(float(stiffness))
        admittance_stable[index] = radius_of(system.admittance_step) < 1.0
        periods = [samples_in("delta", delta, system.dt) for delta in d_values]
        radii = [radius_of(m) for m in period_maps(system, periods, n_values)]
        radius[:, :, index] = np.reshape(radii, (d_values.size, n_values.size))
        if progress is not None:
            progress(1)

    def margin(stiffness: float) -> float:
        system = system_for(stiffness)
        value = radius_of(system.admittance_step)
        return math.log(value) / system.dt if value > 0.0 else -math.inf

    limit = admittance_limit(margin, k_values, admittance_stable)
    return StabilityMap(d_values, n_values, k_values, radius, limit)
