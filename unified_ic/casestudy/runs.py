"""Build and run the 1-DoF case study of Section IV (controllers, plant, metrics)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from unified_ic.casestudy.controllers import Stiffness, build_controller
from unified_ic.casestudy.parameters import NOMINAL, SETTLE_TOLERANCE, CaseStudyParameters
from unified_ic.controllers import DutyCycleSchedule
from unified_ic.plants import MassSpringPlant, WrenchSensor, propagate_linear
from unified_ic.references import StepReference
from unified_ic.scenarios.kinds import controller_kind
from unified_ic.simulation import SimulationLog, simulate
from unified_ic.validation import FloatArray, check_positive

__all__ = [
    "SETTLE_TOLERANCE",
    "CaseStudyRun",
    "build_plant",
    "ideal_response",
    "run_step_response",
]

_SETTLE_WINDOW = 0.5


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
    settings: Mapping[str, Mapping[str, Any]] | None = None,
    schedule: DutyCycleSchedule | None = None,
    progress: Callable[[int], object] | None = None,
) -> CaseStudyRun:
    """The case-study experiment: :math:`x_0` steps from 0 to ``x0`` [m] at t = 0.

    Args:
        kind: A registered controller kind
            (:func:`~unified_ic.scenarios.kinds.controller_kinds`).
        stiffness: :math:`k_e` [N/m], constant or a function of time.
        params: Case-study parameters (Section IV-A by default).
        n: Duty cycle of the hybrid.
        delta: Switching period [s].
        duration: Simulated time [s].
        seed: Seed of the force-sensor noise.
        substeps: Plant integration pieces per sample (see :class:`MassSpringPlant`).
        x0: Final virtual equilibrium [m].
        ideal_sensor: No delay and no noise (and the exact force rate).
        settings: The kinds' own settings, e.g. ``{"adaptive": {"stiffness": "estimated"}}``
            (:func:`~unified_ic.casestudy.controllers.build_controller`).
        schedule: Overrides the hybrid's schedule.
        progress: Told the number of samples simulated since its last call, now and then
            (e.g. a progress bar's ``update``).
    """
    check_positive("duration", duration)
    controller = build_controller(
        kind, params, n=n, delta=delta, stiffness=stiffness, settings=settings, schedule=schedule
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
    registered = controller_kind(kind)
    record: dict[str, object] = {
        "ke_N_per_m": None if callable(stiffness) else float(stiffness),
        "n": (n if registered.fixed_duty_cycle else "adaptive") if registered.switches else None,
        "delta_s": delta if registered.switches else None,
        "duration": float(duration),
        "seed": seed,
    }
    return CaseStudyRun(kind, log, x_ref_full[: len(log.t)], x_ref_final, record)
