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

import functools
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
from unified_ic.controllers.clock import Phase, SampleStep, SwitchingClock
from unified_ic.exceptions import InvalidParameterError
from unified_ic.kernels import (
    FilterGains,
    ImpedanceGains,
    LoopGains,
    admittance_sample,
    blend,
    filter_gains,
    impedance_force,
    impedance_gains,
    loop_gains,
    switch_sample,
)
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
    def _gains(self) -> tuple[ImpedanceGains, LoopGains, FilterGains]:
        """The laws' gain records, as the controllers pack them."""
        system = self.continuous
        return (
            impedance_gains(system.target.impedance_record),
            loop_gains(system.position_gains.loop_record),
            filter_gains(system.target.filter_record(self.dt)),
        )

    def _measured(self, xi: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Measured wrench now and one sample ago, from the state's wrench history."""
        d, delay = self.dimension, self.delay_samples
        now = xi[(2 + delay) * d : (3 + delay) * d]
        before = xi[(3 + delay) * d : (4 + delay) * d]
        return now, before

    # -- the controllers' recipes on the state ----------------------------------------------
    def _impedance_force(self, xi: FloatArray) -> FloatArray:
        """The impedance law (3) of the sample (:func:`~unified_ic.kernels.impedance_force`)."""
        d, system = self.dimension, self.continuous
        wrench, _ = self._measured(xi)
        return impedance_force(
            xi[:d].copy(), xi[d : 2 * d].copy(), wrench.copy(), system.model_inertia,
            np.zeros(d), self._gains[0],
        )  # fmt: skip

    def _admittance(self, z: FloatArray, weight: float) -> tuple[FloatArray, FloatArray]:
        r"""An admittance sample on :math:`(\xi, w)` (:func:`~unified_ic.kernels.admittance_sample`,
        blended with the impedance force by ``weight`` as the handover does): its force and
        the filter's next state."""
        d, size = self.dimension, self.state_size
        xi, w = z[:size], z[size:]
        _, loop, filter_record = self._gains
        force, error, rate = admittance_sample(
            xi[:d].copy(), xi[d : 2 * d].copy(), w[:d].copy(), w[d:].copy(),
            self._measured(xi)[0].copy(), self.continuous.model_inertia, loop, filter_record,
            self.dt,
        )  # fmt: skip
        if weight:
            force = blend(self._impedance_force(xi), force, weight)
        return force, np.concatenate([error, rate])

    def _switch(self, xi: FloatArray) -> FloatArray:
        """The filter's state set by the reset (11) at a switch
        (:func:`~unified_ic.kernels.switch_sample`), from the delayed wrench and its backward
        difference."""
        d, system = self.dimension, self.continuous
        wrench, previous = self._measured(xi)
        impedance, loop, _ = self._gains
        desired, desired_rate = switch_sample(
            xi[:d].copy(), xi[d : 2 * d].copy(), wrench.copy(), (wrench - previous) / self.dt,
            system.model_inertia, self._inverse_inertia, np.zeros(d), impedance, loop,
        )  # fmt: skip
        return np.concatenate([desired, desired_rate])

    @cached_property
    def _inverse_inertia(self) -> FloatArray:
        return np.linalg.inv(self.continuous.model_inertia)

    def _linear(self, function: Callable[[FloatArray], FloatArray], size: int) -> FloatArray:
        """The matrix of the linear map ``function`` on vectors of ``size``, column by column
        from the basis (the recipes are linear in the state)."""
        return np.column_stack([function(basis) for basis in np.eye(size)])

    def _advance(self, force: FloatArray) -> FloatArray:
        r"""Rows of the next :math:`\xi` given the rows ``force`` (d, columns) of the held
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
    def _impedance_rows(self) -> FloatArray:
        r"""The impedance law (3) on :math:`\xi`, (d, size)."""
        return self._linear(self._impedance_force, self.state_size)

    @cached_property
    def impedance_step(self) -> FloatArray:
        r""":math:`\xi_{k+1} = A_{imp} \xi_k` for an impedance sample."""
        return self._advance(self._impedance_rows)

    @cached_property
    def admittance_step(self) -> FloatArray:
        r""":math:`(\xi, w)_{k+1} = A_{adm} (\xi, w)_k` for an admittance sample."""
        return self._admittance_step(0.0)

    @cached_property
    def _by_weight(self) -> dict[tuple[bool, float], FloatArray]:
        """The handover's sample maps made so far, by (admittance?, weight)."""
        return {}

    def _admittance_step(self, weight: float) -> FloatArray:
        r"""An admittance sample commanding :math:`(1 - \alpha) F_a + \alpha F_i` with
        :math:`\alpha` = ``weight``."""
        if (True, weight) not in self._by_weight:
            self._by_weight[True, weight] = self._make_admittance_step(weight)
        return self._by_weight[True, weight]

    def _make_admittance_step(self, weight: float) -> FloatArray:
        d, size = self.dimension, self.state_size
        columns = [self._admittance(z, weight) for z in np.eye(size + 2 * d)]
        step = np.zeros((size + 2 * d, size + 2 * d))
        step[:size] = self._advance(np.column_stack([force for force, _ in columns]))
        step[size:] = np.column_stack([state for _, state in columns])
        return step

    def _held_step(self, weight: float) -> FloatArray:
        r"""An impedance sample of a handover on :math:`(\xi, h)`: it commands
        :math:`\alpha F_i + (1 - \alpha) h` with :math:`\alpha` = ``weight``; ``h`` is
        kept."""
        if (False, weight) not in self._by_weight:
            self._by_weight[False, weight] = self._make_held_step(weight)
        return self._by_weight[False, weight]

    def _make_held_step(self, weight: float) -> FloatArray:
        d, size = self.dimension, self.state_size
        force = self._linear(
            lambda z: blend(self._impedance_force(z[:size]), z[size:].copy(), weight), size + d
        )
        step = np.zeros((size + d, size + d))
        step[:size] = self._advance(force)
        step[size:, size:] = np.eye(d)
        return step

    @cached_property
    def _hold(self) -> FloatArray:
        r""":math:`(\xi, h)` from :math:`(\xi, w)` at a handover's switch back: the filter
        dropped, the position loop's force (4) of the sample held."""
        d, size = self.dimension, self.state_size
        hold = np.zeros((size + d, size + 2 * d))
        hold[:size, :size] = np.eye(size)
        hold[size:] = self._linear(lambda z: self._admittance(z, 0.0)[0], size + 2 * d)
        return hold

    @cached_property
    def reset(self) -> FloatArray:
        r""":math:`(\xi, w) = R\, \xi` at the switch: the law (11) from the sample's state."""
        return np.vstack([np.eye(self.state_size), self._linear(self._switch, self.state_size)])

    # -- one period ------------------------------------------------------------------------
    def steps(self, n: float, delta: float) -> list[SampleStep]:
        """The samples of one steady period of duty cycle ``n`` and period ``delta`` [s], as
        the controller's clock gives them."""
        n = check_fraction("n", n)
        return _steady_steps(n, samples_in("delta", delta, self.dt), self.handover_samples)

    def monodromy(self, n: float, delta: float) -> FloatArray:
        r""":math:`\Phi_s`: the state :math:`\xi` one period later, from the first impedance
        sample of the law alone (after the handover, where the filter is dropped; from the
        switch where a period has none): the same nonzero eigenvalues from any sample, the
        maps being cyclic products of the same sample maps."""
        return self.period_map(self.steps(n, delta), _Powers(self))

    def period_map(self, steps: list[SampleStep], powers: _Powers) -> FloatArray:
        r"""The product of the sample maps of one period ``steps`` (:meth:`steps`), from a
        sample whose state is :math:`\xi`; runs of plain samples by ``powers``."""
        start = next(
            i for i, s in enumerate(steps)
            if (s.phase == Phase.IMPEDANCE and s.weight == 1.0) or s.phase == Phase.SWITCH
        )  # fmt: skip
        size = self.state_size
        product = np.eye(size)
        for step, count in _runs(steps[start:] + steps[:start]):
            if product.shape[0] != self._size_before(step):  # the filter (or h) dropped
                product = product[:size]
            if step.phase == Phase.SWITCH:
                product = powers(False, count - 1) @ self.admittance_step @ self.reset @ product
            elif step.phase == Phase.ADMITTANCE:
                matrix = powers(False, count) if step.weight == 0.0 else None
                product = (
                    matrix if matrix is not None
                    else np.linalg.matrix_power(self._admittance_step(step.weight), count)
                ) @ product  # fmt: skip
            elif step.hold:
                product = self._held_step(step.weight) @ self._hold @ product
            elif step.weight != 1.0:
                product = np.linalg.matrix_power(self._held_step(step.weight), count) @ product
            else:
                product = powers(True, count) @ product
        return product[:size]

    def _size_before(self, step: SampleStep) -> int:
        r"""The state a sample takes: :math:`\xi`, :math:`(\xi, w)` or :math:`(\xi, h)`."""
        d, size = self.dimension, self.state_size
        if step.phase == Phase.ADMITTANCE or step.hold:
            return size + 2 * d
        if step.phase == Phase.IMPEDANCE and step.weight != 1.0:
            return size + d
        return size

    def spectral_radius(self, n: float, delta: float) -> float:
        r""":math:`\rho(\Phi_s)`; the sampled closed loop is stable iff it is < 1."""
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


def _runs(steps: list[SampleStep]) -> list[tuple[SampleStep, int]]:
    """Consecutive equal samples as (sample, count); a switch takes the plain admittance
    samples after it into its run."""
    runs: list[tuple[SampleStep, int]] = []
    for step in steps:
        key = (step.phase, step.weight, step.hold)
        if runs and not step.hold:
            last, count = runs[-1]
            same = (last.phase, last.weight, last.hold) == key
            follows_switch = last.phase == Phase.SWITCH and key == (Phase.ADMITTANCE, 0.0, False)
            if same or follows_switch:
                runs[-1] = (last, count + 1)
                continue
        runs.append((step, 1))
    return runs


@functools.lru_cache(maxsize=4096)
def _steady_steps(n: float, period: int, handover: int) -> list[SampleStep]:
    return SwitchingClock(period, handover, lambda t: n, 1.0).steady_period()


class _Powers:
    """Powers of a system's plain impedance and admittance sample maps, each computed once
    (by squaring)."""

    def __init__(self, system: SampledHybridSystem) -> None:
        self.system = system
        self._powers: dict[tuple[bool, int], FloatArray] = {}

    def __call__(self, impedance: bool, exponent: int) -> FloatArray:
        key = (impedance, exponent)
        if key not in self._powers:
            step = self.system.impedance_step if impedance else self.system.admittance_step
            self._powers[key] = np.linalg.matrix_power(step, exponent)
        return self._powers[key]


def period_maps(
    system: SampledHybridSystem, periods: list[int], ns: FloatArray
) -> list[FloatArray]:
    r""":math:`\Phi_s` for every (period, n), periods outer: each power of the per-sample
    matrices computed once (by squaring), then the products of each period."""
    powers = _Powers(system)
    return [
        system.period_map(
            _steady_steps(check_fraction("n", float(n)), period, system.handover_samples), powers
        )
        for period in periods
        for n in ns
    ]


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
