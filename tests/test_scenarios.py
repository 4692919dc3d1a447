"""Scenario files: parsing, overrides, errors, and the waypoint motion."""

from __future__ import annotations

import numpy as np
import pytest

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.robots.settings import SettingsFileError
from unified_ic.scenarios.library import available_scenarios, load_scenario, scenario_path
from unified_ic.scenarios.motion import Waypoint, WaypointMotion
from unified_ic.scenarios.spec import apply_overrides, parse_scenario, read_scenario_table


def test_the_four_scenarios_are_listed_and_parse():
    listing = available_scenarios()
    assert {"table_press", "soft_pad", "varying_stiffness", "wipe"} <= set(listing)
    assert all(description for description in listing.values())
    for name in listing:
        spec = load_scenario(name)
        assert spec.duration > spec.metrics.contact_window[1] - 1e-9


def test_overrides_are_typed_and_validated():
    spec = load_scenario(
        "table_press",
        ["controller.n=0.65", "controller.kind=impedance", "world.table.stiffness=2e4"],
    )
    assert spec.controller.n == 0.65 and spec.controller.kind == "impedance"
    assert spec.table_stiffness == 2e4
    with pytest.raises(InvalidParameterError, match=r"controller\.n"):
        load_scenario("table_press", ["controller.n=1.5"])
    with pytest.raises(UnknownNameError, match="stiffnes") as info:
        load_scenario("table_press", ["world.table.stiffnes=1e4"])
    assert "stiffness" in str(info.value)  # the allowed keys are listed
    with pytest.raises(InvalidParameterError, match="KEY=VALUE"):
        apply_overrides({}, ["controller.n"])
    with pytest.raises(UnknownNameError, match="pid"):
        load_scenario("table_press", ["controller.kind=pid"])


