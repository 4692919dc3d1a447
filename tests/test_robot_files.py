"""Robot files and URDFs a user writes: every bad value is named in one line (issue 24,
items 1-5), before Pinocchio or PyBullet see the file, and nothing is written outside the
cache folder."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models import load_robot
from unified_ic.robots import (
    SettingsFileError,
    derived_urdf,
    robot_settings,
    source_urdf,
)
from unified_ic.robots.settings import parse_robot_settings

ROOT = Path(__file__).resolve().parents[1]
PANDA_URDF = 'file = "robots/panda_description/urdf/panda.urdf"'
#: The Panda's link3 inertial, as its URDF has it.
LINK3 = (
    '<origin rpy="0 0 0" xyz="2.7518e-02 3.9252e-02 -6.6502e-02"/>\n'
    '            <mass value="3.228604"/>\n'
    '            <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" '
    'iyz="-0.012805" izz="0.01083"/>'
)


def _robot_file(
    folder: Path,
    replacements: tuple[tuple[str, str], ...] = (),
    *,
    robot: str = "panda",
    urdf: tuple[tuple[str, str], ...] | None = None,
) -> str:
    """A copy of robots/ROBOT.toml in ``folder`` with ``replacements`` made; with ``urdf``,
    its URDF is a copy beside it with those replacements made (its meshes found through a
    link to example-robot-data's folder)."""
    text = (ROOT / "robots" / f"{robot}.toml").read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    if urdf is not None:
        source = source_urdf(robot_settings(robot))
        urdf_text = source.read_text()
        for old, new in urdf:
            assert old in urdf_text, old
            urdf_text = urdf_text.replace(old, new)
        (folder / "arm.urdf").write_text(urdf_text)
        share = folder / "example-robot-data"
        if not share.exists():
            share.symlink_to(source.parents[3])
        text = text.replace('package = "example-robot-data"\n', "")
        text = re.sub(r'file = "[^"]*"', 'path = "arm.urdf"', text, count=1)
    path = folder / "variant.toml"
    path.write_text(text)
    return str(path)


def _one_line_error(capfd: pytest.CaptureFixture[str]) -> str:
    """What the command wrote on stderr (file descriptor 2: urdfdom's and LAPACK's prints
    too), checked to be one line."""
    err = capfd.readouterr().err
    assert err.count("\n") == 1, err
    return err


# -- 1: the robot file's name chooses no path ------------------------------------------------


@pytest.mark.parametrize("name", ["../../pwned/evil", "ABSOLUTE/evil", "..", "a\\b\nc", "é"])
def test_a_robot_name_never_places_the_derived_urdf_outside_the_cache(tmp_path, monkeypatch, name):
    cache = tmp_path / "deep" / "cache"
    monkeypatch.setenv("UNIFIED_IC_CACHE", str(cache))
    name = name.replace("ABSOLUTE", str(tmp_path / "elsewhere"))
    files = tmp_path / "files"
    files.mkdir()
    toml_name = name.replace("\\", "\\\\").replace("\n", "\\n")
    path = _robot_file(files, (('name = "panda"', f'name = "{toml_name}"'),))
    settings = parse_robot_settings(Path(path))
    assert settings.name == name
    derived = derived_urdf(settings)
    assert derived.is_file()
    assert derived.resolve().parent == (cache / "urdf").resolve()
    assert re.fullmatch(r"[A-Za-z0-9_-]+-[0-9a-f]{16}\.urdf", derived.name), derived.name
    written = {p for p in tmp_path.rglob("*") if p.is_file()}
    assert written == {Path(path), derived}  # nothing beside the cache's own file


# -- 2: every link's inertial and every joint's numbers --------------------------------------

BAD_URDF_VALUES = [
    ('<mass value="3.228604"/>', '<mass value="nan"/>', "link 'panda_link3' mass = 'nan'"),
    ('<mass value="3.228604"/>', '<mass value="inf"/>', "link 'panda_link3' mass = 'inf'"),
    ('<mass value="3.228604"/>', '<mass value="heavy"/>', "link 'panda_link3' mass = 'heavy'"),
    ('<mass value="3.228604"/>', '<mass value="-3.2"/>', r"link 'panda_link3' mass = -3\.2 "),
    ('<mass value="3.228604"/>', '<mass value="0"/>', "link 'panda_link3' mass = 0.0 .*massless"),
    ('ixx="0.037242"', 'ixx="nan"', "link 'panda_link3' inertia ixx = 'nan'"),
    ('ixx="0.037242"', 'ixx="-0.037242"', "link 'panda_link3' inertia = .*semi-definite"),
    ('izz="0.01083"', 'izz="0.1"', "link 'panda_link3' inertia = .*at most the sum"),
    ('ixy="-0.004761"', 'ixy="-0.04"', "link 'panda_link3' inertia = .*semi-definite"),
    ('xyz="2.7518e-02 3.9252e-02', 'xyz="nan 3.9252e-02', "link 'panda_link3' <inertial> origin"),
    ('<origin rpy="-1.5707963267948966 0 0" xyz="0 0 0"/>\n        <parent link="panda_link1"/>',
     '<origin rpy="-1.5707963267948966 inf 0" xyz="0 0 0"/>\n        <parent link="panda_link1"/>',
     "joint 'panda_joint2' origin rpy = '-1.5707963267948966 inf 0'"),
]  # fmt: skip


@pytest.mark.parametrize(("old", "new", "message"), BAD_URDF_VALUES)
def test_a_bad_inertial_or_joint_value_is_named_with_its_link_and_value(
    tmp_path, old, new, message
):
    """A NaN mass was accepted (urdfdom dropped the link: the run "diverged" at 1 ms), a
    negative one made the mass matrix indefinite: each is refused when the URDF is derived."""
    assert old in LINK3 or "joint" in message
    path = _robot_file(tmp_path, urdf=((old, new),))
    with pytest.raises(InvalidParameterError, match=f"arm.urdf: {message}"):
        load_robot(path)


JOINT2 = (
    '<joint name="panda_joint2" type="revolute">\n'
    '        <origin rpy="-1.5707963267948966 0 0" xyz="0 0 0"/>\n'
    '        <parent link="panda_link1"/>'
)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('<joint name="panda_joint2" ', '<joint name="panda_joint1" ',
         "joint name 'panda_joint1' is used more than once"),
        ('<link name="panda_link3">', '<link name="panda_link2">',
         "link name 'panda_link2' is used more than once"),
        (JOINT2, JOINT2.replace("panda_link1", "panda_link5"),
         "the links .*panda_link2, panda_link3, .* hang in a loop, not from the root 'panda_link0"),
        (JOINT2, JOINT2.replace("panda_link1", "panda_link9"),
         "joint 'panda_joint2' joins 'panda_link9' to 'panda_link2': expected two links"),
        ('<child link="panda_link3"/>', '<child link="panda_link4"/>',
         "link 'panda_link4' is the child of two joints"),
        ('<child link="panda_link3"/>', '<child link="panda_link2"/>',
         "link 'panda_link2' is the child of two joints"),
        ('<joint name="panda_hand_tcp_joint" ', '<joint name="probe_joint" ',
         "tool name 'probe' is already a link .*probe_joint a joint"),
    ],
)  # fmt: skip
def test_a_urdf_that_is_not_one_tree_is_named_in_one_line(tmp_path, old, new, message):
    """Repeated names, a loop, a joint to a link the file does not have, a link with two
    parents (urdfdom builds another arm from them, or prints its own errors)."""
    path = _robot_file(tmp_path, urdf=((old, new),))
    with pytest.raises((SettingsFileError, InvalidParameterError), match=message):
        load_robot(path)


