"""Sensor faults: what the sensor model injects, what the monitor makes of it, and the
impedance fallback of the arm controller."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.controllers.faults import FaultState, SensorChecks, SensorMonitor
from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.plants.sensors import SensorFault, WrenchSensor
from unified_ic.scenarios.library import load_scenario
from unified_ic.task import WrenchMeasurement

DT = 1e-3


def _readings(sensor: WrenchSensor, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """The sensor's wrench and stamp for true wrenches f_k = (k, 0, 0, 0, 0, 0)."""
    wrenches, stamps = [], []
    for k in range(samples):
        truth = np.zeros(6)
        truth[0] = k
        m = sensor.measure(truth)
        wrenches.append(m.wrench.copy())
        stamps.append(m.stamp)
    return np.array(wrenches), np.array(stamps)


@pytest.mark.parametrize("kind", ["nan", "dropout", "spike", "bias_step", "delay_spike"])
def test_each_fault_acts_on_its_window_only(kind):
    magnitude = {"spike": 50.0, "bias_step": 2.0, "delay_spike": 0.003}.get(kind, 0.0)
    fault = SensorFault(kind, start=0.010, duration=0.005, magnitude=magnitude)
    sensor = WrenchSensor(DT, 6, delay=0.002, faults=(fault,))
    wrench, stamp = _readings(sensor, 30)
    k = np.arange(30)
    clean = np.maximum(k - 2, 0)  # 2 samples of delay, the first value before
    inside = (k >= 10) & (k < 15)
    np.testing.assert_array_equal(wrench[~inside, 0], clean[~inside])
    np.testing.assert_array_equal(stamp[~inside], k[~inside] - 2)
    if kind == "nan":
        assert np.isnan(wrench[inside]).all()
    elif kind == "dropout":  # the last sample again, stamp included
        assert (wrench[inside, 0] == clean[9]).all() and (stamp[inside] == 7).all()
    elif kind in ("spike", "bias_step"):
        expected = np.full((5, 3), magnitude)
        expected[:, 0] += clean[inside]
        np.testing.assert_array_equal(wrench[inside, :3], expected)
    else:  # 3 samples older, stamps going back
        np.testing.assert_array_equal(wrench[inside, 0], clean[inside] - 3)
        np.testing.assert_array_equal(stamp[inside], k[inside] - 5)


def test_a_fault_kind_and_a_delay_spike_are_checked():
    with pytest.raises(InvalidParameterError, match="fault kind"):
        SensorFault("gremlin", 0.0, 1.0)
    # a spike of nothing adds nothing, a NaN's magnitude would be ignored: both silently
    with pytest.raises(InvalidParameterError, match=r"spike fault magnitude = 0\.0 .* a force"):
        SensorFault("spike", 0.0, 1.0)
    with pytest.raises(InvalidParameterError, match=r"nan fault magnitude = 5\.0 .* it has none"):
        SensorFault("nan", 0.0, 1.0, 5.0)
    with pytest.raises(InvalidParameterError, match="delay_spike magnitude"):
        WrenchSensor(DT, 6, faults=(SensorFault("delay_spike", 0.0, 1.0, 0.0005),))
    with pytest.raises(InvalidParameterError, match=r"sensor\.faults\[0\]\.magnitude = 0\.0005"):
        load_scenario(
            "table_press",
            ['sensor.faults=[{kind="delay_spike", start=1, duration=1, magnitude=0.0005}]'],
        )
    with pytest.raises(UnknownNameError, match=r"sensor\.faults\[0\]\.kind"):
        load_scenario("table_press", ['sensor.faults=[{kind="gremlin", start=1, duration=1}]'])


def test_the_monitor_holds_then_falls_back_then_recovers():
    """5 ms of hold, 50 ms of recovery at 1 kHz: a bad run of 3 samples is held; one of 20
    falls back from its 6th sample and returns at the 50th good sample after it."""
    monitor = SensorMonitor(SensorChecks(hold_time=0.005, recovery_time=0.05), DT)
    good = [WrenchMeasurement(np.full(6, 1.0 + k), stamp=k) for k in range(200)]
    states, used = [], []
    for k in range(200):
        bad = 10 <= k < 13 or 40 <= k < 60
        m = WrenchMeasurement(np.full(6, np.nan), stamp=k) if bad else good[k]
        used.append(monitor.check(k * DT, m).wrench[0])
        states.append(monitor.state)
    states = np.array(states)
    assert (states[10:13] == FaultState.HOLD).all() and states[13] == FaultState.OK
    assert used[12] == good[9].wrench[0]  # the last good sample
    assert (states[40:45] == FaultState.HOLD).all()
    assert (states[45:109] == FaultState.FALLBACK).all() and states[109] == FaultState.OK
    assert np.isfinite(used).all()
    assert monitor.bad_samples == 23 and monitor.first_bad == pytest.approx(0.010)
    # stale (a stamp that does not advance) and out of range are bad too
    monitor.reset()
    assert monitor.good(good[5]) and not monitor.good(WrenchMeasurement(np.full(6, 2e4)))
    monitor.check(0.0, good[5])
    assert not monitor.good(good[5]) and not monitor.good(good[4]) and monitor.good(good[6])


