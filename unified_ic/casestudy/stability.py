"""The nominal switched system of the case study (Section IV-B)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from unified_ic.analysis import LinearHybridSystem, StabilityMap, stability_map
from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.gains import PositionLoopGains, TargetImpedance

__all__ = [
    "PAPER_TRIPLE",
    "PaperCheck",
    "case_study_map",
    "case_study_system",
    "time_domain_growth",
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


def time_domain_growth(
    stiffness: float,
    n: float,
    delta: float,
    *,
    dt: float = 1e-4,
    periods: int = 50,
    params: CaseStudyParameters | None = None,
) -> float:
    """Per-period growth of the state of the sampled controllers on the ideal plant.

    The hybrid controller runs at sampling period ``dt`` (fine enough to approach the
    continuous analysis) on the frictionless, noise-free plant with the environment spring,
    from x = 1 mm at rest; the growth is the geometric mean ratio of the energy norm
    sqrt(k_e x^2 + v^2) over the last 20 periods. It approaches the spectral radius of the
    monodromy matrix as ``dt`` shrinks.
    """
    from unified_ic.casestudy.runs import target_impedance
    from unified_ic.controllers import AdmittanceController, HybridController, ImpedanceController
    from unified_ic.plants import MassSpringPlant, WrenchSensor
    from unified_ic.references import ConstantReference
    from unified_ic.simulation import simulate

    p = NOMINAL.nominal() if params is None else params
    target = target_impedance(p)
    controller = HybridController(
        ImpedanceController(target, dt),
        AdmittanceController(target, PositionLoopGains(p.k_p, p.position_damping), dt),
        delta,
        n,
    )
    plant = MassSpringPlant(
        p.m, stiffness, dt=dt, initial_position=1e-3, sensor=WrenchSensor(dt, provide_rate=True)
    )
    log = simulate(
        plant, controller, ConstantReference(0.0), periods * delta, model_inertia=[[p.m_hat]]
    )
    per_period = round(delta / dt)
    energy = np.hypot(
        log.position[::per_period, 0] * np.sqrt(max(stiffness, 1.0)), log.velocity[::per_period, 0]
    )
    window = min(20, len(energy) - 1)
    return float((energy[-1] / energy[-1 - window]) ** (1.0 / window))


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