def test_malformed_and_unknown_files(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("duration = [")
    with pytest.raises(SettingsFileError, match="not valid TOML"):
        load_scenario(str(broken))
    with pytest.raises(UnknownNameError, match="table_press"):
        load_scenario("table_pres")
    wrong = tmp_path / "wrong.toml"
    wrong.write_text('duration = 2.0\ncolour = "red"\n')
    with pytest.raises(UnknownNameError, match="colour"):
        load_scenario(str(wrong))
    missing = tmp_path / "missing.toml"
    missing.write_text("duration = 2.0\n")
    with pytest.raises(InvalidParameterError, match="waypoints"):
        load_scenario(str(missing))


def test_metric_windows_must_fit_the_duration():
    table = apply_overrides(read_scenario_table(_path("table_press")), ["duration=3.0"])
    with pytest.raises(InvalidParameterError, match="metrics"):
        parse_scenario(table, "table_press")


def _path(name):
    from unified_ic.scenarios.library import scenario_path

    return scenario_path(name)


def test_minimum_jerk_motion_between_waypoints():
    motion = WaypointMotion(
        [Waypoint(0.0, (0.0, 0.0, 0.0)), Waypoint(1.0, (0.0, 0.0, -0.1))],
        origin=np.array([0.3, 0.0, 0.4]), rotation=np.eye(3),
    )  # fmt: skip
    position, velocity, acceleration = motion.position(0.5)
    np.testing.assert_allclose(position, [0.3, 0.0, 0.35])
    assert velocity[2] == pytest.approx(-0.1 * 30 * 0.5**2 * 0.5**2)  # peak speed 1.875 d/T
    assert acceleration[2] == pytest.approx(0.0, abs=1e-12)
    for t in (0.0, 1.0, 2.0):
        assert np.allclose(motion.position(t)[1], 0.0) and np.allclose(motion.position(t)[2], 0.0)
    # the velocity is the derivative of the position
    h = 1e-6
    numeric = (motion.position(0.3 + h)[0] - motion.position(0.3 - h)[0]) / (2 * h)
    np.testing.assert_allclose(motion.position(0.3)[1], numeric, atol=1e-8)
    with pytest.raises(InvalidParameterError, match="increasing"):
        WaypointMotion([Waypoint(1.0, (0, 0, 0)), Waypoint(1.0, (0, 0, 0))], np.zeros(3), np.eye(3))


def test_sensor_noise_and_bias_of_forces_and_moments():
    spec = load_scenario("table_press")
    assert spec.sensor_noise_power == (1e-5,) * 6  # the moments default to the force's
    spec = load_scenario(
        "table_press",
        ["sensor.torque_noise_power=1e-9", "sensor.bias=0.2", "sensor.torque_bias=-0.01"],
    )
    assert spec.sensor_noise_power == (1e-5, 1e-5, 1e-5, 1e-9, 1e-9, 1e-9)
    assert spec.sensor_bias == (0.2, 0.2, 0.2, -0.01, -0.01, -0.01)
    with pytest.raises(InvalidParameterError, match=r"sensor\.torque_noise_power"):
        load_scenario("table_press", ["sensor.torque_noise_power=-1"])


def test_timing_keys_are_bounded_and_consistent():
    for override, key in [
        ("world.dt=1e-9", "world.dt"),
        ("world.dt=0.5", "world.dt"),
        ("duration=1e7", "duration"),
        ("sensor.delay=0.0015", "sensor.delay"),
        ("controller.delta=0.0205", "controller.delta"),
    ]:
        with pytest.raises(InvalidParameterError, match=key.replace(".", r"\.")):
            load_scenario("table_press", [override])
    # delta is the switching controllers' only: an impedance run ignores it
    spec = load_scenario("table_press", ["controller.kind=impedance", "controller.delta=0.0205"])
    assert spec.controller.kind == "impedance"


@pytest.mark.parametrize("robot", ["panda", "z1"])
def test_the_table_is_placed_relative_to_the_probe_at_home_or_in_world_coordinates(robot):
    """world.table.frame = "start" (the default): height, centre and patch centres are offsets
    from the probe centre at the robot's home; "world" takes them as they are."""
    from unified_ic.models import load_robot
    from unified_ic.scenarios.build import scenario_table

    model = load_robot(robot)
    x, y, z = model.frame_pose(model.home).translation
    spec = load_scenario("soft_pad", [f'robot.name="{robot}"'])
    assert spec.table_frame == "start"
    table = scenario_table(spec, model)
    assert table.height == pytest.approx(z + spec.table_height, abs=1e-12)
    assert table.center == pytest.approx((x + spec.table_center[0], y + spec.table_center[1]))
    (patch,) = table.patches
    assert patch.center == pytest.approx((x + 0.05, y))  # the pad under the press, 5 cm out
    fixed = load_scenario(
        "table_press",
        [f'robot.name="{robot}"', 'world.table.frame="world"', "world.table.height=0.25"],
    )
    placed = scenario_table(fixed, model)
    assert placed.height == 0.25 and placed.center == fixed.table_center == (0.5, 0.0)
    # a file without a frame is in world coordinates (as files were before frames), its
    # height and centre defaulting to the world's
    table = read_scenario_table(scenario_path("table_press"))
    del table["world"]["table"]["frame"], table["world"]["table"]["height"]
    plain = parse_scenario(table)
    assert (plain.table_frame, plain.table_height, plain.table_center) == ("world", 0.3, (0.5, 0))
    with pytest.raises(UnknownNameError, match=r"world\.table\.frame"):
        load_scenario("soft_pad", ['world.table.frame="probe"'])


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("controller.n=0.5\nrobot.name=1", "on one line, without control characters"),
        ('name="a\\u0000b"', "or control characters, not '.'"),  # TOML's escape: a NUL
    ],
)
def test_a_value_with_a_newline_or_a_name_with_a_nul_is_refused(override, message):
    """TOML would read the first line of a multi-line --set value and drop the rest; a NUL
    in the scenario's name (its output folder) cannot be a file name."""
    with pytest.raises(InvalidParameterError) as info:
        load_scenario("table_press", [override])
    assert message in str(info.value) and "\n" not in str(info.value).strip()


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("sensor.noise_power=1e306", "sensor.noise_power = 1e+306 is not allowed: expected 0 <="),
        ("controller.impedance.stiffness=[1e300, 800, 800, 30, 30, 30]",
         "controller.impedance.stiffness = [1e+300"),
        ("world.table.stiffness=1e12", "|value| <= 1e+09"),
        ("world.table.lateral_friction=50", "world.table.lateral_friction = 50"),
        ("world.table.patches=[{name='p', center=[0.05, 0], size=[0.1, 0.1], stiffness=1e3, "
         "lateral_friction=50}]", "world.table.patches[0].lateral_friction = 50"),
        ("motion.waypoints=[{time=0, position=[0, 0, 0]}, {time=1, position=[0, 0, -100]}]",
         "motion.waypoints[1].position"),
        ("controller.adaptive.time_constant=1e9", "time_constant = 1000000000.0 is not allowed"),
        ("sensor.delay=5", "sensor.delay = 5 is not allowed: expected 0 <= value <= 1"),
    ],
)  # fmt: skip
def test_every_scenario_value_has_a_physical_range(override, message):
    """Not only the sign: a value beyond any physical one (infinite noise, a stiffness whose
    damping overflows) is bad input, named with its key, before any computation."""
    with pytest.raises(InvalidParameterError) as info:
        load_scenario("table_press", [override])
    assert message in str(info.value), str(info.value)


