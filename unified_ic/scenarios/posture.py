"""The posture an arm's analysis is linearized at: its scenario's impedance run in contact."""

from __future__ import annotations

import dataclasses

import numpy as np

from unified_ic.exceptions import InvalidParameterError, RunFailedError
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.validation import FloatArray

__all__ = ["contact_posture"]


def contact_posture(spec: ScenarioSpec) -> FloatArray:
    """:math:`q^*`: the posture of the scenario run with the impedance controller and
    without joint friction (the linear model has none; friction can hold a light arm off the
    table), at the middle of its contact window (impedance holds the contact at every
    stiffness)."""
    from unified_ic.scenarios.runner import run_scenario

    start, end = spec.metrics.contact_window
    middle = 0.5 * (start + end)
    probe = dataclasses.replace(
        spec,
        duration=middle,
        friction_scale=0.0,
        controller=dataclasses.replace(spec.controller, kind="impedance"),
    )
    result = run_scenario(probe)
    log = result.log
    if len(log["t"]) < round(middle / spec.dt) + 1:  # it stopped early: say where and how
        raise RunFailedError(
            f"the analysis of scenario {spec.name!r} linearizes at the posture of its impedance "
            f"run (without joint friction) at t = {middle:g} s, but that run "
            f"{_early_end(spec, result.summary, log)}"
        )
    if not log["penetration"][-1] > 0.0:
        raise InvalidParameterError(
            "scenario", spec.name, "one whose impedance run touches the table in its contact window"
        )
    return np.array(log["q"][-1])


def _early_end(spec: ScenarioSpec, summary: dict[str, object], log: dict[str, FloatArray]) -> str:
    """How a run that ended early ended, in words: its failure, its safety stop, or the
    bound its last sample crossed when it diverged (see :mod:`~unified_ic.scenarios.runner`)."""
    from unified_ic.robots import robot_settings
    from unified_ic.scenarios.runner import DIVERGENCE_ERROR_M, DIVERGENCE_VELOCITY_FACTOR

    if summary.get("failure"):
        return f"failed {summary['failure']}"
    if summary.get("stopped_by"):
        return f"made a safety stop at t = {summary['stopped_at_s']:.4g} s: {summary['stopped_by']}"
    if not len(log["t"]):
        return "diverged at its first sample"
    error = float(np.linalg.norm(log["x_ee"][-1] - log["x0"][-1]))
    settings = robot_settings(spec.robot)
    limits = np.array(settings.velocity_limit)
    joint = int(np.argmax(np.abs(log["dq"][-1]) / limits))
    if not np.all(np.isfinite(log["tau"][-1])):
        how = "its torque is not finite"
    elif error > DIVERGENCE_ERROR_M:
        how = f"the probe is {error:.3g} m from its reference (the bound: {DIVERGENCE_ERROR_M:g} m)"
    else:
        how = (
            f"{settings.arm_joints[joint]} moves at {abs(log['dq'][-1][joint]):.4g} rad/s, over "
            f"{DIVERGENCE_VELOCITY_FACTOR:g} times its velocity limit {limits[joint]:g} rad/s"
        )
    return f"diverged at t = {log['t'][-1]:.4g} s: {how}"
