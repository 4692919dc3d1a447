"""``unified-ic robots --new URDF --tool LINK``: a robot file for an arm the project does not
ship, in one command, and its bad input (one line, status 2, nothing written)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from unified_ic.cli import main
from unified_ic.models import load_robot
from unified_ic.robots import robot_settings
from unified_ic.robots.new_robot import urdf_joints
from unified_ic.robots.urdf import package_share

ROOT = Path(__file__).resolve().parents[1]
SIX = ROOT / "benchmarks" / "arms" / "six_joint_arm.urdf"
ERD = "example-robot-data"


def _erd(file: str) -> Path:
    return package_share(ERD) / ERD / "robots" / file


UR3 = "ur_description/urdf/ur3_robot.urdf"
TIAGO = "tiago_description/robots/tiago_no_hand.urdf"


def _error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("unified-ic robots: error: "), err
    return err


def test_robots_new_makes_a_ur3_file_that_checks_and_presses_the_table(
    tmp_path, quick_press, capsys
):
    """The UR3 (example-robot-data, not shipped): the file names the URDF by its
    distribution, takes the URDF's effort and velocity limits, says which values are assumed,
    has the tool pointing down at home, passes the check, and presses the table (a 3 s
    table_press)."""
    from unified_ic.scenarios import load_scenario, run_scenario

    out = tmp_path / "ur3.toml"
    assert main(["robots", "--new", str(_erd(UR3)), "--tool", "tool0", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith(f"wrote {out}") and printed.rstrip().endswith("ok")
    settings = robot_settings(str(out))
    joints, _ = urdf_joints(_erd(UR3))
    assert settings.urdf_package == ERD and settings.urdf_file == f"robots/{UR3}"
    assert settings.torque_limit == tuple(joints[name].effort for name in settings.arm_joints)
    assert settings.velocity_limit == tuple(joints[name].velocity for name in settings.arm_joints)
    text = out.read_text()
    assert "Assumed (a URDF gives no torque-rate limit)" in text
    assert "Coulomb: assumed (the URDF gives none)" in text and "Viscous: assumed" in text
    robot = load_robot(str(out))
    hang = robot.frame_pose(robot.home, "tool0").translation
    hang = hang - robot.frame_pose(robot.home).translation
    assert math.degrees(math.atan2(math.hypot(hang[0], hang[1]), hang[2])) < 1e-5
    result = run_scenario(load_scenario(quick_press, [f'robot.name="{out}"']))
    assert not result.diverged and result.summary["in_contact"]


@pytest.mark.slow
def test_the_new_ur3_runs_the_whole_table_press(tmp_path, capsys):
    from unified_ic.scenarios import load_scenario, run_scenario
    from unified_ic.scenarios.metrics import verdict

    out = tmp_path / "ur3.toml"
    assert main(["robots", "--new", str(_erd(UR3)), "--tool", "tool0", "--out", str(out)]) == 0
    summary = run_scenario(load_scenario("table_press", [f'robot.name="{out}"'])).summary
    assert verdict(summary) == "stable" and summary["in_contact"]


def test_a_from_scratch_urdf_gets_its_probe_beyond_its_flange(tmp_path):
    """No --offset: the probe goes out along the last joint's axis (the flange carries
    nothing), its lowest point 5 cm beyond the flange's collision shapes (none: its origin):
    0.05 - 0.015 m; toward the farthest link a tool carries (Talos' gripper, along -z)."""
    import pinocchio as pin

    from unified_ic.robots.new_robot import draft_settings
    from unified_ic.robots.tool_offset import default_offset
    from unified_ic.robots.urdf import derived_urdf

    for urdf, tool, expected in (
        (SIX, "flange", (0.0, 0.0, 0.035)),
        (_erd("talos_data/robots/talos_left_arm.urdf"), "arm_left_7_link", None),
    ):
        settings = draft_settings(urdf, tool, (0.0, 0.0, 0.0), None, "arm", str(tmp_path / "a"))
        path = derived_urdf(settings)
        model = pin.buildModelFromUrdf(str(path))
        offset, note = default_offset(model, path, tool, 0.015, settings.tool.name)
        if expected is not None:
            assert offset == pytest.approx(expected) and "axis of wrist_3_joint" in note
            assert settings.urdf_package == "" and Path(settings.urdf_file) == SIX
            assert settings.arm_joints[0] == "shoulder_pan_joint" and len(settings.arm_joints) == 6
        else:  # beyond the fingertips 0.214 m out along -z (their meshes reach further)
            assert offset[0] == offset[1] == 0.0 and offset[2] < -0.214 - 0.035
            assert "-z axis, toward gripper_left_fingertip" in note
            assert dict(settings.locked_joints) == {"gripper_left_joint": 0.0}


def _six_variant(tmp_path: Path, old: str, new: str) -> Path:
    text = SIX.read_text()
    assert old in text
    path = tmp_path / "variant.urdf"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--tool", "nope"], r"unknown tool link \(--tool\) 'nope': available are base_link"),
        (["--tool", "forearm_link"], r"an arm of at least 6 movable joints .* the chain to "
         r"forearm_link has shoulder_pan_joint, shoulder_lift_joint, elbow_joint"),
        (["--tool", "flange", "--arm-joints", "shoulder_pan_joint", "hand_joint"],
         r"--arm-joints = 'hand_joint' is not allowed: expected a movable joint on the chain"),
        (["--tool", "flange", "--offset", "0", "0", "0"], r"--offset = \[0\.0, 0\.0, 0\.0\]"),
        (["--tool", "flange", "--offset", "0", "0", "9"], r"argument --offset: 9 is not allowed"),
    ],
)  # fmt: skip
def test_bad_input_of_robots_new_is_one_line_and_writes_nothing(
    tmp_path, capsys, arguments, message
):
    out = tmp_path / "arm.toml"
    assert main(["robots", "--new", str(SIX), *arguments, "--out", str(out)]) == 2
    import re

    assert re.search(message, _error_line(capsys))
    assert list(tmp_path.iterdir()) == []


