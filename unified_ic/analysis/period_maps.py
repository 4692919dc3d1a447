r"""The sampled system's period maps: one period's product of its sample maps, in the
order the controller's clock runs them, and the stability maps over grids of them.

A period of the hybrid controller is a sequence of samples (:class:`~unified_ic.controllers.
clock.SampleStep`, from the controller's own clock); each sample has its map on the sampled
state (:class:`~unified_ic.analysis.SampledHybridSystem`: an impedance sample on
:math:`\xi`, the switch's reset to :math:`(\xi, w)`, admittance samples on
:math:`(\xi, w)`, the handover's samples on :math:`(\xi, w)` before the switch back and on
:math:`(\xi, h)` after it). :func:`period_map` multiplies them, runs of plain samples by
powers computed once (:class:`Powers`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Protocol

import numpy as np
import numpy.typing as npt
from threadpoolctl import threadpool_limits

from unified_ic.analysis.stability_map import StabilityMap, admittance_limit
from unified_ic.controllers.clock import Phase, SampleStep, SwitchingClock
from unified_ic.validation import FloatArray, check_fraction, samples_in

__all__ = [
    "Powers",
    "SampleMaps",
    "period_map",
    "period_maps",
    "sampled_stability_map",
    "spectral_radius_of",
    "steady_steps",
]


class SampleMaps(Protocol):
    """The sample maps of a sampled system (:class:`~unified_ic.analysis.SampledHybridSystem`)."""

    @property
    def dt(self) -> float: ...

    @property
    def handover_samples(self) -> int: ...

    @property
    def dimension(self) -> int: ...

    @property
    def state_size(self) -> int: ...

    @property
    def impedance_step(self) -> FloatArray: ...

    @property
    def admittance_step(self) -> FloatArray: ...

    @property
    def reset(self) -> FloatArray: ...

    @property
    def hold(self) -> FloatArray: ...

    def admittance_map(self, weight: float) -> FloatArray: ...

    def held_map(self, weight: float) -> FloatArray: ...


def period_map(system: SampleMaps, steps: list[SampleStep], powers: Powers) -> FloatArray:
    r"""The product of ``system``'s sample maps over one period's ``steps``
    (:func:`steady_steps`), from a sample whose state is :math:`\xi`; runs of plain samples
    by ``powers``."""
    start = next(
        i for i, s in enumerate(steps)
        if (s.phase == Phase.IMPEDANCE and s.weight == 1.0) or s.phase == Phase.SWITCH
    )  # fmt: skip
    size = system.state_size
    product = np.eye(size)
    for step, count in _runs(steps[start:] + steps[:start]):
        if product.shape[0] != _size_before(system, step):  # the filter (or h) dropped
            product = product[:size]
        if step.phase == Phase.SWITCH:
            product = powers(False, count - 1) @ system.admittance_step @ system.reset @ product
        elif step.phase == Phase.ADMITTANCE:
            matrix = powers(False, count) if step.weight == 0.0 else None
            product = (
                matrix if matrix is not None
                else np.linalg.matrix_power(system.admittance_map(step.weight), count)
            ) @ product  # fmt: skip
        elif step.hold:
            product = system.held_map(step.weight) @ system.hold @ product
        elif step.weight != 1.0:
            product = np.linalg.matrix_power(system.held_map(step.weight), count) @ product
        else:
            product = powers(True, count) @ product
    return product[:size]


def _size_before(system: SampleMaps, step: SampleStep) -> int:
    r"""The state a sample takes: :math:`\xi`, :math:`(\xi, w)` or :math:`(\xi, h)`."""
    d, size = system.dimension, system.state_size
    if step.phase == Phase.ADMITTANCE or step.hold:
        return size + 2 * d
    if step.phase == Phase.IMPEDANCE and step.weight != 1.0:
        return size + d
    return size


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
def steady_steps(n: float, period: int, handover: int) -> list[SampleStep]:
    """The samples of one steady period of a constant ``n``, ``period`` samples and a
    handover of ``handover`` samples, from the controller's clock (kept: the same for every
    system)."""
    return SwitchingClock(period, handover, lambda t: n, 1.0).steady_period()


class Powers:
    """Powers of a system's plain impedance and admittance sample maps, each computed once
    (by squaring)."""

    def __init__(self, system: SampleMaps) -> None:
        self.system = system
        self._powers: dict[tuple[bool, int], FloatArray] = {}

    def __call__(self, impedance: bool, exponent: int) -> FloatArray:
        key = (impedance, exponent)
        if key not in self._powers:
            step = self.system.impedance_step if impedance else self.system.admittance_step
            self._powers[key] = np.linalg.matrix_power(step, exponent)
        return self._powers[key]


def period_maps(system: SampleMaps, periods: list[int], ns: FloatArray) -> list[FloatArray]:
    r""":math:`\Phi_s` for every (period, n), periods outer: each power of the per-sample
    matrices computed once (by squaring), then the products of each period."""
    powers = Powers(system)
    return [
        period_map(
            system,
            steady_steps(check_fraction("n", float(n)), period, system.handover_samples),
            powers,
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
    system_for: Callable[[float], SampleMaps],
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
