"""The torque steps of a run: at the scheduled law's switches (to admittance, and back to
impedance), after them, and in ordinary contact samples, for scale."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.faults import FaultState

__all__ = ["law_switches", "torque_steps"]


def law_switches(
    log: dict[str, np.ndarray], safety_stop: tuple[str, float] | None
) -> tuple[np.ndarray, np.ndarray]:
    """The samples of the scheduled law's own switches (both samples run it: not the sensor
    fallback, not a safe stop): impedance -> admittance (a reset right after an impedance
    sample), and admittance -> impedance with the resets of n = 1 periods (right after an
    admittance sample), where the admittance force hands over to the impedance law's."""
    t, mode, reset = log["t"], log["mode"], log["switched"].astype(bool)
    if len(t) < 2:
        return np.zeros(0, int), np.zeros(0, int)
    law = log["fault"] != FaultState.FALLBACK
    if safety_stop is not None:
        law &= t < safety_stop[1]
    both = law[1:] & law[:-1]
    after_impedance = mode[:-1] == 0
    switches = np.flatnonzero(reset[1:] & after_impedance & both) + 1
    backs = np.flatnonzero((reset[1:] | (mode[1:] == 0)) & ~after_impedance & both) + 1
    return switches, backs


def torque_steps(
    log: dict[str, np.ndarray], contact_force: float, safety_stop: tuple[str, float] | None
) -> dict[str, float | None]:
    """The torque metrics of a run's summary (``max_torque_jump_at_switch_Nm`` ...
    ``p99_torque_step_in_contact_Nm``, :mod:`unified_ic.scenarios.metrics`): the in-contact
    ones over the samples with a true normal force of at least ``contact_force`` [N]."""
    t, normal = log["t"], log["f_contact_true"][:, 2]
    steps = np.abs(np.diff(log["tau"], axis=0)).max(axis=1) if len(t) > 1 else np.zeros(0)
    raw_steps = np.abs(np.diff(log["tau_raw"], axis=0)).max(axis=1) if len(t) > 1 else steps
    switches, backs = law_switches(log, safety_stop)
    after = switches[switches < len(raw_steps)]  # tau(k+1) - tau(k) for a switch at k
    # the ordinary steps: into a sample in contact, away from the switches and the sample
    # after an impedance -> admittance reset
    ordinary = normal[1:] >= contact_force
    ordinary[np.concatenate([switches - 1, after, backs - 1])] = False
    touching = raw_steps[ordinary]

    def largest(values: np.ndarray) -> float | None:
        return float(values.max()) if values.size else None

    def median(values: np.ndarray) -> float | None:
        return float(np.median(values)) if values.size else None

    return {
        "max_torque_jump_at_switch_Nm": largest(raw_steps[switches - 1]),
        "max_torque_step_after_switch_Nm": largest(raw_steps[after]),
        "max_torque_jump_back_Nm": largest(raw_steps[backs - 1]),
        "max_torque_step_Nm": largest(raw_steps),
        "median_torque_jump_at_switch_Nm": median(raw_steps[switches - 1]),
        "median_torque_step_after_switch_Nm": median(raw_steps[after]),
        "median_torque_step_Nm": median(steps),
        "median_torque_step_in_contact_Nm": median(touching),
        "p99_torque_step_in_contact_Nm": float(np.percentile(touching, 99))
        if touching.size
        else None,
    }
