r"""The switched system as the controllers run it: sampled, with zero-order hold.

The continuous analysis of :mod:`unified_ic.analysis.hybrid_system` is the paper's. The
controllers, however, run at a sampling period :math:`\Delta t`; with the paper's stiff
position loop (:math:`\sqrt{k_p/m}\,\Delta t = 1` at 1 kHz) the sampled closed loop differs
noticeably. This module builds the exact discrete-time model of the implementation: every
sample map is the controllers' own recipe (:mod:`unified_ic.kernels.samples`) evaluated on a
basis of the sampled state, and a period is the controller's own sequence of samples
(:class:`~unified_ic.controllers.clock.SwitchingClock`, :mod:`unified_ic.analysis.period_maps`):

- plant: :math:`z = (e, \dot e)` advanced by a sample of the plant (exact for the spring
  environment, :mod:`unified_ic.analysis.sampled_plants`);
- measured force :math:`\tilde F_k` with a delay of :math:`N_d` samples and its backward
  difference: the state carries the wrench history;
- impedance samples: eq. (3); admittance samples: the filter :math:`w = (e_d, \dot e_d)`
  stepped as the controller steps it, and eq. (4); the switch: the reset (11);
- the handover (``handover_samples``): before the switch back
  :math:`(1-\alpha_j) F_a + \alpha_j F_i` with the filter running, at it the filter dropped
  and that sample's admittance force :math:`h` held, after it
  :math:`\alpha_j F_i + (1-\alpha_j) h` (the state carries :math:`h` until the handover ends).

The one-period map :math:`\Phi_s` acts on :math:`\xi`; the sampled closed loop is
exponentially stable iff :math:`\rho(\Phi_s) < 1`. As :math:`\Delta t \to 0` (no delay)
:math:`\rho(\Phi_s) \to \rho(\Phi)` of the continuous analysis (tests check it).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from unified_ic.analysis.hybrid_system import LinearHybridSystem
from unified_ic.analysis.period_maps import Powers, period_map, steady_steps
from unified_ic.analysis.sampled_plants import SampledPlant, SpringPlant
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

__all__ = ["MAX_DELAY_SAMPLES", "SampledHybridSystem"]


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
        return self.admittance_map(0.0)

    @cached_property
    def _by_weight(self) -> dict[tuple[bool, float], FloatArray]:
        """The handover's sample maps made so far, by (admittance?, weight)."""
        return {}

    def admittance_map(self, weight: float) -> FloatArray:
        r"""An admittance sample commanding :math:`(1 - \alpha) F_a + \alpha F_i` with
        :math:`\alpha` = ``weight``, on :math:`(\xi, w)`."""
        if (True, weight) not in self._by_weight:
            d, size = self.dimension, self.state_size
            columns = [self._admittance(z, weight) for z in np.eye(size + 2 * d)]
            step = np.zeros((size + 2 * d, size + 2 * d))
            step[:size] = self._advance(np.column_stack([force for force, _ in columns]))
            step[size:] = np.column_stack([state for _, state in columns])
            self._by_weight[True, weight] = step
        return self._by_weight[True, weight]

    def held_map(self, weight: float) -> FloatArray:
        r"""An impedance sample of a handover on :math:`(\xi, h)`: it commands
        :math:`\alpha F_i + (1 - \alpha) h` with :math:`\alpha` = ``weight``; ``h`` is
        kept."""
        if (False, weight) not in self._by_weight:
            d, size = self.dimension, self.state_size
            force = self._linear(
                lambda z: blend(self._impedance_force(z[:size]), z[size:].copy(), weight),
                size + d,
            )
            step = np.zeros((size + d, size + d))
            step[:size] = self._advance(force)
            step[size:, size:] = np.eye(d)
            self._by_weight[False, weight] = step
        return self._by_weight[False, weight]

    @cached_property
    def hold(self) -> FloatArray:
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
    def monodromy(self, n: float, delta: float) -> FloatArray:
        """:math:`\\Phi_s`: the state :math:`\\xi` one period later, from the first impedance
        sample of the law alone (after the handover, where the filter is dropped; from the
        switch where a period has none): the same nonzero eigenvalues from any sample, the
        maps being cyclic products of the same sample maps
        (:func:`~unified_ic.analysis.period_maps.period_map`)."""
        period = samples_in("delta", delta, self.dt)
        steps = steady_steps(check_fraction("n", n), period, self.handover_samples)
        return period_map(self, steps, Powers(self))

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
