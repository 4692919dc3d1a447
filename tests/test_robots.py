"""Robot settings files, the derived URDF, and load_robot."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pinocchio as pin
import pytest

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.robots import (
    SettingsFileError,
    available_robots,
    derived_urdf,
    load_robot,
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
        load_robot("ur5")
    assert "panda" in str(info.value) and "ur5" in str(info.value)
    assert "panda" in available_robots()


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