def test_a_scenario_file_with_a_utf8_bom_reads_as_without(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + scenario_path("table_press").read_bytes())
    assert load_scenario(str(path)).waypoints == load_scenario("table_press").waypoints


def _fault(**item):
    fields = ", ".join(f"{key}={value!r}".replace("'", '"') for key, value in item.items())
    return f"sensor.faults=[{{{fields}}}]"


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (_fault(kind="nan", start=100, duration=1),
         "sensor.faults[0] (nan) = [100.0, 101.0] is not allowed: expected a window "
         "[start, start + duration] within the run: 0 <= start < end <= duration = 8 s"),
        (_fault(kind="dropout", start=7.5, duration=1),  # partly beyond the end
         "sensor.faults[0] (dropout) = [7.5, 8.5] is not allowed"),
        (_fault(kind="nan", start=5, duration=0.0004),  # it could miss every sample
         "sensor.faults[0] (nan) = [5.0, 5.0004] is not allowed: expected at least world.dt"),
        ("metrics.free_window=[2.0, 9.0]",
         "metrics.free_window = [2.0, 9.0] is not allowed: expected a window [start, end] "
         "within the run: 0 <= start < end <= duration = 8 s"),
        ("safety.workspace=[[0.1, -0.1, -0.1], [0.2, 0.1, 0.1]]",
         "safety.workspace = [[0.1, -0.1, -0.1], [0.2, 0.1, 0.1]] is not allowed: expected a "
         "box around the probe's start"),
    ],
)  # fmt: skip
def test_a_window_outside_the_run_is_refused_naming_its_key(override, message):
    """A fault after the end of the run was accepted and the summary read "stable, 0 bad
    samples" as if it had been survived; the faults' windows are checked as the metrics'
    are (one check), and so is the safety box around the start (outside it, the run stopped
    at its first sample)."""
    with pytest.raises(InvalidParameterError) as info:
        load_scenario("table_press", [override])
    assert message in str(info.value), str(info.value)


