"""Summary metrics of a scenario run: the keys of its ``summary.json`` (:func:`summarize`).

- ``free_steady_state_error_m``: mean distance of the probe centre from x_0 over the
  free-motion window;
- ``contact_force_mean_N`` / ``contact_force_std_N``: of the true normal contact force over
  the contact window;
- ``contact_force_oscillation_N``: RMS of the true normal force minus its 50 ms moving
  average over the contact window: oscillation, not slow changes (as when wiping);
- ``contact_force_ptp_N``: peak to peak of the true normal force over the contact window;
  ``contact_ringing_ptp_N`` that of its oscillatory part (the force minus its 0.5 s
  moving average: ringing, not slow changes), ``contact_ringing_end_ptp_N`` the same over
  the last 0.5 s of the span where that average is the window's own (the window less a
  quarter second at each end), ``contact_decay_rate_per_s`` the rate of the ringing's
  envelope, negative when it dies out, and ``contact_decay_rate_error_per_s`` its
  uncertainty (the half-width of its 99 % confidence interval, see
  :mod:`~unified_ic.scenarios.ringing`); ``contact_ringing_trend`` reads the
  rate: ``"decays"``, ``"holds"`` or ``"grows"`` (:func:`~unified_ic.scenarios.ringing.
  ringing_trend`), ``None`` when the ringing at the end is under
  :data:`TREND_LEVEL_FRACTION` of the threshold below (too small to read a trend from:
  the envelope of a noise floor wanders) or the window too short for a rate;
- ``impedance_error_rms_N``: RMS over the contact window of
  :math:`F_z - K_{d,z} (z - z_0)`, the residual of the target impedance (2) at rest along
  the contact normal: 0 for an ideal impedance, friction and oscillation make it grow;
- ``max_contact_force_N``: largest true normal contact force of the run;
- ``max_torque_jump_at_switch_Nm``: largest ``max_i |tau_i(k) - tau_i(k-1)|`` of the
  controller's torque before saturation at the impedance -> admittance switches (the
  samples where the reset map acts after an impedance sample);
  ``max_torque_jump_back_Nm`` the same at the admittance -> impedance switches and at the
  resets of n = 1 periods (after an admittance sample), where the admittance force hands
  over to the impedance law: the paper's :math:`S_{ia}` does not make those continuous
  (``controller.handover_time`` does); these count the scheduled law's own switches
  (both samples run it: not the sensor fallback, not a safe stop);
  ``max_torque_step_Nm`` is the largest step of the run, wherever it is (an impact, a
  handover, a reset, the fallback, a stop);
  ``max_torque_step_after_switch_Nm`` is the largest step one sample later
  (``tau(k+1) - tau(k)`` at the impedance -> admittance switches): the reset makes the
  torque continuous at the switch by construction, this shows how far its rate is;
  ``median_torque_jump_at_switch_Nm`` and ``median_torque_step_after_switch_Nm`` are
  the medians of those two; ``median_torque_step_Nm`` is the median step of the applied
  torque over the run, and ``median_torque_step_in_contact_Nm`` /
  ``p99_torque_step_in_contact_Nm`` the median and 99th percentile of the step before
  saturation over the samples in contact (normal force of at least
  ``CONTACT_FORCE_MIN_N``) away from any switch: the ordinary sample-to-sample change,
  for scale;
- ``in_contact``: the mean normal contact force over the contact window is at least
  ``CONTACT_FORCE_MIN_N``;
- ``stable``: the run did not diverge, is in contact, its contact force neither chatters
  (``contact_force_oscillation_N``) nor still rings at the end of the contact window
  (``contact_ringing_end_ptp_N``), each at most ``OSCILLATION_FRACTION`` of the mean force,
  or 0.5 N (the threshold; ``contact_force_chatter`` says whether the first failed), and
  its ringing does not grow (``contact_ringing_trend``); not stable, it is ``settling`` or
  ``oscillating`` (see :func:`verdict`);
- ``other_contacts``: the robot links other than the probe that touched the table at the
  samples where those links together pressed on it with at least ``CONTACT_FORCE_MIN_N``
  (``other_contacts`` of the runner); ``max_other_contact_force_N`` the largest total
  normal force on them, and
  ``other_contact_in_window`` whether they carried at least ``CONTACT_FORCE_MIN_N`` in
  the contact window: such a run is not ``stable`` (its verdict is ``other contact``);
- ``sensor_bad_samples``: the wrench samples the monitor found bad (not finite, not
  fresh, out of range, or a force change the contact cannot make), in the fallback too;
  ``sensor_implausible_samples`` those of them bad for their change alone (see
  :class:`~unified_ic.controllers.faults.SensorChecks`); ``sensor_held_samples`` those
  replaced by the last good one before the fallback; ``sensor_fallback_time_s`` the time run
  by the impedance fallback (a sensor bad for longer than ``controller.fallback.
  hold_time``, until good for ``recovery_time``); ``first_sensor_fault_s`` when the
  first of either happened (see :mod:`unified_ic.controllers.faults`);
- ``failure``: why the run stopped on an error inside it (a controller given a state it
  cannot handle), else ``None``; such a run is not ``stable`` and its log is kept;
- ``stopped_by``: the safety limit that stopped the run (one line), ``stopped_at_s``
  when; the run then held a safe stop for ``safety.stop_duration`` and ended: its
  verdict is ``stopped``, not ``stable``;
- ``protocol``: how the contact was measured, ``metrics.protocol`` (``"plain"`` or
  ``"held"``, :mod:`~unified_ic.scenarios.protocol`);
- ``realtime_factor``: simulated time / wall-clock time of the loop;
- ``verdict``: the run's :func:`verdict` (what ``unified-ic run`` prints).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from unified_ic.controllers.faults import FaultState
from unified_ic.scenarios.kinds import controller_kind
from unified_ic.scenarios.ringing import moving_average, ringing, ringing_trend, within
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.scenarios.torque_metrics import torque_steps

__all__ = [
    "CONTACT_FORCE_MIN_N",
    "OSCILLATION_FRACTION",
    "TREND_LEVEL_FRACTION",
    "VERDICTS",
    "ringing",
    "summarize",
    "verdict",
]

#: A contact phase oscillates when the true contact force's oscillation (its RMS deviation
#: from its own 50 ms moving average) over the contact window exceeds this fraction of the
#: mean force, and 0.5 N.
OSCILLATION_FRACTION = 0.1
_TREND_WINDOW = 0.05
#: The ringing's trend is read when its peak to peak at the end is at least this fraction of
#: the threshold (1 % of the mean force, or 0.05 N): below, it is a noise floor, whose
#: envelope wanders (on 1.5 s of a stationary random ringing, 1 to 3 % of windows read a
#: trend beyond the rate's uncertainty: benchmarks/measure_ringing.py).
TREND_LEVEL_FRACTION = 0.1
#: A run is in contact when its mean normal contact force over the contact window is at least
#: this [N]; a run that misses the table is not called stable.
CONTACT_FORCE_MIN_N = 1.0


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


#: Every verdict :func:`verdict` gives.
VERDICTS = (
    "failed", "diverged", "stopped", "other contact", "no contact", "stable", "settling",
    "oscillating",
)  # fmt: skip


def verdict(summary: dict[str, object]) -> str:
    """``"failed"`` (the run stopped on an error inside it, see ``failure``), ``"diverged"``,
    ``"stopped"`` (a safety limit tripped, see ``stopped_by``),
    ``"other contact"`` (a robot link other than the probe carries load
    in the contact window), ``"no contact"``, ``"stable"`` (below the threshold and not
    growing), ``"settling"`` (chattering or ringing above the threshold, but its envelope
    decays: ``contact_ringing_trend`` is ``"decays"``) or ``"oscillating"`` (above the
    threshold and holding or growing, or below it and growing) for a summary."""
    if summary.get("failure"):
        return "failed"
    if summary["diverged"]:  # also while a safe stop held the arm
        return "diverged"
    if summary.get("stopped_by"):
        return "stopped"
    if summary.get("other_contact_in_window", False):
        return "other contact"
    if summary["stable"]:
        return "stable"
    if not summary["in_contact"]:
        return "no contact"
    return "settling" if summary.get("contact_ringing_trend") == "decays" else "oscillating"


def summarize(
    spec: ScenarioSpec,
    log: dict[str, np.ndarray],
    *,
    diverged: bool,
    wall_time: float,
    other_contacts: Sequence[str] = (),
    failure: str | None = None,
    safety_stop: tuple[str, float] | None = None,
    bad_samples: int = 0,
    implausible_samples: int = 0,
) -> dict[str, object]:
    """The run's metrics (the keys of the module's docstring); non-finite values (empty
    windows) become ``None``."""
    t = log["t"]
    free = within(t, spec.metrics.free_window)
    error = np.linalg.norm(log["x_ee"] - log["x0"], axis=1)
    free_error = float(error[free].mean()) if free.any() else math.nan
    contact = _contact_metrics(spec, log)
    complete = bool(free.any() and contact["in_contact"]) and not diverged
    simulated = float(t[-1]) if len(t) else 0.0
    kind = controller_kind(spec.controller.kind)
    other = log["f_other"]
    summary: dict[str, object] = {
        "scenario": spec.name,
        "protocol": spec.metrics.protocol,
        "controller": spec.controller.kind,
        "n": spec.controller.n if kind.fixed_duty_cycle else None,
        "delta_s": spec.controller.delta if kind.switches else None,
        "stable": bool(
            complete
            and not contact.pop("oscillating")
            and not contact["other_contact_in_window"]
            and not failure
            and safety_stop is None
        ),
        "in_contact": contact.pop("in_contact"),
        "diverged": bool(diverged),
        "diverged_at_s": simulated if diverged else None,
        "failure": failure,
        "stopped_by": None if safety_stop is None else safety_stop[0],
        "stopped_at_s": None if safety_stop is None else safety_stop[1],
        "free_steady_state_error_m": _finite(free_error),
        **{key: value for key, value in contact.items() if key != "other_contact_in_window"},
        "max_contact_force_N": float(log["f_contact_true"][:, 2].max()) if len(t) else None,
        **torque_steps(log, CONTACT_FORCE_MIN_N, safety_stop),
        "saturated_fraction": float(np.mean(log["saturated"])) if len(t) else None,
        "mean_duty_cycle": float(np.nanmean(log["n"])) if len(t) else None,
        **_sensor_counts(log, spec.dt, bad_samples, implausible_samples),
        "other_contacts": list(other_contacts),
        "max_other_contact_force_N": float(other.max()) if len(t) else None,
        "other_contact_in_window": contact["other_contact_in_window"],
        "simulated_time_s": simulated,
        "wall_time_s": wall_time,
        "realtime_factor": simulated / wall_time if wall_time > 0 else None,
    }
    summary["verdict"] = verdict(summary)
    return summary


def _contact_metrics(spec: ScenarioSpec, log: dict[str, np.ndarray]) -> dict[str, object]:
    """The contact window's metrics (with ``oscillating`` and ``in_contact`` for the
    verdict)."""
    t = log["t"]
    contact = within(t, spec.metrics.contact_window)
    normal = log["f_contact_true"][:, 2]
    force_mean = float(normal[contact].mean()) if contact.any() else math.nan
    force_std = float(normal[contact].std()) if contact.any() else math.nan
    # the ends padded with the end values, as the ringing's trend: zeros past a run's last
    # sample would read as oscillation in a window that ends with the run
    smooth = moving_average(normal, round(_TREND_WINDOW / spec.dt))
    oscillation = (
        float(np.sqrt(np.mean((normal - smooth)[contact] ** 2))) if contact.any() else math.nan
    )
    stiffness_z = spec.controller.impedance_stiffness[2]
    residual = normal - stiffness_z * (log["x_ee"][:, 2] - log["x0"][:, 2])
    impedance_error = float(np.sqrt(np.mean(residual[contact] ** 2))) if contact.any() else math.nan
    ring = ringing(t, normal, spec.metrics.contact_window, spec.dt)
    limit = max(0.5, OSCILLATION_FRACTION * abs(force_mean))
    chatter = not math.isfinite(oscillation) or oscillation > limit
    above = chatter or not math.isfinite(ring.end_ptp) or ring.end_ptp > limit
    readable = math.isfinite(ring.end_ptp) and ring.end_ptp >= TREND_LEVEL_FRACTION * limit
    trend = ringing_trend(ring.rate, ring.rate_error) if readable else None
    other = log["f_other"]
    return {
        "in_contact": bool(math.isfinite(force_mean) and force_mean >= CONTACT_FORCE_MIN_N),
        "oscillating": above or trend == "grows",
        "contact_force_mean_N": _finite(force_mean),
        "contact_force_std_N": _finite(force_std),
        "contact_force_oscillation_N": _finite(oscillation),
        "contact_force_ptp_N": _finite(
            float(np.ptp(normal[contact])) if contact.any() else math.nan
        ),
        "contact_ringing_ptp_N": _finite(ring.ptp),
        "contact_ringing_end_ptp_N": _finite(ring.end_ptp),
        "contact_decay_rate_per_s": _finite(ring.rate),
        "contact_decay_rate_error_per_s": _finite(ring.rate_error),
        "contact_ringing_trend": trend,
        "contact_force_chatter": bool(chatter),
        "impedance_error_rms_N": _finite(impedance_error),
        "other_contact_in_window": bool(
            contact.any() and other[contact].max() >= CONTACT_FORCE_MIN_N
        ),
    }


def _sensor_counts(
    log: dict[str, np.ndarray], dt: float, bad_samples: int, implausible_samples: int
) -> dict[str, object]:
    """The sensor metrics of :func:`summarize` (``sensor_bad_samples`` ...)."""
    t, fault = log["t"], log["fault"]
    return {
        "sensor_bad_samples": int(bad_samples),
        "sensor_implausible_samples": int(implausible_samples),
        "sensor_held_samples": int(np.count_nonzero(fault == FaultState.HOLD)),
        "sensor_fallback_time_s": float(np.count_nonzero(fault == FaultState.FALLBACK) * dt),
        "first_sensor_fault_s": float(t[np.argmax(fault > FaultState.OK)])
        if np.any(fault > FaultState.OK)
        else None,
    }