def test_the_massless_links_the_shipped_arms_have_are_accepted(tmp_path):
    """Exactly zero mass with a zero tensor (the Panda's panda_link8) is a massless link, not
    an error: the Panda's own URDF, given by path, is the same arm."""
    robot = load_robot(_robot_file(tmp_path, urdf=()))
    reference = load_robot("panda")
    q = reference.home + 0.1
    np.testing.assert_allclose(robot.joint_terms(q)[0], reference.joint_terms(q)[0], atol=1e-12)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("mass = 0.1", "mass = inf", r"tool\.mass of variant\.toml = inf"),
        ("mass = 0.1", "mass = nan", r"tool\.mass of variant\.toml = nan"),
        ("radius = 0.015", "radius = inf", r"tool\.radius of variant\.toml = inf"),
        ("panda_finger_joint1 = 0.02", "panda_finger_joint1 = nan",
         r"joints\.locked\.panda_finger_joint1 of variant\.toml = nan"),
        ("panda_finger_joint1 = 0.02", "panda_finger_joint1 = true",
         r"joints\.locked\.panda_finger_joint1 of variant\.toml = True"),
        ("panda_finger_joint1 = 0.02", "panda_joint7 = 0.1",
         r"joints\.locked\.panda_joint7 of variant\.toml = 0\.1 .*not in joints\.arm"),
        ('"panda_joint5", "panda_joint6", "panda_joint7"', '"panda_joint5", "panda_joint6", '
         '"panda_joint6"', r"joints\.arm of variant\.toml = .*panda_joint6 repeated"),
        ('description = "Franka Emika Panda (example-robot-data) with a 15 mm spherical probe"',
         "description = 3", "description must be a string, got 3"),
    ],
)  # fmt: skip
def test_every_robot_file_value_is_checked_in_one_line(tmp_path, old, new, message):
    with pytest.raises((InvalidParameterError, SettingsFileError), match=message):
        parse_robot_settings(Path(_robot_file(tmp_path, ((old, new),))))


