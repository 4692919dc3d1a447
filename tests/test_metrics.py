"""Scenario metrics on synthetic logs, where every value is known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.metrics import summarize, verdict

SPEC = load_scenario("table_press")  # dt = 1 ms; free window [2, 2.5] s, contact [5, 6] s


def _log(samples: int, *, force: float = 8.0, ripple: float = 0.0) -> dict[str, np.ndarray]:
    t = np.arange(samples) * SPEC.dt
    x0 = np.tile([0.5, 0.0, 0.3], (samples, 1))
    x_ee = x0 + np.array([0.003, 0.004, 0.0])  # 5 mm from x_0 everywhere
    normal = np.where(t >= 4.0, force + ripple * np.sin(2 * np.pi * 100 * t), 0.0)
    contact = np.zeros((samples, 3))
    contact[:, 2] = normal
    tau = np.zeros((samples, 7))
    mode = np.zeros(samples, int)
    mode[(t >= 1.0) & (np.arange(samples) % 20 >= 10)] = 1  # 10 ms admittance per 20 ms
    switched = np.zeros(samples, bool)
    switched[1:] = mode[1:] != mode[:-1]
    tau[switched & (mode == 1), 0] = 0.25  # a step at every impedance -> admittance reset
    return {
        "t": t, "x0": x0, "x_ee": x_ee, "f_contact_true": contact, "tau": tau,
        "tau_raw": tau.copy(), "mode": mode, "switched": switched,
        "saturated": np.zeros(samples, bool), "n": np.full(samples, 0.5),
        "f_other": np.zeros(samples), "fault": np.zeros(samples, int),
    }  # fmt: skip


def test_metrics_of_a_known_log():
    summary = summarize(SPEC, _log(8001, ripple=2.0), diverged=False, wall_time=2.0)
    assert summary["free_steady_state_error_m"] == pytest.approx(0.005)
    assert summary["contact_force_mean_N"] == pytest.approx(8.0, abs=1e-9)
    # a 100 Hz ripple of amplitude 2 N: the 50 ms moving average removes it exactly, and
    # its RMS is 2 / sqrt(2) N
    assert summary["contact_force_oscillation_N"] == pytest.approx(np.sqrt(2.0), rel=1e-3)
    assert summary["contact_force_std_N"] == pytest.approx(np.sqrt(2.0), rel=1e-3)
    # the torque steps by 0.25 N m at the reset and back one sample later
    assert summary["max_torque_jump_at_switch_Nm"] == pytest.approx(0.25)
    assert summary["max_torque_step_after_switch_Nm"] == pytest.approx(0.25)
    assert summary["median_torque_jump_at_switch_Nm"] == pytest.approx(0.25)
    assert summary["median_torque_step_after_switch_Nm"] == pytest.approx(0.25)
    # in contact (from 4 s) only the reset and the sample after it step (by 0.25 N m):
    # away from the switches the torque does not change
    assert summary["median_torque_step_in_contact_Nm"] == 0.0
    assert summary["p99_torque_step_in_contact_Nm"] == 0.0
    # on top: 0.01 N m per sample everywhere, 0.5 N m per sample more before the contact,
    # and a 2 N m step into every admittance -> impedance switch; only the first counts
    steps = _log(8001)
    t, tau = steps["t"], steps["tau_raw"]
    tau[:, 1] = 0.01 * np.arange(8001)
    tau[:, 2] = 0.5 * np.minimum(np.arange(8001), round(4.0 / SPEC.dt))
    back = np.zeros(8001)
    back[1:] = (steps["mode"][:-1] == 1) & (steps["mode"][1:] == 0)
    assert back[t >= 4.0].sum() == 201  # one per 20 ms period in the contact, 4 s to 8 s
    tau[:, 3] = 2.0 * np.cumsum(back)
    ordinary = summarize(SPEC, steps, diverged=False, wall_time=2.0)
    assert ordinary["max_torque_jump_back_Nm"] == pytest.approx(2.0)
    assert ordinary["median_torque_step_in_contact_Nm"] == pytest.approx(0.01)
    assert ordinary["p99_torque_step_in_contact_Nm"] == pytest.approx(0.01)
    assert summary["realtime_factor"] == pytest.approx(8.0 / 2.0)
    assert summary["in_contact"] is True and summary["stable"] is False  # 1.4 N > 0.5 N, 10 %
    assert verdict(summary) == "oscillating"
    calm = summarize(SPEC, _log(8001, ripple=0.2), diverged=False, wall_time=2.0)
    assert calm["stable"] is True and verdict(calm) == "stable"


def test_a_run_that_misses_the_table_is_not_stable():
    summary = summarize(SPEC, _log(8001, force=0.0), diverged=False, wall_time=1.0)
    assert summary["in_contact"] is False and summary["stable"] is False
    assert summary["contact_force_oscillation_N"] == pytest.approx(0.0)
    assert verdict(summary) == "no contact"


@pytest.mark.parametrize("samples", [1, 2, 30, 49, 50, 51])
def test_short_logs_of_diverged_runs_are_summarized(samples):
    summary = summarize(SPEC, _log(samples), diverged=True, wall_time=0.01)
    assert summary["diverged"] is True and summary["stable"] is False
    assert verdict(summary) == "diverged"
    assert summary["free_steady_state_error_m"] is None  # the windows were never reached
    assert summary["contact_force_mean_N"] is None
    assert summary["diverged_at_s"] == pytest.approx((samples - 1) * SPEC.dt)


def _ringing_log(amplitude: float, rate: float, *, ramp: float = 0.0) -> dict[str, np.ndarray]:
    """10 N of contact from 4 s with a 5.6 Hz ringing of envelope amplitude * exp(rate (t - 4))
    (the arm's contact mode), plus a slow ramp of ``ramp`` N/s."""
    log = _log(8001, force=10.0)
    t = log["t"]
    ring = amplitude * np.exp(rate * (t - 4.0)) * np.sin(2 * np.pi * 5.6 * (t - 4.0))
    log["f_contact_true"][:, 2] = np.where(t >= 4.0, 10.0 + ring + ramp * (t - 4.0), 0.0)
    return log


@pytest.mark.parametrize(
    ("amplitude", "rate", "expected"),
    [(2.0, 0.0, "oscillating"), (0.5, 0.5, "oscillating"), (20.0, -1.0, "settling"),
     (3.0, -3.0, "stable"), (0.0, 0.0, "stable"), (0.45, 0.0, "stable"),
     # the two: a ringing growing at +0.39/s just under the threshold (it was
     # "stable") and one decaying at -0.48/s above it (it was "oscillating")
     (0.2, 0.39, "oscillating"), (4.0, -0.48, "settling"),
     # a growth of a ringing under a hundredth of the force is not read (a noise floor)
     (0.002, 0.5, "stable")],
)  # fmt: skip
def test_ringing_is_measured_and_judged_by_its_level_and_trend(amplitude, rate, expected):
    """The 5-6 Hz ringing that a 50 ms moving average follows: its peak to peak at the end of
    the contact window and its envelope's trend give the verdict."""
    summary = summarize(SPEC, _ringing_log(amplitude, rate), diverged=False, wall_time=1.0)
    assert verdict(summary) == expected == summary["verdict"]
    assert summary["stable"] is (expected == "stable")
    assert summary["contact_force_chatter"] is False  # a 50 ms average follows 5.6 Hz
    end = SPEC.metrics.contact_window[1] - 0.25  # the end of the envelope's span
    if amplitude > 0.0:
        # the envelope's rate, and the last 0.5 s's peak to peak: between twice the envelope
        # at the two ends of those 0.5 s
        assert summary["contact_decay_rate_per_s"] == pytest.approx(rate, abs=0.01)
        bounds = sorted(2 * amplitude * np.exp(rate * (t - 4.0)) for t in (end - 0.5, end))
        # (less the 0.5 s average's response to 5.6 Hz, 7 %)
        assert 0.9 * bounds[0] < summary["contact_ringing_end_ptp_N"] < 1.02 * bounds[1]
    else:
        assert summary["contact_ringing_end_ptp_N"] == pytest.approx(0.0, abs=1e-9)
        assert summary["contact_ringing_trend"] is None


@pytest.mark.parametrize("frequency", [2.5, 5.6, 13.0, 25.0, 40.0])
@pytest.mark.parametrize("rate", [-2.5, -0.48, -0.1, -0.02, 0.0, 0.39, 1.0])
@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_the_envelope_rate_of_a_known_ring_down(frequency, rate, noise):
    """A sinusoid of known envelope rate on 10 N with a slow drift (and white noise of 1 % of
    its smallest amplitude) over table_press's 1.5 s window: without noise the rate is read
    to 0.01/s with an uncertainty under 0.01/s, whatever its frequency above 2.5 Hz, and
    its trend is its sign beyond the resolution; with the noise the rate is read within the
    resolution, its uncertainty stays under 0.15/s, and a trend is never the opposite
    sign."""
    from unified_ic.scenarios.ringing import RATE_RESOLUTION_PER_S, ringing, ringing_trend

    window = SPEC.metrics.contact_window
    t = np.arange(0.0, window[1] + 1.0, SPEC.dt)
    amplitude = np.exp(-rate * (window[1] - window[0]) if rate < 0.0 else 0.0)
    ring = amplitude * np.exp(rate * (t - window[0])) * np.sin(2 * np.pi * frequency * t + 1.0)
    random = np.random.default_rng(round(frequency * 100) + round(rate * 100))
    force = 10.0 + 2.0 * t + ring + noise * random.standard_normal(len(t))
    measured = ringing(t, force, window, SPEC.dt)
    trend = ringing_trend(measured.rate, measured.rate_error)
    sign = "holds" if abs(rate) <= RATE_RESOLUTION_PER_S else "grows" if rate > 0 else "decays"
    if noise == 0.0:
        assert measured.rate == pytest.approx(rate, abs=0.01) and measured.rate_error < 0.01
        assert trend == sign
    else:
        assert measured.rate == pytest.approx(rate, abs=RATE_RESOLUTION_PER_S)
        assert measured.rate_error < 0.15 and trend in ("holds", sign)


def test_a_stationary_ringing_holds_and_a_period_2_ringing_is_read():
    """A steady 50 Hz ripple (the hybrid's switching) and a steady 25 Hz one hold exactly; a
    25 Hz ringing growing at 0.2/s grows."""
    from unified_ic.scenarios.ringing import ringing, ringing_trend

    window = SPEC.metrics.contact_window
    t = np.arange(0.0, 8.0, SPEC.dt)
    for frequency, rate, expected in ((50.0, 0.0, "holds"), (25.0, 0.0, "holds"),
                                      (25.0, 0.2, "grows")):  # fmt: skip
        ring = np.exp(rate * t) * np.sin(2 * np.pi * frequency * t)
        measured = ringing(t, 10.0 + ring, window, SPEC.dt)
        assert measured.rate == pytest.approx(rate, abs=1e-3)
        assert ringing_trend(measured.rate, measured.rate_error) == expected


def test_the_trend_of_a_scattered_envelope_holds():
    """An envelope that does not follow one exponential (two modes beating) is not read as a
    trend: its rate's uncertainty widens the resolution."""
    from unified_ic.scenarios.ringing import ringing, ringing_trend

    window = SPEC.metrics.contact_window
    t = np.arange(0.0, 8.0, SPEC.dt)
    beating = np.sin(2 * np.pi * 5.6 * t) + 0.9 * np.sin(2 * np.pi * 6.3 * t)
    measured = ringing(t, 10.0 + beating, window, SPEC.dt)
    assert abs(measured.rate) < measured.rate_error
    assert ringing_trend(measured.rate, measured.rate_error) == "holds"


def test_a_slow_change_of_the_contact_force_is_not_ringing():
    """A wipe's force drifts with the path: 3 N/s over the window is a trend, not ringing, to
    the window's end (the average's padding there read 0.19 N of ringing)."""
    summary = summarize(SPEC, _ringing_log(0.0, 0.0, ramp=3.0), diverged=False, wall_time=1.0)
    assert summary["contact_force_ptp_N"] == pytest.approx(3.0 * 1.5, rel=1e-2)
    assert summary["contact_ringing_end_ptp_N"] < 1e-9 and verdict(summary) == "stable"


@pytest.mark.parametrize(("start", "end", "stable"), [(0.5, 4.5, True), (4.5, 6.0, False)])
def test_a_load_on_another_link_in_the_contact_window_is_not_stable(start, end, stable):
    """A gripper resting on the table (2 N on another link) in the contact window [5, 6.5] s
    makes the run's verdict "other contact"; the same load before the window is reported."""
    log = _log(8001)
    t = log["t"]
    log["f_other"] = np.where((t >= start) & (t < end), 2.0, 0.0)
    summary = summarize(SPEC, log, diverged=False, wall_time=1.0, other_contacts=["gripper_finger"])
    assert summary["other_contacts"] == ["gripper_finger"]
    assert summary["max_other_contact_force_N"] == pytest.approx(2.0)
    assert summary["other_contact_in_window"] is not stable
    assert summary["stable"] is stable
    assert verdict(summary) == ("stable" if stable else "other contact")


def test_a_contact_window_that_ends_with_the_run_reads_no_oscillation():
    """A steady 8 N to the run's last sample: the 50 ms trend is padded with the end values,
    so the window's end does not read the force falling to zero as oscillation."""
    log = _log(6001)  # 6 s, and the contact window [5, 6] s reaches the last sample
    summary = summarize(SPEC, log, diverged=False, wall_time=1.0)
    assert summary["contact_force_oscillation_N"] == pytest.approx(0.0, abs=1e-9)
    assert verdict(summary) == "stable"


def test_the_fallback_and_a_safe_stop_are_not_the_law_s_switches():
    """A step of 3 N m into the sensor fallback and one into a safe stop, both right after an
    admittance sample: the switch metrics keep to the scheduled law's own switches."""
    log = _log(8001)
    t, mode, tau = log["t"], log["mode"], log["tau_raw"]
    fallback = (t >= 4.0) & (t < 4.1)
    log["fault"][fallback] = 2
    mode[fallback] = 0  # the fallback runs the impedance law
    first = np.flatnonzero(fallback)[0]
    assert mode[first - 1] == 1  # it starts right after an admittance sample
    tau[first:, 4] += 3.0
    stop = 7.0
    mode[t >= stop] = 0
    tau[t >= stop, 5] += 3.0
    summary = summarize(SPEC, log, diverged=False, wall_time=1.0, safety_stop=("force", stop))
    assert summary["max_torque_step_Nm"] == pytest.approx(3.0)  # the run's steps all count
    assert summary["max_torque_jump_back_Nm"] == pytest.approx(0.0)
    assert summary["max_torque_jump_at_switch_Nm"] == pytest.approx(0.25)


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({}, "stable"),
        ({"force": 0.0}, "no contact"),
        ({"diverged": True}, "diverged"),
        ({"failure": "at t = 1 s: n = nan"}, "failed"),
        ({"safety_stop": ("contact force 9 N > 8 N", 6.0)}, "stopped"),
        ({"ripple": 4.0}, "oscillating"),
    ],
)
def test_the_summary_carries_its_verdict(changes, expected):
    """summary.json and run --json had no verdict although docs/cli.md lists the verdicts
    under --json: the summary carries the verdict the command prints."""
    options = {"diverged": False, **changes}
    log = _log(8001, force=options.pop("force", 8.0), ripple=options.pop("ripple", 0.0))
    summary = summarize(SPEC, log, wall_time=1.0, **options)
    assert summary["verdict"] == expected == verdict(summary)


def test_the_summary_keys_known_before_a_run_hold_the_verdict_and_the_implausible_count():
    from unified_ic.scenarios.runner import summary_keys

    keys = summary_keys(SPEC)
    assert "verdict" in keys and "sensor_implausible_samples" in keys
    assert "contact_ringing_trend" in keys and "contact_decay_rate_error_per_s" in keys
    summary = summarize(SPEC, _log(8001), diverged=False, wall_time=1.0, implausible_samples=4)
    assert summary["sensor_implausible_samples"] == 4