@pytest.mark.parametrize(
    ("fault", "fallback"),
    [('{kind="nan", start=5.0, duration=0.002}', 0.0),
     ('{kind="nan", start=5.0, duration=0.3}', 0.3 - 0.005 + 0.05),
     ('{kind="dropout", start=5.0, duration=0.3}', 0.3 - 0.005 + 0.05)],
)  # fmt: skip
def test_admittance_in_contact_survives_a_sensor_fault_by_its_impedance_fallback(fault, fallback):
    """Admittance pressing a 3e3 N/m table (stable there): a 2 ms NaN is held over, a 0.3 s
    one (or a dropout) runs the impedance fallback for its length less the hold plus the
    recovery; the torque stays finite, the press stays stable and in contact."""
    from unified_ic.scenarios.runner import run_scenario

    spec = load_scenario(
        "table_press",
        ["controller.kind=admittance", "world.table.stiffness=3000", f"sensor.faults=[{fault}]"],
    )
    result = run_scenario(spec)
    summary = result.summary
    assert np.isfinite(result.log["tau"]).all()
    assert summary["stable"] and not summary["diverged"]
    assert summary["sensor_fallback_time_s"] == pytest.approx(fallback, abs=2 * DT)
    duration = float(fault.split("duration=")[1].rstrip("}"))
    assert summary["sensor_bad_samples"] == pytest.approx(duration / DT, abs=1)
    assert summary["first_sensor_fault_s"] == pytest.approx(5.0)
    fell_back = result.log["fault"] == FaultState.FALLBACK
    assert (result.log["mode"][fell_back] == 0).all()  # impedance while it falls back


@pytest.mark.slow
def test_an_adaptive_run_with_a_nan_sensor_finishes_and_keeps_its_log(tmp_path, capsys):
    """Before the monitor, one NaN sample made the adaptive run's n NaN and the command exit
    2 as if the input were bad, its log discarded."""
    import json

    from unified_ic.cli import main

    out = tmp_path / "run"
    fault = 'sensor.faults=[{kind="nan", start=5, duration=0.5}]'
    assert main(["run", "table_press", "--controller", "adaptive", "--set", fault, "--json",
                 "--quiet", "--out", str(out)]) == 0  # fmt: skip
    summary = json.loads(capsys.readouterr().out)
    assert summary["stable"] and summary["sensor_fallback_time_s"] > 0.5
    log = np.load(out / "log.npz")
    assert np.isfinite(log["tau"]).all() and np.isfinite(log["n"]).all()
    assert set(np.unique(log["fault"])) == {0, 1, 2}


def test_a_run_that_fails_inside_is_reported_as_such_with_its_log_kept(
    tmp_path, capsys, monkeypatch, quick_press
):
    """An error inside the loop (a law given a state it cannot handle) is not the user's bad
    input: the run stops there, its log and summary are written, the verdict is "failed",
    and the command says so in one line with exit status 1."""
    import json

    from unified_ic.cli import main
    from unified_ic.controllers.arm import ArmController
    from unified_ic.exceptions import InvalidParameterError

    original = ArmController.sample

    def failing(self, t, *args):
        if t >= 1.0:
            raise InvalidParameterError("n", float("nan"), "0 <= n <= 1")
        return original(self, t, *args)

    monkeypatch.setattr(ArmController, "sample", failing)
    out = tmp_path / "run"
    assert main(["run", quick_press, "--json", "--quiet", "--out", str(out)]) == 1
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["failure"].startswith("at t = 1 s: n = nan is not allowed")
    assert summary["diverged"] is False and summary["stable"] is False
    (line,) = captured.err.splitlines()
    assert "the run failed inside at t = 1 s" in line and str(out) in line
    log = np.load(out / "log.npz")
    assert len(log["t"]) == 1000 and (out / "summary.json").is_file()
    from unified_ic.scenarios.metrics import verdict

    assert verdict(summary) == "failed"


