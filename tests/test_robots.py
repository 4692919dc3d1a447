"""Robot settings files, the derived URDF, and load_robot."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.models import load_robot
from unified_ic.robots import (
    SettingsFileError,
    available_robots,
    derived_urdf,
    robot_reference,
    robot_settings,
    source_urdf,
)
from unified_ic.robots.settings import parse_robot_settings

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def test_panda_loads_with_its_task_frame(panda):
    assert isinstance(panda.model, pin.Model)
    assert panda.model.nq == panda.model.nv == 7  # fingers locked
    assert panda.task_frame == "probe" and panda.model.existFrame("probe")
    assert list(panda.model.effortLimit) == [87.0] * 4 + [12.0] * 3


def test_urdf_is_found_through_the_package_files_and_derived_outside_the_repo(panda):
    source = source_urdf(robot_settings("panda"))
    assert source.is_file() and "example-robot-data" in str(source)
    assert ROOT not in panda.urdf_path.parents
    root = ET.parse(panda.urdf_path).getroot()
    joints = {j.get("name"): j.get("type") for j in root.findall("joint")}
    assert joints["panda_finger_joint1"] == joints["panda_finger_joint2"] == "fixed"
    assert joints["probe_joint"] == "fixed"
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert meshes and all(Path(m).is_absolute() and Path(m).is_file() for m in meshes)


def test_locked_finger_sits_at_its_locked_opening(panda):
    data = panda.model.createData()
    pin.framesForwardKinematics(panda.model, data, panda.home)
    hand = data.oMf[panda.model.getFrameId("panda_hand")]
    finger = data.oMf[panda.model.getFrameId("panda_leftfinger")]
    local = hand.actInv(finger).translation
    assert local == pytest.approx([0.0, 0.02, 0.0584], abs=1e-12)


def test_unknown_robot_lists_the_available_ones():
    with pytest.raises(UnknownNameError) as info:
        load_robot("ur7")
    assert "'ur7'" in str(info.value)
    assert all(name in str(info.value) for name in available_robots())
    assert {"panda", "ur5", "xarm7", "kinova", "z1"} <= set(available_robots())


def test_unknown_frame_lists_the_frames(panda):
    with pytest.raises(UnknownNameError) as info:
        panda.frame_id("gripper")
    assert "probe" in str(info.value) and "panda_hand" in str(info.value)


def _write_variant(tmp_path, old: str, new: str) -> Path:
    text = (ROOT / "robots" / "panda.toml").read_text()
    assert old in text
    path = tmp_path / "variant.toml"
    path.write_text(text.replace(old, new))
    return path


def test_bad_settings_files_are_named_errors(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("name = [")
    with pytest.raises(SettingsFileError, match="not valid TOML"):
        parse_robot_settings(broken)
    with pytest.raises(UnknownNameError, match="colour"):
        parse_robot_settings(_write_variant(tmp_path, "[task]", "[task]\ncolour = 3"))
    with pytest.raises(InvalidParameterError, match=r"friction\.coulomb"):
        parse_robot_settings(_write_variant(tmp_path, "coulomb = [0.5462", "coulomb = [-0.5462"))
    with pytest.raises(InvalidParameterError, match=r"tool\.radius"):
        parse_robot_settings(_write_variant(tmp_path, "radius = 0.015", "radius = -0.015"))
    with pytest.raises(SettingsFileError, match="list of 7"):
        parse_robot_settings(_write_variant(tmp_path, "home = [0.0, ", "home = ["))


def test_missing_urdf_names_the_path(tmp_path):
    settings = parse_robot_settings(
        _write_variant(tmp_path, 'file = "robots/panda_description/urdf/panda.urdf"',
                       'file = "robots/panda_description/urdf/nope.urdf"')
    )  # fmt: skip
    with pytest.raises(SettingsFileError, match=r"nope\.urdf"):
        derived_urdf(settings)


def test_unknown_tool_parent_lists_the_links(tmp_path):
    settings = parse_robot_settings(
        _write_variant(tmp_path, 'parent = "panda_hand"', 'parent = "panda_wrist"')
    )
    with pytest.raises(UnknownNameError, match="panda_link8"):
        derived_urdf(settings)


def test_inertia_scale_must_be_positive():
    with pytest.raises(InvalidParameterError, match="inertia_scale"):
        load_robot("panda", inertia_scale=0.0)


def _six_joint_panda(folder) -> str:
    """A user's robot file in ``folder``: the Panda with its seventh joint locked at the home
    angle, a 6-DoF arm."""
    from unified_ic.data import data_folder

    text = (data_folder("robots") / "panda.toml").read_text()
    seven = ["0.7853981633974483]", "12.0]", "1000.0]", "2.61]", "0.56489]", "0.1]"]
    lines = []
    for line in text.splitlines():
        if line.strip().startswith(("home", "torque_limit", "torque_rate_limit",
                                    "velocity_limit", "coulomb", "viscous")):  # fmt: skip
            head, _, _ = line.rpartition(",")
            assert any(line.endswith(end) for end in seven), line
            line = head + "]"
        line = line.replace('"panda_joint5", "panda_joint6", "panda_joint7",',
                            '"panda_joint5", "panda_joint6",')  # fmt: skip
        line = line.replace('name = "panda"', 'name = "panda_six"')
        if line.startswith("panda_finger_joint1"):
            lines.append("panda_joint7 = 0.7853981633974483")
        lines.append(line)
    path = folder / "panda_six.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_a_robot_file_from_any_folder_loads_and_runs_with_its_own_joint_count(
    tmp_path, quick_press
):
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    path = _six_joint_panda(tmp_path)
    robot = load_robot(path)
    assert robot.settings.name == "panda_six" and robot.nq == robot.nv == 6
    result = run_scenario(load_scenario(quick_press, [f'robot.name="{path}"']))
    assert not result.diverged
    assert result.log["q"].shape[1] == result.log["tau"].shape[1] == 6
    assert result.summary["in_contact"]
    with pytest.raises(SettingsFileError, match="no such robot file"):
        load_robot(str(tmp_path / "missing.toml"))


def test_the_robots_command_and_robot_by_path_on_the_command_line(tmp_path, quick_press, capsys):
    import numpy as np

    from unified_ic.cli import main

    assert main(["robots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    expected = [[name, str(robot_settings(name).dof), "joints"] for name in available_robots()]
    assert [line.split()[:3] for line in lines] == expected
    path = _six_joint_panda(tmp_path)
    out = tmp_path / "run"
    assert main(["run", quick_press, "--robot", path, "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    assert np.load(out / "log.npz")["q"].shape[1] == 6
    missing = str(tmp_path / "missing.toml")
    assert main(["run", quick_press, "--robot", missing, "--out", str(tmp_path / "no")]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "no such robot file" in error
    assert not (tmp_path / "no").exists()


def test_a_urdf_given_by_path_with_its_meshes_by_package_and_relative_path(tmp_path, monkeypatch):
    """A user's own arm: the URDF is a file beside the robot file; its meshes are found in
    the ROS package folder above it (``package://``) and relative to it; the derived URDF
    (in the cache folder) names them by absolute paths, and the arm is the same one."""
    panda = robot_settings("panda")
    meshes = source_urdf(panda).parents[1] / "meshes"
    package = tmp_path / "my_arm_description"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").symlink_to(meshes)
    text = source_urdf(panda).read_text()
    text = text.replace("package://example-robot-data/robots/panda_description/meshes/visual",
                        "package://my_arm_description/meshes/visual")  # fmt: skip
    text = text.replace("package://example-robot-data/robots/panda_description/meshes/collision",
                        "../meshes/collision")  # fmt: skip
    (package / "urdf" / "arm.urdf").write_text(text)
    robot_file = (ROOT / "robots" / "panda.toml").read_text()
    robot_file = robot_file.replace('package = "example-robot-data"\n', "")
    robot_file = robot_file.replace(
        'file = "robots/panda_description/urdf/panda.urdf"',
        'path = "my_arm_description/urdf/arm.urdf"',
    ).replace('name = "panda"', 'name = "my_arm"')
    (tmp_path / "my_arm.toml").write_text(robot_file)
    monkeypatch.chdir(tmp_path.parent)  # a robot file named by a relative path
    relative = f"{tmp_path.name}/my_arm.toml"
    assert robot_reference(relative) == str(tmp_path.resolve() / "my_arm.toml")
    robot = load_robot(relative)
    files = [m.get("filename", "") for m in ET.parse(robot.urdf_path).getroot().iter("mesh")]
    assert files and all(Path(f).is_absolute() and Path(f).is_file() for f in files)
    reference = load_robot("panda")
    q = reference.home + 0.1
    assert np.allclose(robot.joint_terms(q)[0], reference.joint_terms(q)[0], rtol=0, atol=1e-12)
    # a mesh that is not there is named in a one-line error, before PyBullet sees it
    (package / "urdf" / "arm.urdf").write_text(text.replace("../meshes/collision", "../none"))
    with pytest.raises(SettingsFileError, match=r"mesh \.\./none/link0\.stl not found"):
        load_robot(str(tmp_path / "my_arm.toml"))
    # a package that is nowhere above the URDF is named in the error
    (package / "urdf" / "arm.urdf").write_text(text.replace("my_arm_description", "elsewhere"))
    with pytest.raises(SettingsFileError, match="no folder 'elsewhere'"):
        load_robot(str(tmp_path / "my_arm.toml"))


OTHER_ROBOTS = [name for name in available_robots() if name != "panda"]


@pytest.mark.parametrize("name", OTHER_ROBOTS)
def test_every_robot_file_loads_with_a_tool_down_home_inside_its_limits(name):
    robot = load_robot(name)
    settings = robot.settings
    assert robot.nq == robot.nv == settings.dof == len(settings.torque_limit)
    assert np.all(robot.home >= robot.lower_limits) and np.all(robot.home <= robot.upper_limits)
    # the probe hangs straight below its mount at home: the tool points down
    probe = robot.frame_pose(robot.home)
    mount = robot.frame_pose(robot.home, settings.tool.parent)
    offset = mount.translation - probe.translation
    assert offset[2] == pytest.approx(np.linalg.norm(settings.tool.position), abs=1e-4)
    assert np.hypot(offset[0], offset[1]) < 1e-4
    # the gravity torques at home are within the limits, with room for the task
    gravity = robot.joint_terms(robot.home)[1]
    assert np.all(np.abs(gravity) < 0.5 * np.array(settings.torque_limit))


@pytest.mark.parametrize("name", available_robots())
def test_pybullet_agrees_with_pinocchio_on_every_robot(name):
    """Mass matrix, gravity and one step against ABA, near home (continuous joints and links
    without inertial included: the two load the same derived URDF)."""
    from unified_ic.plants.agreement import model_agreement

    agreement = model_agreement(load_robot(name), postures=5)
    assert agreement.mass_matrix < 1e-8
    assert agreement.gravity < 1e-12
    assert agreement.one_step < 1e-7


def test_continuous_joints_take_one_angle_and_two_pinocchio_coordinates():
    """The Kinova's three continuous joints: 6 angles, Pinocchio's nq = 9 (cos, sin); the
    model's terms are Pinocchio's at that configuration, for angles a turn apart too."""
    kinova = load_robot("kinova")
    assert kinova.coordinates.continuous.sum() == 3 and kinova.model.nq == 9
    assert np.all(np.isinf(kinova.lower_limits[kinova.coordinates.continuous]))
    q = kinova.home + 0.2
    configuration = kinova.configuration(q)
    assert configuration.shape == (9,)
    assert pin.isNormalized(kinova.model, configuration)
    wrapped = np.angle(np.exp(1j * q))
    circle = kinova.coordinates.continuous
    np.testing.assert_allclose(kinova.coordinates.angles(configuration)[circle], wrapped[circle])
    turned = q + 2 * np.pi * circle
    data = kinova.model.createData()
    mass = pin.crba(kinova.model, data, configuration)
    np.testing.assert_allclose(kinova.joint_terms(turned)[0], mass, rtol=0, atol=1e-12)
    d = kinova.compute(turned, np.zeros(6))
    np.testing.assert_allclose(d.position, kinova.frame_pose(q).translation, atol=1e-12)


def test_a_link_without_inertial_gets_zero_inertia_in_both_models_and_one_warning():
    """The xArm7's link_eef: zero mass in the derived URDF (PyBullet would give it 1 kg), one
    warning line on stderr per process, and nothing on stdout (PyBullet's loader included)."""
    import subprocess
    import sys

    code = (
        "from unified_ic.models import load_robot\n"
        "from unified_ic.plants.arm_world import ArmTableWorld\n"
        "for _ in range(2):\n"
        "    ArmTableWorld(load_robot('xarm7'), None).close()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout == ""
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and "xarm7" in lines[0] and "link_eef" in lines[0], lines
    root = ET.parse(derived_urdf(robot_settings("xarm7"))).getroot()
    link = next(link for link in root.findall("link") if link.get("name") == "link_eef")
    assert float(link.find("inertial/mass").get("value")) == 0.0


def test_pybullet_s_loader_warnings_go_to_stderr_not_stdout(tmp_path):
    """A URDF with a link without inertial makes PyBullet's C loader print a warning on fd 1;
    inside stdout_to_stderr (which load_arm uses) it goes to stderr, from two threads at once
    too, and fd 1 is back afterwards."""
    import subprocess
    import sys

    urdf = tmp_path / "bare.urdf"
    urdf.write_text(
        '<robot name="bare"><link name="base"><inertial><mass value="1"/><inertia ixx="1" '
        'iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link><link name="tip"/>'
        '<joint name="j" type="revolute"><parent link="base"/><child link="tip"/>'
        '<axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>'
        "</robot>"
    )
    code = (
        "import sys, threading\n"
        "from unified_ic.plants._pybullet import pybullet, stdout_to_stderr\n"
        "client = pybullet.connect(pybullet.DIRECT)\n"
        "def load():\n"
        "    with stdout_to_stderr():\n"
        f"        pybullet.loadURDF({str(urdf)!r}, physicsClientId=client)\n"
        "if sys.argv[1] == 'plain':\n"
        f"    pybullet.loadURDF({str(urdf)!r}, physicsClientId=client)\n"
        "else:\n"
        "    threads = [threading.Thread(target=load) for _ in range(2)]\n"
        "    [t.start() for t in threads]; [t.join() for t in threads]\n"
        "print('the output')\n"
    )
    plain, quiet = (
        subprocess.run([sys.executable, "-c", code, mode], capture_output=True, text=True,
                       check=True)
        for mode in ("plain", "quiet")
    )  # fmt: skip
    assert "No inertial data" in plain.stdout  # what PyBullet does on its own
    assert quiet.stdout == "the output\n"
    assert quiet.stderr.count("No inertial data") == 2


@pytest.mark.parametrize("name", OTHER_ROBOTS)
def test_every_robot_presses_on_the_table_placed_below_its_probe(name, quick_press):
    """The 3 s press (the table placed relative to the probe at home): in contact, stable, no
    other link on the table."""
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    result = run_scenario(
        load_scenario(quick_press, [f'robot.name="{name}"', "robot.friction_scale=0"])
    )
    assert result.log["q"].shape[1] == load_robot(name).nv
    assert result.summary["stable"], result.summary
    assert result.summary["other_contacts"] == []
    assert result.summary["contact_force_mean_N"] > 5.0


def test_a_gripper_on_the_table_is_reported_and_not_called_stable(tmp_path, quick_press):
    """The probe mounted 9 cm below the hand, inside the fingers' reach (they end 11.3 cm
    below it): the fingers land on the table and carry the press. The summary names them and
    the verdict is "other contact", not "stable" or "no contact"."""
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.metrics import verdict
    from unified_ic.scenarios.runner import run_scenario

    path = _write_variant(tmp_path, "position = [0.0, 0.0, 0.20]", "position = [0.0, 0.0, 0.09]")
    spec = load_scenario(quick_press, [f'robot.name="{path}"', "robot.friction_scale=0"])
    result = run_scenario(spec)
    others = result.summary["other_contacts"]
    assert others and all("finger" in name for name in others), others
    assert result.summary["max_other_contact_force_N"] > 5.0
    assert result.log["f_other"].max() == pytest.approx(result.summary["max_other_contact_force_N"])
    assert result.summary["stable"] is False
    assert verdict(result.summary) == "other contact"


def test_robots_check_passes_a_sound_robot_and_fails_a_weak_one(tmp_path, capsys):
    """``unified-ic robots --check``: the Kinova (continuous joints) passes; the Panda with
    torque limits below its own gravity at home fails, with exit status 1 (a problem of the
    robot, not bad input) and the problem named."""
    import json

    from unified_ic.cli import main

    assert main(["robots", "--check", "kinova", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["pinocchio_nq"] == 9 and len(report["continuous_joints"]) == 3
    assert report["mass_matrix_error"] < 1e-8 and report["problems"] == []
    assert abs(report["felt_stiffness_n_per_m"] / 5e4 - 1.0) < 0.02
    weak = _write_variant(
        tmp_path,
        "torque_limit = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]",
        "torque_limit = [87.0, 1.0, 87.0, 87.0, 12.0, 12.0, 12.0]",
    )
    assert main(["robots", "--check", str(weak)]) == 1
    out = capsys.readouterr().out
    assert "problem: gravity at home exceeds the torque limit of panda_joint2" in out
    assert out.rstrip().endswith("NOT OK")


def test_robots_check_names_a_tool_not_pointing_down(tmp_path):
    """(A home outside the joint limits is the robot file's error: see test_robot_files.)"""
    from unified_ic.scenarios.robot_check import check_robot

    bent = _write_variant(
        tmp_path,
        "home = [0.0, -0.7853981633974483, 0.0, -2.356194490192345,",
        "home = [0.0, -0.7853981633974483, 0.0, -1.0,",
    )
    problems = check_robot(load_robot(str(bent))).problems
    assert any("the tool does not point down" in p for p in problems)


def test_an_unwritable_cache_folder_derives_the_urdf_elsewhere_with_one_warning(
    tmp_path, monkeypatch, caplog
):
    blocked = tmp_path / "cache"
    blocked.write_text("a file, not a folder")
    monkeypatch.setenv("UNIFIED_IC_CACHE", str(blocked))
    with caplog.at_level("WARNING", logger="unified_ic"):
        path = derived_urdf(robot_settings("panda"))
    assert path.is_file() and not path.is_relative_to(blocked)
    (record,) = caplog.records
    assert "cannot write the cache folder" in record.getMessage()
    assert "UNIFIED_IC_CACHE" in record.getMessage() and "\n" not in record.getMessage()
