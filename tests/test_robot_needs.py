"""The check predicts what the scenarios need (unified_ic.scenarios.robot_needs, in
``robots --check``): the two failures of issue 26 flagged before any run, and the runs that
confirm them."""

from __future__ import annotations

from pathlib import Path

import pytest

from unified_ic.models import load_robot
from unified_ic.robots.file_text import robot_file_text
from unified_ic.robots.new_robot import draft_settings, with_home
from unified_ic.robots.urdf import package_share
from unified_ic.scenarios import load_scenario
from unified_ic.scenarios.robot_needs import scenario_needs

ERD = "example-robot-data"
TIAGO_ARM = [f"arm_{i}_joint" for i in range(1, 8)]
#: Tiago's arm without its hand: a tool-down home robots --new found, the probe 10.6 cm out
TIAGO_HOME = [0.28325489138931037, -0.557605108578517, 0.4867804694651619, 2.2401151645700788,
              -1.99439510239, -1.3079410353568017, -1.813608262581622]  # fmt: skip
#: Talos' left arm: a home robots --new found, and one near its singularity (conditioning
#: 0.097 at home, 0.013 at the press; the issue's hand-made home was of this kind)
TALOS_HOME = [1.5763856768713806, -2.2383423667373847, -2.0532653925712077,
              -0.34544804746964114, 0.5832829114976141, 0.5797394323082851]  # fmt: skip
TALOS_NEAR_SINGULAR = [0.5909548692396563, -1.0562656859328117, -1.570074511816616,
                       -0.6506642520687909, -0.978023173135801, 0.5171229467824761]  # fmt: skip
CONSTANT_ROTATION = "controller.impedance.stiffness=[800.0, 800.0, 800.0, 30.0, 30.0, 30.0]"


def _robot_file(folder: Path, name: str, urdf: str, tool: str, offset, joints, home) -> str:
    """A robot file as robots --new writes it, with ``home`` (no search)."""
    path = folder / f"{name}.toml"
    source = package_share(ERD) / ERD / "robots" / urdf
    settings = with_home(draft_settings(source, tool, offset, joints, name, str(path)), home)
    path.write_text(robot_file_text(settings, "test", "home given", "probe given"))
    return str(path)


@pytest.fixture(scope="module")
def tiago(tmp_path_factory) -> str:
    return _robot_file(
        tmp_path_factory.mktemp("tiago"), "tiago_arm",
        "tiago_description/robots/tiago_no_hand.urdf", "arm_7_link", (0.0, 0.0, 0.10645),
        TIAGO_ARM, TIAGO_HOME,
    )  # fmt: skip


@pytest.fixture(scope="module")
def talos(tmp_path_factory):
    folder = tmp_path_factory.mktemp("talos")
    return {
        home_name: _robot_file(
            folder,
            f"talos_{home_name}",
            "talos_data/robots/talos_left_arm.urdf",
            "arm_left_7_link",
            (0.0, 0.0, -0.279056),
            None,
            home,
        )
        for home_name, home in (("found", TALOS_HOME), ("near_singular", TALOS_NEAR_SINGULAR))
    }


def _needs(robot: str, *overrides: str):
    spec = load_scenario("table_press", [f'robot.name="{robot}"', *overrides])
    return scenario_needs(spec, load_robot(robot))


def test_the_too_light_wrist_is_flagged_with_its_fix_and_auto_fixes_it(tiago):
    """Tiago's arm without its hand: 1.3e-5 kg m^2 about the tool axis against K_rot = 30
    N m/rad is a mode of 1.5 rad per sample, beyond the sampled limit 1.04: impedance and the
    hybrid are unstable in free space (their per-sample and per-period spectral radii above
    1). The problem names the inertia it needs and "auto", which lowers K_rot to 3.25 N m/rad
    (a mode of 0.5 rad per sample) and leaves no problem."""
    constant = _needs(tiago, CONSTANT_ROTATION)
    assert constant.task_inertia_min == pytest.approx(1.3e-5, rel=0.05)
    assert constant.fastest_mode > 1.04
    radius = constant.free_space_radius
    assert radius["impedance"] > 1.0 and radius["hybrid"] > 1.0 and radius["admittance"] < 1.0
    (problem,) = constant.problems
    assert problem.startswith("table_press: impedance and hybrid unstable in free space at 1000 Hz")
    assert (
        "the rotational stiffness 30 N m/rad needs a task inertia of at least 2.8e-05 kg m^2"
        in (problem)
    )
    assert "about the tool axis" in problem
    assert 'set controller.impedance.stiffness[3:6] to "auto" (3.25 N m/rad' in problem
    auto = _needs(tiago)
    assert auto.stiffness[3:] == pytest.approx([3.25] * 3, rel=0.01)
    assert auto.fastest_mode == pytest.approx(0.5, rel=1e-6)
    assert max(auto.free_space_radius.values()) < 1.0 and auto.problems == []
    # what stays: the reset map turns the sensor's moment noise (0.1 N m) into jumps of the
    # filter state of 0.1 / (100^2 * 1.3e-5) = 0.77 rad about the tool axis
    assert auto.reset_noise_jump == pytest.approx(0.1 / (1e4 * auto.task_inertia_min), rel=0.02)
    (warning,) = auto.warnings
    assert "reset map (11) turns the wrist sensor's noise into a jump" in warning