def test_a_fault_window_is_named_by_its_index_and_one_that_ends_with_the_run_is_fine():
    two = ('sensor.faults=[{kind="nan", start=1, duration=1}, '
           '{kind="spike", start=6, duration=3, magnitude=5}]')  # fmt: skip
    with pytest.raises(InvalidParameterError, match=r"sensor\.faults\[1\] \(spike\) = \[6\.0, 9"):
        load_scenario("table_press", [two])
    spec = load_scenario("table_press", [_fault(kind="nan", start=7, duration=1)])
    assert spec.sensor_faults[0].start == 7.0


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ({"kind": "spike", "start": 5, "duration": 0.1},
         "sensor.faults[0].magnitude = '(missing)' is not allowed: expected a force [N] "
         "other than 0 for a spike fault"),
        ({"kind": "bias_step", "start": 5, "duration": 0.1, "magnitude": 0},
         "sensor.faults[0].magnitude = 0 is not allowed"),
        ({"kind": "delay_spike", "start": 5, "duration": 0.1},
         "expected an extra delay [s] other than 0 for a delay_spike fault"),
        ({"kind": "nan", "start": 5, "duration": 0.1, "magnitude": 50},
         "sensor.faults[0].magnitude = 50 is not allowed: expected no magnitude: a nan fault "
         "has none"),
        ({"kind": "dropout", "start": 5, "duration": 0.1, "magnitude": 1},
         "a dropout fault has none"),
    ],
)  # fmt: skip
def test_a_fault_s_magnitude_is_required_where_it_acts_and_refused_where_it_would_be_ignored(
    item, message
):
    """A spike without a magnitude added nothing and a nan fault's magnitude was ignored:
    both silently."""
    with pytest.raises(InvalidParameterError) as info:
        load_scenario("table_press", [_fault(**item)])
    assert message in str(info.value), str(info.value)


def test_the_rate_check_keys_are_typed():
    spec = load_scenario("table_press")
    assert spec.sensor_rate_check is True and spec.sensor_rate_check_stiffness is None
    spec = load_scenario("table_press", ["sensor.rate_check=false",
                                         "sensor.rate_check_stiffness=2e5"])  # fmt: skip
    assert spec.sensor_rate_check is False and spec.sensor_rate_check_stiffness == 2e5
    with pytest.raises(InvalidParameterError, match=r"sensor\.rate_check_stiffness = 0 "):
        load_scenario("table_press", ["sensor.rate_check_stiffness=0"])
    with pytest.raises(InvalidParameterError, match=r"sensor\.rate_check = 'yes'"):
        load_scenario("table_press", ["sensor.rate_check=yes"])


def test_a_patch_off_the_table_or_on_another_is_named_by_its_key_as_the_scenario_gives_it():
    """The table checked its patches in world coordinates: the message named "patch q" at a
    place the scenario never wrote (its offset from the probe's start, moved)."""
    from unified_ic.models import load_robot
    from unified_ic.scenarios.build import scenario_table

    patches = ('world.table.patches=[{name="p", center=[0.1, 0], size=[0.1, 0.1], stiffness=1e3}'
               ', {name="q", center=[0.15, 0], size=[0.1, 0.1], stiffness=1e3}]')  # fmt: skip
    with pytest.raises(InvalidParameterError) as info:
        scenario_table(load_scenario("table_press", [patches]), load_robot("panda"))
    assert str(info.value) == (
        "world.table.patches[1] (q) = (0.15, 0.0) is not allowed: expected no overlap with "
        "patch p (world.table.frame = 'start': offsets from the probe's start)"
    )


def test_two_patches_may_not_share_a_name():
    """The table's errors and the viewer name a patch by its name: two of one name were
    accepted, and an error about the second named the first's index."""
    same = ('world.table.patches=[{name="p", center=[0.0, 0], size=[0.1, 0.1], stiffness=1e3},'
            ' {name="p", center=[0.2, 0], size=[0.1, 0.1], stiffness=1e3}]')  # fmt: skip
    with pytest.raises(InvalidParameterError) as info:
        load_scenario("table_press", [same])
    assert str(info.value) == (
        "world.table.patches[1].name = 'p' is not allowed: expected a name no other patch has"
    )