def test_robots_check_on_a_nan_mass_is_one_line_without_urdfdom_s_errors(tmp_path, capfd):
    from unified_ic.cli import main

    path = _robot_file(tmp_path, urdf=(('<mass value="3.228604"/>', '<mass value="nan"/>'),))
    out = tmp_path / "out"
    for command in (["robots", "--check", path], ["run", "--robot", path, "--out", str(out)]):
        assert main(command) == 2
        err = _one_line_error(capfd)
        assert "link 'panda_link3' mass = 'nan'" in err
    assert not out.exists()


# -- 3: fewer joints than the pose task needs, and a singular home ---------------------------


def _five_joint_panda(folder: Path) -> str:
    """The Panda with joints 6 and 7 locked at their home angles: 5 joints."""
    text = (ROOT / "robots" / "panda.toml").read_text()
    lines = []
    for line in text.splitlines():
        if line.startswith(("home", "torque_limit", "torque_rate_limit", "velocity_limit",
                            "coulomb", "viscous")):  # fmt: skip
            line = line.rsplit(",", 2)[0] + "]"
        line = line.replace(', "panda_joint6", "panda_joint7",', ",")
        if line.startswith("panda_finger_joint1"):
            lines += ["panda_joint6 = 1.5707963267948966", "panda_joint7 = 0.7853981633974483"]
        lines.append(line)
    path = folder / "five.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


SO100 = """name = "so100"
[urdf]
package = "example-robot-data"
file = "robots/so_arm_description/urdf/so100.urdf"
[joints]
arm = ["shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll"]
home = [0.0, 1.5, -1.5, 0.5, 0.0]
torque_limit = [3.0, 3.0, 3.0, 3.0, 3.0]
torque_rate_limit = [100.0, 100.0, 100.0, 100.0, 100.0]
velocity_limit = [1.0, 1.0, 1.0, 1.0, 1.0]
[joints.locked]
gripper = 0.0
[friction]
coulomb = [0.0, 0.0, 0.0, 0.0, 0.0]
viscous = [0.1, 0.1, 0.1, 0.1, 0.1]
[tool]
name = "probe"
parent = "gripper"
position = [0.0, 0.0, -0.05]
radius = 0.01
mass = 0.05
[task]
frame = "probe"
"""


def test_an_arm_with_fewer_joints_than_the_pose_task_is_refused_in_one_line(
    tmp_path, quick_press, capfd
):
    """A 5-joint Panda and example-robot-data's SO-100 (5 joints, its gripper locked) gave a
    LinAlgError (run, border --scenario) or LAPACK's DLASCL lines and an SVD traceback
    (robots --check)."""
    from unified_ic.cli import main

    so100 = tmp_path / "so100.toml"
    so100.write_text(SO100)
    for path in (_five_joint_panda(tmp_path), str(so100)):
        with pytest.raises(SettingsFileError, match="the pose task needs 6 joints, this arm has 5"):
            load_robot(path)
        out = tmp_path / "out"
        for command in (
            ["robots", "--check", path],
            ["run", quick_press, "--robot", path, "--out", str(out), "--quiet"],
            ["border", "--scenario", quick_press, "--robot", path],
        ):
            assert main(command) == 2, command
            err = _one_line_error(capfd)
            assert "the pose task needs 6 joints, this arm has 5" in err
        assert not out.exists()


def test_a_singular_home_is_one_line_not_a_linalg_error(tmp_path, capfd):
    """The UR5 at zero (wrist joints 4 and 6 aligned): its task inertia does not exist."""
    from unified_ic.cli import main

    home = robot_settings("ur5").home
    old = f"home = [{', '.join(repr(v) for v in home)}]"
    path = _robot_file(tmp_path, ((old, "home = [0.0, -1.57, 1.57, 0.0, 0.0, 0.0]"),), robot="ur5")
    with pytest.raises(InvalidParameterError, match=r"joints\.home of variant\.toml .*singular"):
        load_robot(path)
    assert main(["robots", "--check", path]) == 2
    assert "singular posture" in _one_line_error(capfd)