def test_a_dropout_from_the_start_of_a_delayed_sensor_is_caught():
    """A delayed sensor's first stamps are negative (its data from before the start): they
    are stamps all the same, so a dropout at t = 0 is stale from its second sample on."""
    sensor = WrenchSensor(DT, 6, delay=0.003, faults=(SensorFault("dropout", 0.0, 0.02),))
    monitor = SensorMonitor(SensorChecks(), DT)
    states = []
    for k in range(40):
        monitor.check(k * DT, sensor.measure(np.full(6, float(k))))
        states.append(monitor.state)
    assert states[0] == FaultState.OK and states[1] == FaultState.HOLD
    assert FaultState.FALLBACK in states and monitor.bad_samples == 19


def test_a_second_sweep_into_the_same_folder_is_refused(tmp_path, capsys, quick_press):
    from unified_ic.cli import main
    from unified_ic.outputs import exclusive_output

    out = tmp_path / "sweep"
    with exclusive_output(out):  # another sweep writing it now
        status = main(["sweep", quick_press, "--grid", "controller.n=0.5", "--jobs", "1",
                       "--out", str(out), "--quiet"])  # fmt: skip
    assert status == 2 and not out.exists()
    assert "another command is writing this output now" in capsys.readouterr().err


def _contact_monitor(**checks) -> SensorMonitor:
    """The monitor of table_press's sensor on its 5e4 N/m table (0.1 N of noise)."""
    return SensorMonitor(SensorChecks(contact_stiffness=5e4, noise_std=0.1, **checks), DT)


def _steady(samples: int, force: float = 10.0, seed: int = 3) -> np.ndarray:
    """A steady normal force with the scenarios' 0.1 N noise on each force axis."""
    wrench = np.zeros((samples, 6))
    wrench[:, 2] = force
    wrench[:, :3] += 0.1 * np.random.default_rng(seed).standard_normal((samples, 3))
    return wrench


@pytest.mark.parametrize("stamped", [True, False])
def test_a_spike_inside_the_range_is_held_for_its_whole_length(stamped):
    """200 N for 10 ms on a 10 N contact at rest: inside the sensor's 1e4 N range, finite and
    fresh, but no contact grows its force so fast without moving: every sample of the spike
    is held (the fallback from the 6th), counted as implausible, and the sensor is good
    again once it ends (with stamps or without); without the check the spike passes."""
    wrench = _steady(200)
    wrench[100:110, :3] += 200.0
    for checked, expected in ((_contact_monitor(), 10), (SensorMonitor(SensorChecks(), DT), 0)):
        used, states = [], []
        for k in range(200):
            sample = WrenchMeasurement(wrench[k], stamp=k if stamped else None)
            used.append(checked.check(k * DT, sample, 0.0))
            states.append(checked.state)
        assert checked.bad_samples == checked.implausible_samples == expected
        if expected:
            assert max(abs(m.wrench[2] - 10.0) for m in used) < 1.0  # never the spike
            assert states[104] == FaultState.HOLD and states[105] == FaultState.FALLBACK
            assert checked.first_bad == pytest.approx(0.1)
            assert 0.0 < checked.largest_change < 1.0


@pytest.mark.parametrize("speed", [0.05, 0.5])
def test_an_impact_is_a_genuine_fast_change(speed):
    """The probe strikes the 5e4 N/m table at ``speed`` [m/s], presses to 50 N, rests and
    withdraws at the same speed: the force steps by c v at once and grows by k v a sample
    (the contact the world makes, 2 ms late), then falls as fast. None of it is
    implausible; the same impact told that the probe does not move is."""
    from unified_ic.plants.table import default_damping

    ramp = round(50.0 / (5e4 * speed * DT))  # samples to 50 N
    rate = np.concatenate([np.zeros(50), np.full(ramp, speed), np.zeros(100),
                           np.full(ramp, -speed), np.zeros(50)])  # fmt: skip
    depth = np.cumsum(rate) * DT
    force = np.maximum(5e4 * depth + default_damping(5e4) * rate, 0.0)
    assert force.max() > 50.0 - 1e-9 and force[-1] == 0.0
    wrench = _steady(len(force), 0.0)
    wrench[2:, 2] += force[:-2]  # the sensor's 2 ms delay
    for told, expected_bad in ((np.abs(rate), False), (np.zeros_like(rate), True)):
        monitor = _contact_monitor()
        for k in range(len(force)):
            monitor.check(k * DT, WrenchMeasurement(wrench[k], stamp=k - 2), float(told[k]))
        assert (monitor.implausible_samples > 0) == expected_bad
        if not expected_bad:
            assert monitor.largest_change < 0.6  # twice the contact's own stiffness, damping


