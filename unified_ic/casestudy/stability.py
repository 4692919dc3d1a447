"""The nominal switched system of the case study (Section IV-B)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from unified_ic.analysis import (
    LinearHybridSystem,
    SampledHybridSystem,
    StabilityMap,
    stability_map,
)
from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.gains import PositionLoopGains, TargetImpedance
from unified_ic.validation import check_positive, samples_in

__all__ = [
    "PAPER_TRIPLE",
    "PaperCheck",
    "case_study_map",
    "case_study_system",
    "sampled_case_study_system",
    "time_domain_decay",
]


class PaperCheck(NamedTuple):
    """A stability statement of the paper's text."""

    n: float
    delta: float
    stiffnesses: tuple[float, ...]
    stable: tuple[bool, ...]


#: Section IV-B: for n = 0.4, delta = 20 ms the system is stable at 2e4 N/m, unstable at
#: 2.5e4 N/m and stable again at 3e4 N/m.
PAPER_TRIPLE = PaperCheck(0.4, 0.02, (2e4, 2.5e4, 3e4), (True, False, True))


def case_study_system(
    stiffness: float, params: CaseStudyParameters | None = None
) -> LinearHybridSystem:
    """The switched system (10)-(14) for environment stiffness ``stiffness`` [N/m].

    ``params`` defaults to the nominal (ideal) model of the analysis: Section IV-A's gains
    with ``m_hat = m = 1 kg`` and ``M_d = m_hat``.
    """
    p = NOMINAL.nominal() if params is None else params
    return LinearHybridSystem.create(
        plant_inertia=p.m,
        model_inertia=p.m_hat,
        target=TargetImpedance(p.desired_inertia, p.desired_damping, p.K_d),
        position_gains=PositionLoopGains(p.k_p, p.position_damping),
        environment_stiffness=stiffness,
    )


def sampled_case_study_system(
    stiffness: float,
    dt: float | None = None,
    params: CaseStudyParameters | None = None,
    *,
    delay: float = 0.0,
) -> SampledHybridSystem:
    """The switched system as the controllers run it at sampling period ``dt`` [s]
    (default: the parameters' 1 ms), with a force-measurement delay of ``delay`` [s]."""
    p = NOMINAL.nominal() if params is None else params
    period = p.dt if dt is None else check_positive("dt", dt)
    delay_samples = 0 if delay == 0.0 else samples_in("delay", delay, period)
    return SampledHybridSystem(case_study_system(stiffness, p), period, delay_samples)


def time_domain_decay(
    stiffness: float,
    n: float,
    delta: float,
    *,
    dt: float = 1e-4,
    periods: int = 100,
    params: CaseStudyParameters | None = None,
) -> float:
    """Per-period decay (< 1) or growth (> 1) of the simulated hybrid controller.

    The controllers run at sampling period ``dt`` on the ideal plant (spring environment,
    no friction, noise or delay), from x = 1 mm at rest, for ``periods`` periods. The rate is
    the ratio of the largest state norm over the last 10 periods to the largest over the first
    10, to the power 1 / (periods - 10); taking maxima over windows keeps the oscillation of
    complex eigenvalue pairs out of the estimate.
    """
    from unified_ic.casestudy.runs import build_controller
    from unified_ic.plants import MassSpringPlant, WrenchSensor
    from unified_ic.references import ConstantReference
    from unified_ic.simulation import simulate

    p = (NOMINAL.nominal() if params is None else params).with_overrides(dt=dt)
    controller = build_controller("hybrid", p, n=n, delta=delta)
    plant = MassSpringPlant(
        p.m, stiffness, dt=dt, initial_position=1e-3, sensor=WrenchSensor(dt, provide_rate=True)
    )
    log = simulate(
        plant, controller, ConstantReference(0.0), periods * delta, model_inertia=[[p.m_hat]]
    )
    per_period = samples_in("delta", delta, dt)
    norm = np.hypot(log.position[:, 0] * np.sqrt(max(stiffness, 1.0) / p.m), log.velocity[:, 0])
    first = norm[: 10 * per_period].max()
    last = norm[-10 * per_period :].max()
    return float((last / first) ** (1.0 / (periods - 10)))


def case_study_map(
    deltas: npt.ArrayLike,
    ns: npt.ArrayLike | None = None,
    stiffnesses: npt.ArrayLike | None = None,
    params: CaseStudyParameters | None = None,
) -> StabilityMap:
    """Stability map of the case study; defaults: 101 n in [0, 1], 200 k_e log-spaced in
    [1e2, 1e6] N/m."""
    n_grid = np.linspace(0.0, 1.0, 101) if ns is None else ns
    k_grid = np.logspace(2, 6, 200) if stiffnesses is None else stiffnesses
    return stability_map(lambda k: case_study_system(k, params), k_grid, n_grid, deltas)