def test_robots_check_near_a_singular_home_names_its_problems_without_a_traceback(tmp_path, capfd):
    """The UR5 a milliradian from its wrist singularity, the tool pointing sideways: the
    probe's press never reaches the table below it (every depth 0), whose fit was LAPACK's
    DLASCL lines and an SVD traceback; now a problem line and status 1."""
    from unified_ic.cli import main

    home = robot_settings("ur5").home
    old = f"home = [{', '.join(repr(v) for v in home)}]"
    new = "home = [0.0, -1.57, 1.57, 0.0, 0.001, 0.0]"
    assert main(["robots", "--check", _robot_file(tmp_path, ((old, new),), robot="ur5")]) == 1
    captured = capfd.readouterr()
    assert captured.err == "" and "DLASCL" not in captured.out
    assert "problem: the probe's press on a 50000 N/m table gives no stiffness" in captured.out
    assert captured.out.rstrip().endswith("NOT OK")


# -- 4: a link and a joint of the same name ------------------------------------------------


def test_a_link_named_like_a_joint_is_found_as_the_link(tmp_path):
    """Joints named like links (legal URDF, as the SO-100's ``gripper``): the Panda's hand
    mount ``panda_hand`` (the probe's parent link) and its joint 7 ``panda_link6``. Pinocchio
    has a joint frame and a body frame of each name; a link's name finds the body frame
    (the link's pose, not the joint's), and ``robots --check`` runs."""
    from unified_ic.scenarios.robot_check import check_robot

    path = _robot_file(
        tmp_path,
        (('"panda_joint6", "panda_joint7"', '"panda_joint6", "panda_link6"'),),
        urdf=(
            ('<joint name="panda_hand_joint" ', '<joint name="panda_hand" '),
            ('<joint name="panda_joint7" ', '<joint name="panda_link6" '),
        ),
    )
    robot = load_robot(path)
    for name in ("panda_hand", "panda_link6"):
        assert len({f.type for f in robot.model.frames if f.name == name}) == 2  # the clash
    reference = load_robot("panda")
    q = reference.home + 0.3
    link = robot.frame_pose(q, "panda_link6").homogeneous
    np.testing.assert_allclose(link, reference.frame_pose(q, "panda_link6").homogeneous, atol=1e-12)
    assert not np.allclose(link, reference.frame_pose(q, "panda_joint7").homogeneous, atol=1e-3)
    assert check_robot(robot).problems == []


# -- 5: locked joints and the home against the joint limits -------------------------------


def test_a_locked_joint_or_a_home_outside_its_limits_is_the_robot_file_s_error(
    tmp_path, quick_press, capfd
):
    """A home outside the limits ran silently to "no contact"; a locked finger beyond its
    travel made a different hand."""
    from unified_ic.cli import main

    outside = _robot_file(tmp_path, (("home = [0.0, ", "home = [4.0, "),))
    with pytest.raises(InvalidParameterError, match=r"joints\.home\[0\] of variant\.toml = 4\.0 "
                       r"is not allowed: .*panda_joint1, -2\.8973 to 2\.8973"):  # fmt: skip
        load_robot(outside)
    out = tmp_path / "out"
    assert main(["run", quick_press, "--robot", outside, "--out", str(out), "--quiet"]) == 2
    assert "joints.home[0]" in _one_line_error(capfd)
    assert not out.exists()
    wide = _robot_file(tmp_path, (("panda_finger_joint1 = 0.02", "panda_finger_joint1 = 0.5"),))
    with pytest.raises(InvalidParameterError, match=r"joints\.locked\.panda_finger_joint1 of "
                       r"variant\.toml = 0\.5 .*limits 0 to 0\.04"):  # fmt: skip
        load_robot(wide)


# -- 6: a robot file named in a scenario file -------------------------------------------------


def test_a_robot_path_in_a_scenario_file_is_relative_to_the_scenario_file(
    tmp_path, monkeypatch, quick_press
):
    """The same scenario file means the same robot from any working directory; a path given
    on the command line (``--set``, ``--robot``) stays relative to the working directory."""
    from unified_ic.scenarios.library import load_scenario

    folder = tmp_path / "project"
    (folder / "arms").mkdir(parents=True)
    robot = Path(_robot_file(folder / "arms"))
    text = Path(quick_press).read_text()
    assert '[robot]\nname = "panda"' in text
    scenario = folder / "press.toml"
    scenario.write_text(
        text.replace('[robot]\nname = "panda"', '[robot]\nname = "arms/variant.toml"')
    )
    elsewhere = tmp_path / "elsewhere"
    (elsewhere / "arms").mkdir(parents=True)
    for cwd in (folder, elsewhere, tmp_path):
        monkeypatch.chdir(cwd)
        spec = load_scenario(str(scenario))
        assert spec.robot == str(robot.resolve())
        assert load_robot(spec.robot).settings.source == str(robot.resolve())
    monkeypatch.chdir(elsewhere)
    given = load_scenario(str(scenario), ['robot.name="arms/other.toml"'])
    assert given.robot == str(elsewhere.resolve() / "arms" / "other.toml")
    assert load_scenario(str(scenario), ['robot.name="ur5"']).robot == "ur5"