def test_a_joint_off_the_chain_and_a_missing_limit_are_named(tmp_path, capsys):
    """Tiago's head is not on the chain to its wrist; a URDF joint without an effort limit
    cannot give the robot file its torque limit."""
    arm = [f"arm_{i}_joint" for i in range(1, 7)]
    command = ["robots", "--new", str(_erd(TIAGO)), "--tool", "arm_7_link", "--out"]
    assert main([*command, str(tmp_path / "a.toml"), "--arm-joints", *arm, "head_1_joint"]) == 2
    assert "'head_1_joint' is not allowed: expected a movable joint on the chain to arm_7_link" in (
        _error_line(capsys)
    )
    urdf = _six_variant(tmp_path, 'effort="80"', 'effort="0"')
    out = tmp_path / "b.toml"
    assert main(["robots", "--new", str(urdf), "--tool", "flange", "--out", str(out)]) == 2
    assert "the URDF's <limit effort> of elbow_joint = 0.0 is not allowed" in _error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["variant.urdf"]


def test_no_tool_down_home_is_bad_input(tmp_path, capsys):
    """Wrist joints held within 0.01 rad of 0 (and the shoulder too): the probe cannot point
    down anywhere."""
    urdf = _six_variant(tmp_path, 'lower="-6.283185" upper="6.283185" effort="25"',
                        'lower="-0.01" upper="0.01" effort="25"')  # fmt: skip
    out = tmp_path / "arm.toml"
    assert main(["robots", "--new", str(urdf), "--tool", "flange", "--out", str(out)]) == 2
    assert "no tool-down posture found" in _error_line(capsys)
    assert not out.exists()


def test_robots_new_refuses_an_existing_file_and_options_without_new(tmp_path, capsys):
    out = tmp_path / "arm.toml"
    out.write_text("mine")
    assert main(["robots", "--new", str(SIX), "--tool", "flange", "--out", str(out)]) == 2
    assert "exists" in _error_line(capsys) and out.read_text() == "mine"
    assert main(["robots", "--tool", "flange"]) == 2
    assert "argument --tool: not allowed without --new" in _error_line(capsys)
    assert main(["robots", "--new", str(SIX)]) == 2
    assert "needs --tool LINK" in _error_line(capsys)
    text = tmp_path / "a.txt"
    assert main(["robots", "--new", str(SIX), "--tool", "flange", "--out", str(text)]) == 2
    assert "expected a .toml file" in _error_line(capsys)