def test_the_near_singular_home_is_flagged_and_the_found_one_is_not(talos):
    """Talos' arm near its singularity at the press: the friction lag there is several times
    the press's depth (a problem: the probe will stop short of the table) and the
    conditioning is below 0.05 (a warning); from the home robots --new found, neither (the
    friction lag below the press's depth: the runs touch the table)."""
    near = _needs(talos["near_singular"])
    assert near.conditioning < 0.02 and near.conditioning_at_m[2] == pytest.approx(-0.09, abs=0.01)
    assert near.friction_lag_m > 4 * near.press_depth_m
    assert any("joint friction holds the probe" in p and "will stop" in p for p in near.problems)
    assert any("comes near a singularity" in w for w in near.warnings)
    found = _needs(talos["found"])
    assert found.conditioning > 0.1 and found.friction_lag_m < found.press_depth_m
    assert found.problems == []
    assert not any("comes near a singularity" in w for w in found.warnings)


def test_the_check_of_a_shipped_arm_with_friction_warns_and_passes():
    """The Z1: its joint friction may hold the probe above the press (impedance's run makes
    no contact, docs/robots.md): a warning, not a problem; the Kinova has neither, nor the
    xArm7, whose light wrist's reset noise stays below the warning's 0.2 rad."""
    from unified_ic.scenarios.robot_check import check_robot

    z1 = check_robot(load_robot("z1"), scenarios=["table_press"])
    assert z1.problems == []
    (warning,) = z1.warnings
    assert warning.startswith("table_press: joint friction may hold the probe 17.4 mm")
    assert len(z1.scenario_needs) == 1 and z1.scenario_needs[0]["scenario"] == "table_press"
    kinova = check_robot(load_robot("kinova"), scenarios=["table_press"])
    assert kinova.problems == kinova.warnings == []
    xarm7 = check_robot(load_robot("xarm7"), scenarios=["table_press"])  # its light wrist
    assert xarm7.problems == xarm7.warnings == []
    assert 0.05 < xarm7.scenario_needs[0]["reset_noise_jump"] < 0.2


@pytest.mark.slow
def test_the_runs_fail_as_the_check_says(tiago, talos):
    """What the check flagged, run: Tiago's hybrid with K_rot = 30 diverges in free space
    (before the press; without joint friction and sensor noise, as the analysis has it),
    with "auto" it does not, and with both it presses the table; Talos' impedance and hybrid make
    no contact from the near-singular home, and do from the found one. Tiago's hybrid at
    n = 0.65 rings in contact with the sensor's noise (the warning), not without it."""
    from unified_ic.scenarios import run_scenario

    def run(robot: str, *overrides: str):
        return run_scenario(load_scenario("table_press", [f'robot.name="{robot}"', *overrides]))

    # free space, as the analysis has it: no joint friction (which can mask the mode) and no
    # sensor noise (which the reset turns into jumps on this wrist: the warning)
    linear = ["robot.friction_scale=0", "sensor.noise_power=0", "duration=2.0",
              "metrics.free_window=[0.2, 0.4]", "metrics.contact_window=[1.0, 2.0]"]  # fmt: skip
    diverged = run(tiago, CONSTANT_ROTATION, *linear)
    assert diverged.diverged and diverged.summary["diverged_at_s"] < 2.0
    assert not run(tiago, *linear).diverged
    assert run(tiago).summary["in_contact"]
    for kind in ("impedance", "hybrid"):
        assert not run(talos["near_singular"], f"controller.kind={kind}").summary["in_contact"]
        assert run(talos["found"], f"controller.kind={kind}").summary["in_contact"]
    from unified_ic.scenarios.metrics import verdict

    assert verdict(run(tiago, "controller.n=0.65").summary) == "oscillating"
    assert verdict(run(tiago, "controller.n=0.65", "sensor.noise_power=0").summary) == "stable"
