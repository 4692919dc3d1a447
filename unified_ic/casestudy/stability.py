"""The nominal switched system of the case study (Section IV-B)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from unified_ic.analysis import (
    LinearHybridSystem,
    SampledHybridSystem,
    StabilityBorders,
    StabilityMap,
    sampled_stability_map,
    stability_borders,
    stability_map,
)
from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.controllers.hybrid import handover_samples
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.gains import PositionLoopGains, TargetImpedance
from unified_ic.validation import check_positive, samples_in

__all__ = [
    "ANALYSES",
    "PAPER_TRIPLE",
    "PaperCheck",
    "analysed_system",
    "case_study_borders",
    "case_study_map",
    "case_study_system",
    "check_analysis",
    "sampled_case_study_system",
    "simulated_border",
    "simulated_growth_rate",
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
    with ``m_hat = m = 1 kg`` and ``M_d = m_hat``. The plant's viscous friction ``c_v`` is
    part of the linear model (zero in the nominal one); Coulomb friction and noise are not.
    """
    p = NOMINAL.nominal() if params is None else params
    return LinearHybridSystem.create(
        plant_inertia=p.m,
        model_inertia=p.m_hat,
        target=TargetImpedance(p.desired_inertia, p.desired_damping, p.K_d),
        position_gains=PositionLoopGains(p.k_p, p.position_damping),
        environment_stiffness=stiffness,
        plant_damping=p.c_v,
    )


def sampled_case_study_system(
    stiffness: float,
    dt: float | None = None,
    params: CaseStudyParameters | None = None,
    *,
    delay: float | None = None,
) -> SampledHybridSystem:
    """The switched system as the controllers run it at sampling period ``dt`` [s]
    (default: the parameters'), with a force-measurement delay of ``delay`` [s] (default:
    the parameters', zero in the nominal model) and the parameters' handover."""
    p = NOMINAL.nominal() if params is None else params
    period = p.dt if dt is None else check_positive("dt", dt)
    lag = p.delay if delay is None else delay
    delay_samples = 0 if lag == 0.0 else samples_in("delay", lag, period)
    return SampledHybridSystem(
        case_study_system(stiffness, p), period, delay_samples,
        handover_samples=handover_samples(p.handover_time, period),
    )  # fmt: skip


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
    from unified_ic.casestudy.controllers import build_controller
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
    *,
    analysis: str = "continuous",
) -> StabilityMap:
    """Stability map of the case study; defaults: 101 n in [0, 1], 200 k_e log-spaced in
    [1e2, 1e6] N/m. ``analysis`` is ``"continuous"`` (16)-(18) or ``"sampled"`` (the
    controllers as they run: :func:`sampled_case_study_system`)."""
    n_grid = np.linspace(0.0, 1.0, 101) if ns is None else ns
    k_grid = np.logspace(2, 6, 200) if stiffnesses is None else stiffnesses
    if check_analysis(analysis) == "sampled":
        return sampled_stability_map(
            lambda k: sampled_case_study_system(k, params=params), k_grid, n_grid, deltas
        )
    return stability_map(lambda k: case_study_system(k, params), k_grid, n_grid, deltas)


#: The analyses of the case study: the paper's continuous-time one, (16)-(18), and the
#: sampled one of the controllers as they run (sampling, hold, delay, discrete filter).
ANALYSES = ("sampled", "continuous")


def check_analysis(analysis: str) -> str:
    """``analysis`` if it is one of :data:`ANALYSES`."""
    if analysis not in ANALYSES:
        raise UnknownNameError("analysis", analysis, ANALYSES)
    return analysis


def analysed_system(
    stiffness: float, params: CaseStudyParameters, analysis: str
) -> LinearHybridSystem | SampledHybridSystem:
    """The case study's switched system at ``stiffness`` [N/m] for ``analysis``: its
    ``spectral_radius(n, delta)``, ``monodromy``, ``impedance_is_stable()`` and
    ``admittance_is_stable()`` mean the same in both."""
    if check_analysis(analysis) == "sampled":
        return sampled_case_study_system(stiffness, params=params)
    return case_study_system(stiffness, params)


def case_study_borders(
    n: float,
    delta: float,
    params: CaseStudyParameters,
    *,
    analysis: str = "sampled",
    ke_min: float = 1.0,
    ke_max: float = 1e7,
    rtol: float = 1e-4,
) -> StabilityBorders:
    """The stability borders in k_e of the case study's controller (n, delta) on
    ``[ke_min, ke_max]`` (see :func:`unified_ic.analysis.stability_borders`)."""
    check_analysis(analysis)
    return stability_borders(
        lambda k: analysed_system(k, params, analysis).spectral_radius(n, delta),
        ke_min, ke_max, rtol=rtol,
    )  # fmt: skip


def simulated_growth_rate(
    stiffness: float,
    n: float,
    delta: float,
    params: CaseStudyParameters,
    *,
    duration: float = 4.0,
    seed: int | None = 0,
) -> float:
    """The growth rate [1/s] of the hybrid controller (n, delta) as ``sim1d`` runs it on
    ``params``' plant at ``stiffness`` [N/m]: negative when the step response converges.

    The envelope of the distance to the final equilibrium, its maxima over windows of five
    periods (at least 0.1 s), is fitted by a line in log scale over the run's second half;
    a run that diverges grows (``inf``). With ``params`` free of Coulomb friction and noise
    this is what the sampled analysis predicts as :math:`\\ln\\rho(\\Phi_s)/\\delta`."""
    from unified_ic.casestudy.runs import run_step_response

    run = run_step_response(
        "hybrid", stiffness, params, n=n, delta=delta, duration=duration, seed=seed
    )
    if run.log.diverged:
        return math.inf
    distance = np.abs(run.log.position[:, 0] - run.x_ref_final)
    window = max(5 * samples_in("delta", delta, params.dt), round(0.1 / params.dt))
    half = len(distance) // 2
    count = (len(distance) - half) // window
    if count < 2:
        raise InvalidParameterError(
            "duration", duration, f"at least 4 windows of {window * params.dt:g} s"
        )
    maxima = distance[half : half + count * window].reshape(count, window).max(axis=1)
    times = (half + window * (np.arange(count) + 0.5)) * params.dt
    logs = np.log(np.maximum(maxima, 1e-300))
    return float(np.polyfit(times, logs, 1)[0])


def simulated_border(
    n: float,
    delta: float,
    params: CaseStudyParameters,
    low: float,
    high: float,
    *,
    rtol: float = 1e-3,
    duration: float = 4.0,
) -> float:
    """The stiffness [N/m] in ``[low, high]`` where :func:`simulated_growth_rate` changes
    sign, by bisection in log scale to ``rtol``; ``low`` must converge and ``high`` grow."""

    def grows(k: float) -> bool:
        return simulated_growth_rate(k, n, delta, params, duration=duration) > 0.0

    if grows(low) or not grows(high):
        raise InvalidParameterError(
            "(low, high)", (low, high), "a bracket whose low end converges and high end grows"
        )
    while high / low - 1.0 > rtol:
        middle = math.sqrt(low * high)
        if grows(middle):
            high = middle
        else:
            low = middle
    return math.sqrt(low * high)
