"""Build and run the 1-DoF case study of Section IV (controllers, plant, metrics)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from unified_ic.casestudy.parameters import (
    CONTROLLER_KINDS,
    NOMINAL,
    SETTLE_TOLERANCE,
    CaseStudyParameters,
)
from unified_ic.controllers import (
    AdmittanceController,
    DutyCycleSchedule,
    HybridController,
    ImpedanceController,
    InteractionController,
    KnownStiffness,
    RecursiveStiffnessEstimator,
    StiffnessAdaptiveDutyCycle,
)
from unified_ic.exceptions import UnknownNameError
from unified_ic.gains import PositionLoopGains, TargetImpedance
from unified_ic.plants import MassSpringPlant, WrenchSensor, propagate_linear
from unified_ic.references import StepReference
from unified_ic.simulation import SimulationLog, simulate
from unified_ic.validation import FloatArray, check_fraction, check_positive

__all__ = [
    "CONTROLLER_KINDS",
    "SETTLE_TOLERANCE",
    "CaseStudyRun",
    "build_controller",
    "build_plant",
    "ideal_response",
    "run_step_response",
]

_SETTLE_WINDOW = 0.5

Stiffness = float | Callable[[float], float]


def target_impedance(params: CaseStudyParameters) -> TargetImpedance:
    """:math:`M_d, D_d, K_d` of the case study."""
    return TargetImpedance(params.desired_inertia, params.desired_damping, params.K_d)


def build_controller(
    kind: str,
    params: CaseStudyParameters = NOMINAL,
    *,
    n: float = 0.5,
    delta: float = 0.02,
    stiffness: Stiffness | None = None,
    schedule: DutyCycleSchedule | None = None,
) -> InteractionController:
    """A case-study controller.

    Args:
        kind: One of :data:`CONTROLLER_KINDS`.
        params: Case-study parameters.
        n: Duty cycle of ``hybrid``.
        delta: Switching period [s] of the hybrid kinds.
        stiffness: Environment stiffness [N/m] known to ``adaptive`` (constant or profile).
        schedule: Overrides the duty-cycle schedule of the hybrid kinds.
    """
    if kind not in CONTROLLER_KINDS:
        raise UnknownNameError("controller", kind, CONTROLLER_KINDS)
    target = target_impedance(params)
    impedance = ImpedanceController(target, params.dt)
    if kind == "impedance":
        return impedance
    admittance = AdmittanceController(
        target, PositionLoopGains(params.k_p, params.position_damping), params.dt
    )
    if kind == "admittance":
        return admittance
    if schedule is None:
        if kind == "hybrid":
            schedule_or_n: DutyCycleSchedule | float = check_fraction("n", n)
        elif kind == "adaptive":
            known = KnownStiffness(stiffness if stiffness is not None else 0.0)
            schedule_or_n = StiffnessAdaptiveDutyCycle(known, 2500.0)
        else:
            estimator = RecursiveStiffnessEstimator(params.dt, prior=2500.0)
            schedule_or_n = StiffnessAdaptiveDutyCycle(estimator, 2500.0)
    else:
        schedule_or_n = schedule
    return HybridController(
        impedance, admittance, delta, schedule_or_n, handover_time=params.handover_time
    )


def build_plant(
    params: CaseStudyParameters,
    stiffness: Stiffness,
    *,
    seed: int | None = 0,
    substeps: int = 1,
    ideal_sensor: bool = False,
) -> MassSpringPlant:
    """The plant (26)-(27) with the sensor of Section IV-A (delay, noise; seeded)."""
    if ideal_sensor:
        sensor = WrenchSensor(params.dt, provide_rate=True)
    else:
        sensor = WrenchSensor(
            params.dt, delay=params.delay, noise_power=params.noise_power, seed=seed
        )
    return MassSpringPlant(
        params.m,
        stiffness,
        viscous_friction=params.c_v,
        coulomb_friction=params.F_c,
        dt=params.dt,
        substeps=substeps,
        sensor=sensor,
    )


def ideal_response(
    params: CaseStudyParameters,
    stiffness: Stiffness,
    times: FloatArray,
    x0: float = 1.0,
    *,
    substeps: int = 10,
) -> FloatArray:
    """:math:`x_{ref}(t)` of eq. (28): :math:`M_d \\ddot x + D_d \\dot x + (K_d + k_e) x = K_d x_0`,
    from rest, on the sample grid ``times`` (uniform, starting at 0).

    Exact for a constant :math:`k_e`; a time-varying one is frozen over ``substeps`` pieces
    per sample.
    """
    profile = stiffness if callable(stiffness) else (lambda t, k=float(stiffness): k)
    inertia, damping, stiffness_d = params.desired_inertia, params.desired_damping, params.K_d
    out = np.empty(len(times))
    x = v = 0.0
    dt = float(times[1] - times[0]) if len(times) > 1 else params.dt
    pieces = 1 if not callable(stiffness) else substeps
    h = dt / pieces
    for i, t in enumerate(times):
        out[i] = x
        for j in range(pieces):
            k = float(profile(float(t) + (j + 0.5) * h))
            x, v = propagate_linear(x, v, h, inertia, damping, stiffness_d + k, stiffness_d * x0)
    return out


@dataclass
class CaseStudyRun:
    """A step response of the case study with its ideal trajectory and metrics.

    Attributes:
        kind: Controller kind.
        log: The simulation log.
        x_ref: Ideal trajectory (28) on ``log.t`` [m].
        x_ref_final: Final value of the ideal trajectory [m] (normalizes the deviation).
        settings: The options of the run (n, delta, stiffness, seed...).
    """

    kind: str
    log: SimulationLog
    x_ref: FloatArray
    x_ref_final: float
    settings: dict[str, object]

    @property
    def deviation(self) -> FloatArray:
        """Normalized deviation :math:`(x - x_{ref}) / x_{ref,final}`."""
        return (self.log.position[:, 0] - self.x_ref) / self.x_ref_final

    def metrics(self) -> dict[str, object]:
        """``steady_state_error`` (mean normalized deviation over the last 0.5 s),
        ``max_abs_deviation``, ``peak_to_peak_last`` (over the last 0.5 s), ``rms_error_m``,
        ``stable`` (not diverged and settled within :data:`SETTLE_TOLERANCE`), ``diverged``."""
        log = self.log
        deviation = self.deviation
        duration = self.log.duration
        diverged = log.diverged or len(log.t) == 0
        last = log.t >= duration - _SETTLE_WINDOW - 1e-12
        if diverged or not np.any(last):
            steady, spread = float("nan"), float("inf")
        else:
            steady = float(np.mean(deviation[last]))
            spread = float(np.ptp(deviation[last]))
        settled = (not diverged) and spread <= SETTLE_TOLERANCE
        error = log.position[:, 0] - self.x_ref
        return {
            "controller": self.kind,
            **self.settings,
            "steady_state_error": steady,
            "max_abs_deviation": float(np.max(np.abs(deviation)))
            if len(deviation)
            else float("nan"),
            "peak_to_peak_last": spread,
            "rms_error_m": float(np.sqrt(np.mean(error**2))) if len(error) else float("nan"),
            "x_ref_final_m": self.x_ref_final,
            "stable": bool(settled),
            "diverged": bool(diverged),
            "diverged_at_s": log.diverged_at,
        }


def run_step_response(
    kind: str,
    stiffness: Stiffness,
    params: CaseStudyParameters = NOMINAL,
    *,
    n: float = 0.5,
    delta: float = 0.02,
    duration: float = 3.0,
    seed: int | None = 0,
    substeps: int = 1,
    x0: float = 1.0,
    ideal_sensor: bool = False,
    schedule: DutyCycleSchedule | None = None,
    progress: Callable[[int], object] | None = None,
) -> CaseStudyRun:
    """The case-study experiment: :math:`x_0` steps from 0 to ``x0`` [m] at t = 0.

    Args:
        kind: One of :data:`CONTROLLER_KINDS`.
        stiffness: :math:`k_e` [N/m], constant or a function of time.
        params: Case-study parameters (Section IV-A by default).
        n: Duty cycle of the hybrid.
        delta: Switching period [s].
        duration: Simulated time [s].
        seed: Seed of the force-sensor noise.
        substeps: Plant integration pieces per sample (see :class:`MassSpringPlant`).
        x0: Final virtual equilibrium [m].
        ideal_sensor: No delay and no noise (and the exact force rate).
        schedule: Overrides the hybrid's schedule.
        progress: Told the number of samples simulated since its last call, now and then
            (e.g. a progress bar's ``update``).
    """
    check_positive("duration", duration)
    controller = build_controller(
        kind, params, n=n, delta=delta, stiffness=stiffness, schedule=schedule
    )
    plant = build_plant(params, stiffness, seed=seed, substeps=substeps, ideal_sensor=ideal_sensor)
    log = simulate(
        plant,
        controller,
        StepReference(0.0, x0),
        duration,
        model_inertia=np.array([[params.m_hat]]),
        divergence_bound=1e3 * max(abs(x0), 1.0),
        progress=progress,
    )
    full_times = np.arange(round(duration / params.dt) + 1) * params.dt
    x_ref_full = ideal_response(params, stiffness, full_times, x0)
    final_stiffness = stiffness(duration) if callable(stiffness) else float(stiffness)
    x_ref_final = params.K_d * x0 / (params.K_d + final_stiffness)
    settings: dict[str, object] = {
        "ke_N_per_m": None if callable(stiffness) else float(stiffness),
        "n": None
        if kind in ("impedance", "admittance")
        else (n if kind == "hybrid" else "adaptive"),
        "delta_s": None if kind in ("impedance", "admittance") else delta,
        "duration": float(duration),
        "seed": seed,
    }
    return CaseStudyRun(kind, log, x_ref_full[: len(log.t)], x_ref_final, settings)