def test_a_step_that_stays_is_held_until_the_probe_has_moved_enough_to_make_it():
    """A 200 N step on the three forces (346 N) of a 10 N contact that stays: held (the
    fallback on, which needs no sensor) as long as the probe rests; moving at 1 cm/s, it is
    taken once the probe has gone far enough for a contact twice as stiff as the 5e4 N/m
    table: (346 - 1.1 - 20 - 2 c v) N / (2 k v) = 0.32 s."""
    wrench = _steady(1000)
    wrench[100:, :3] += 200.0
    for speed, held in ((0.0, 900), (0.01, 324)):
        monitor = _contact_monitor()
        for k in range(1000):
            monitor.check(k * DT, WrenchMeasurement(wrench[k], stamp=k), speed)
        assert monitor.implausible_samples == pytest.approx(held, abs=2)
        assert monitor.state == (FaultState.FALLBACK if speed == 0.0 else FaultState.OK)


def test_a_200_N_spike_on_the_pressing_arm_is_held_counted_and_survived():
    """table_press (noise on): the spike is caught for its 10 samples and nothing else of
    the run is flagged (not the impact at first contact, 3.5 s); the controller holds 5
    samples, then runs the impedance fallback for the rest and its 50 ms recovery."""
    from unified_ic.scenarios.runner import run_scenario

    spike = '{kind="spike", start=5.0, duration=0.01, magnitude=200}'
    result = run_scenario(load_scenario("table_press", [f"sensor.faults=[{spike}]"]))
    summary = result.summary
    assert summary["sensor_implausible_samples"] == summary["sensor_bad_samples"] == 10
    assert summary["first_sensor_fault_s"] == pytest.approx(5.0)
    assert summary["sensor_held_samples"] == 5
    assert summary["sensor_fallback_time_s"] == pytest.approx(0.005 + 0.049, abs=1e-9)
    assert summary["verdict"] == "stable"
    held = result.log["fault"] > 0
    assert np.abs(result.log["wrench_measured"][held, 2]).max() > 200.0  # the spike, held


def _flagged(scenario: str, overrides: list[str]) -> tuple[dict, float]:
    """The summary of ``scenario`` and the largest force change of a good sample as a
    fraction of what the force-change check allowed."""
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.runner import run_scenario

    spec = load_scenario(scenario, overrides)
    setup = build_scenario(spec)
    try:
        summary = run_scenario(spec, setup=setup).summary
    finally:
        setup.world.close()
    assert setup.controller.monitor is not None
    return summary, setup.controller.monitor.largest_change


@pytest.mark.slow
@pytest.mark.parametrize(
    ("scenario", "overrides"),
    [("table_press", []), ("soft_pad", []), ("wipe", []), ("varying_stiffness", []),
     ("table_press", ["sensor.noise_power=0"]),
     *[("table_press", [f'robot.name="{r}"']) for r in ("ur5", "kinova", "xarm7", "z1")]],
)  # fmt: skip
def test_no_false_alarm_of_the_force_change_check_on_shipped_runs(scenario, overrides):
    """Every shipped scenario with its noise on, table_press without noise (its impact the
    largest change) and on every shipped robot: no sample flagged, and every genuine change
    below half of what the check allows (docs/arm.md states the margins)."""
    summary, largest = _flagged(scenario, overrides)
    assert summary["sensor_implausible_samples"] == summary["sensor_bad_samples"] == 0
    assert summary["verdict"] == "stable"
    assert 0.2 < largest < 0.5


def test_the_force_change_check_s_settings_are_checked():
    for field, value in (("contact_stiffness", 0.0), ("contact_damping", -1.0),
                         ("noise_std", -0.1)):  # fmt: skip
        with pytest.raises(InvalidParameterError, match=field):
            SensorChecks(**{field: value})


def test_an_untared_payload_reads_its_weight_from_the_first_sample(quick_press):
    """The sensor read 0 before the world's first step and the payload's weight after it:
    a 20 N jump in free space at 3 ms that no contact explains (5 samples flagged). Before
    the first step it now reads the arm at rest, as after a step at rest."""
    summary, _ = _flagged(quick_press, ["robot.payload_mass=2"])
    assert summary["sensor_implausible_samples"] == summary["sensor_bad_samples"] == 0
    from unified_ic.scenarios.runner import run_scenario

    log = run_scenario(load_scenario(quick_press, ["robot.payload_mass=2"])).log
    held = log["wrench_measured"][:3, 2]  # the state at rest, 2 ms of delay
    assert np.abs(held - (-2.0 * 9.81)).max() < 0.5  # 0.1 N of noise
    assert log["wrench_measured"][3, 2] > -16.0  # released, the arm sags: m (g - a)
