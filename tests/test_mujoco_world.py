"""The arms in MuJoCo: every shipped arm loads and agrees with Pinocchio, the table is felt as
specified (patches too), friction sticks, the wrist sensor, and runs agree with PyBullet's."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.models import load_robot
from unified_ic.plants import SurfacePatch, Table, WrenchSensor
from unified_ic.plants.agreement import felt_stiffness, model_agreement
from unified_ic.plants.calibration import measure_probe_stiffness
from unified_ic.plants.engines import arm_world, engine, engine_names
from unified_ic.plants.mujoco_contact import ContactRealisation
from unified_ic.plants.mujoco_model import MujocoLoadError
from unified_ic.plants.mujoco_world import MujocoArmWorld
from unified_ic.robots import available_robots
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import run_scenario


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _table_at_probe(robot, stiffness=5e4, **kwargs) -> Table:
    """A table whose top touches the probe at the robot's home."""
    center = robot.frame_pose(robot.home).translation
    return Table(
        height=float(center[2]) - robot.settings.tool.radius,
        center=(float(center[0]), float(center[1])), size=(0.3, 0.3), stiffness=stiffness,
        **kwargs,
    )  # fmt: skip


def _press(world, robot, push, lateral, seconds):
    """Gravity compensation, the orientation held, ``push`` [N] down and ``lateral`` [N]
    along x on the probe for ``seconds``; at each step the x velocity [m/s] of the probe's
    lowest point (its centre's less what the probe's rotation moves it: the slip on the
    table) and the table's force on the probe."""
    rotation = robot.compute(*world.read_state()).rotation
    radius = robot.settings.tool.radius
    slips, forces = [], []
    for _ in range(round(seconds / world.dt)):
        q, v = world.read_state()
        dynamics = robot.compute(q, v)
        twist = dynamics.jacobian @ v  # world axes: linear, angular
        slips.append(twist[0] - radius * twist[4])
        wrench = np.zeros(6)
        wrench[3:] = -50.0 * pin.log3(dynamics.rotation @ rotation.T) - 2.0 * twist[3:]
        wrench[0], wrench[2] = lateral, -push
        world.step(dynamics.gravity + dynamics.jacobian.T @ wrench)
        forces.append(world.table_contact()[0])
    return np.array(slips), np.array(forces)


@pytest.mark.parametrize("name", available_robots())
def test_every_shipped_arm_loads_and_agrees_with_pinocchio(name):
    """M and g at random postures and one step from a random state against pinocchio.aba, as
    the PyBullet check does: rounding only (Kinova's COLLADA meshes converted)."""
    agreement = model_agreement(load_robot(name), postures=5, engine="mujoco")
    assert agreement.mass_matrix < 1e-12
    assert agreement.gravity < 1e-12
    assert agreement.one_step < 1e-11


def test_the_urdf_s_joint_damping_and_friction_are_replaced_by_the_robot_file_s():
    """MuJoCo imports the xArm7's <dynamics> (damping 10..2, friction 1 N m): replaced by
    the robot file's Coulomb levels (scaled), no damping, no armature."""
    robot = load_robot("xarm7")
    scaled = MujocoArmWorld(robot, None, friction_scale=0.5)
    model = scaled.model
    assert np.all(model.dof_damping == 0.0) and np.all(model.dof_armature == 0.0)
    np.testing.assert_allclose(
        model.dof_frictionloss[scaled.scene.dofs], 0.5 * np.array(robot.settings.coulomb_friction)
    )
    assert np.all(MujocoArmWorld(robot, None, friction=False).model.dof_frictionloss == 0.0)


def test_the_kinova_s_converted_meshes_have_the_shape_pybullet_reads():
    """Each COLLADA collision mesh, converted to STL, spans what PyBullet reads of the .dae
    (its vertex extents per link to 0.01 mm: same unit, same axes)."""
    import mujoco

    from unified_ic.plants._pybullet import pybullet
    from unified_ic.plants.arm_world import ArmTableWorld

    robot = load_robot("kinova")
    world, bullet = MujocoArmWorld(robot, None), ArmTableWorld(robot, None)
    model, spans = world.model, {}
    for geom in np.flatnonzero(model.geom_type == mujoco.mjtGeom.mjGEOM_MESH):
        mesh = model.geom_dataid[geom]
        start = model.mesh_vertadr[mesh]
        vertices = model.mesh_vert[start : start + model.mesh_vertnum[mesh]].astype(float)
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
        placed = model.geom_pos[geom] + vertices @ rotation.reshape(3, 3).T
        spans[model.body(model.geom_bodyid[geom]).name] = np.ptp(placed, axis=0)
    compared = 0
    for link, name in bullet.link_names.items():
        if link < 0 or name not in spans:
            continue
        count, vertices = pybullet.getMeshData(bullet.body, link, physicsClientId=bullet.client)
        if count:
            np.testing.assert_allclose(np.ptp(np.array(vertices), axis=0), spans[name], atol=1e-5)
            compared += 1
    bullet.close()
    assert compared == 11  # the Kinova's 11 .dae collision meshes


def test_fixed_links_are_bodies_and_the_probe_hangs_from_its_mount(panda):
    world = MujocoArmWorld(panda, None)
    model = world.model
    probe = model.body(panda.settings.tool.name)
    assert model.body(int(probe.parentid[0])).name == panda.settings.tool.parent
    np.testing.assert_allclose(
        world.tool_pose()[0], panda.frame_pose(panda.home).translation, atol=1e-12
    )


@pytest.mark.parametrize("stiffness", [3e3, 5e4])
def test_the_probe_feels_the_table_s_stiffness_exactly(panda, stiffness):
    """The direct solref scaled by MuJoCo's regulariser: within 1e-4 relative (the issue's
    bound; measured 5e-10), and the sensor reads the contact force at rest."""
    result = felt_stiffness(panda, stiffness, (5.0, 10.0, 20.0), engine="mujoco")
    assert abs(result.stiffness / stiffness - 1.0) < 1e-4
    np.testing.assert_allclose(result.sensor_forces, result.forces, atol=1e-4)


def test_the_regulariser_is_the_probe_s_inverse_weight(panda):
    """The realisation assumes MuJoCo's constraint inverse inertia (efc_diagA) of a probe
    contact is the constant body_invweight0 of the probe: checked in contact; the added mass
    is d / ((1 - d) A), 0.0156 kg at the Panda's probe."""
    world = MujocoArmWorld(panda, _table_at_probe(panda), friction=False)
    _press(world, panda, 10.0, 0.0, 0.05)
    data, address = world.data, world.data.contact[0].efc_address
    weight = world.model.body_invweight0[world.scene.probe_body, 0]
    assert data.efc_diagA[address] == pytest.approx(weight, rel=1e-12)
    realised = world.realisation(5e4, 44.7, 0.5)
    assert realised.added_mass == pytest.approx(0.01 / (0.99 * weight))
    assert realised.added_mass == pytest.approx(0.0156, abs=1e-4)
    assert realised.solref == pytest.approx((-5e4 * 0.99 * weight, -44.7 * 0.99 * weight))


def test_patches_are_switched_per_step(panda):
    """A pad under the probe is felt with its own stiffness, the table beside it with the
    table's (to 1e-4 relative)."""
    center = panda.frame_pose(panda.home).translation[:2]
    for offset, expected in ((0.0, 1500.0), (0.1, 3000.0)):
        pad = SurfacePatch("pad", (center[0] + offset, center[1]), (0.05, 0.05), 1500.0)
        world = MujocoArmWorld(panda, _table_at_probe(panda, 3000.0, patches=(pad,)))
        result = measure_probe_stiffness(world, (2.0, 4.0, 8.0))
        assert abs(result.stiffness / expected - 1.0) < 1e-4, (offset, result.stiffness)


def test_friction_sticks_below_the_cone_and_slides_on_it(panda):
    """Elliptic cone, mu = 0.5, 10 N pressed, 2 N sideways: the contact creeps at the
    tangential force over the sticking damping (1.56e6 N s/m: 1.3 um/s; PyBullet's rigid
    sticking 0.01 um/s; MuJoCo's default impratio 1 creeps at 0.1 m/s); a ramp of the
    sideways push slips at mu N."""
    world = MujocoArmWorld(panda, _table_at_probe(panda, lateral_friction=0.5), friction=False)
    _press(world, panda, 10.0, 0.0, 0.5)
    slips, forces = _press(world, panda, 10.0, 2.0, 1.0)
    creep = 2.0 / world.realisation(5e4, 44.7, 0.5).friction_damping
    assert slips[-500:].mean() == pytest.approx(creep, rel=0.1)
    assert creep < 2e-6
    assert forces[-1, 0] == pytest.approx(-2.0, abs=0.05)  # some goes to the rotation hold
    soft = MujocoArmWorld(panda, _table_at_probe(panda), friction=False, impratio=1.0)
    _press(soft, panda, 10.0, 0.0, 0.5)
    slips, _ = _press(soft, panda, 10.0, 2.0, 1.0)
    assert slips[-500:].mean() > 0.05  # MuJoCo's default: it creeps at cm/s
    world.reset()
    _press(world, panda, 10.0, 0.0, 0.5)
    slipped = None
    for step in range(200):  # 0.01 N more each 10 ms from 4 N
        slips, forces = _press(world, panda, 10.0, 4.0 + 0.01 * step, 0.01)
        if slips[-1] > 1e-2:
            slipped = -forces[-1, 0] / forces[-1, 2]
            break
    assert slipped == pytest.approx(0.5, abs=0.01)


def test_the_sensor_reads_zero_in_free_space_and_the_table_s_force_at_rest(panda):
    """Tared for the probe's weight: zero when the arm hangs still, and the table's wrench on
    the probe (forces and moments about its centre) to 1e-4 at rest in contact; none before
    the first step; the sensor model (delay) as on PyBullet."""
    free = MujocoArmWorld(panda, None, friction=False)
    np.testing.assert_array_equal(free.read_sensor().wrench, np.zeros(6))
    for _ in range(200):
        free.step(panda.compute(*free.read_state()).gravity)
    assert np.abs(free.read_sensor().wrench).max() < 1e-9
    world = MujocoArmWorld(panda, _table_at_probe(panda), friction=False)
    _press(world, panda, 10.0, 1.0, 2.0)
    truth = world.contact_wrench()
    assert truth[2] == pytest.approx(10.0, abs=0.01) and truth[0] == pytest.approx(-1.0, abs=0.01)
    np.testing.assert_allclose(world.read_sensor().wrench, truth, atol=1e-4)
    probe = world.scene.probe_body  # MuJoCo's sum on the probe body is its contact list's
    listed = sum(force for body, force, _, _ in world._contacts() if body == probe)
    np.testing.assert_allclose(world.table_contact()[0], listed, rtol=1e-12, atol=1e-12)
    delayed = MujocoArmWorld(panda, None, sensor=WrenchSensor(1e-3, 6, delay=2e-3))
    tared = []
    for _ in range(5):
        delayed.step(np.zeros(panda.nv))  # falling: the probe's inertia is sensed
        tared.append(delayed._tared_wrench)
    assert np.abs(tared[-3]).max() > 0.01
    np.testing.assert_array_equal(delayed.read_sensor().wrench, tared[-3])  # 2 samples back


def test_a_payload_is_sensed_as_its_weight(panda):
    world = MujocoArmWorld(panda, None, friction=False, payload_mass=0.5)
    readings = []
    for _ in range(1000):  # a critically damped computed-torque hold (10 rad/s), no payload
        q, v = world.read_state()
        dynamics = panda.compute(q, v)
        world.step(dynamics.gravity + dynamics.mass_matrix @ (100.0 * (panda.home - q) - 20 * v))
        readings.append(world.read_sensor().wrench[2])
    assert np.mean(readings[500:]) == pytest.approx(-0.5 * 9.81, abs=0.02)


def test_other_links_on_the_table_are_named(tmp_path):
    """The probe mounted 9 cm below the hand, inside the fingers' reach (they end 11.3 cm
    below it, 8 mm below the probe), the table 1 cm below the probe: a 10 N push lands the
    fingers, which carry it and are named; the probe touches nothing."""
    from unified_ic.data import data_folder

    text = (data_folder("robots") / "panda.toml").read_text()
    path = tmp_path / "short_probe.toml"
    path.write_text(text.replace("position = [0.0, 0.0, 0.20]", "position = [0.0, 0.0, 0.09]"))
    robot = load_robot(str(path))
    table = _table_at_probe(robot)
    table = Table(height=table.height - 0.01, center=table.center, size=table.size)
    world = MujocoArmWorld(robot, table, friction=False)
    _press(world, robot, 10.0, 0.0, 1.0)
    force, _, others = world.table_contact()
    assert others and all("finger" in name for name in others), others
    assert sum(others.values()) == pytest.approx(10.0, abs=0.5) and np.all(force == 0.0)


def test_bad_mujoco_settings_and_a_urdf_mujoco_cannot_load(panda, tmp_path):
    with pytest.raises(InvalidParameterError, match="contact_impedance"):
        MujocoArmWorld(panda, None, contact_impedance=1.0)
    with pytest.raises(InvalidParameterError, match="gui"):
        MujocoArmWorld(panda, None, gui=True)
    with pytest.raises(UnknownNameError, match="available are mujoco, pybullet"):
        engine("bullet")
    assert engine_names() == ("pybullet", "mujoco")
    assert type(arm_world("mujoco", panda)).engine == "mujoco"
    robot = _robot_with_a_broken_mesh(tmp_path)
    with pytest.raises(MujocoLoadError, match=r"arm\.urdf: MuJoCo cannot read mesh .*broken\.dae"):
        MujocoArmWorld(robot, None)
    robot = _robot_with_a_broken_mesh(tmp_path, ".stl")
    with pytest.raises(MujocoLoadError, match=r"arm\.urdf: MuJoCo cannot load this URDF \(.*STL"):
        MujocoArmWorld(robot, None)


def _robot_with_a_broken_mesh(folder, suffix=".dae"):
    """The Panda with a URDF of its own whose hand collides through a mesh file that is not
    one (Pinocchio loads the URDF; a COLLADA file MuJoCo cannot read and trimesh cannot
    convert, or an STL file MuJoCo cannot read)."""
    import xml.etree.ElementTree as ET

    from unified_ic.data import data_folder
    from unified_ic.robots.urdf import package_share, source_urdf

    panda = load_robot("panda")
    root = ET.parse(source_urdf(panda.settings)).getroot()
    broken = folder / f"broken{suffix}"
    broken.write_text("<COLLADA>not a mesh</COLLADA>" if suffix == ".dae" else "solid nothing\n")
    for link in root.iter("link"):
        if link.get("name") == "panda_hand":
            link.find("collision/geometry/mesh").set("filename", str(broken))
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if name.startswith("package://"):
            mesh.set("filename", str(package_share("example-robot-data") / name[10:]))
    (folder / "arm.urdf").write_text(ET.tostring(root, encoding="unicode"))
    text = (data_folder("robots") / "panda.toml").read_text()
    text = text.replace('package = "example-robot-data"\n', "").replace(
        'file = "robots/panda_description/urdf/panda.urdf"', f'path = "{folder / "arm.urdf"}"'
    )
    (folder / "broken.toml").write_text(text.replace('name = "panda"', 'name = "broken"'))
    return load_robot(str(folder / "broken.toml"))


def test_the_realisation_checks_its_numbers():
    with pytest.raises(InvalidParameterError, match="inverse_weight"):
        ContactRealisation(5e4, 10.0, 0.5, 0.0)
    realised = ContactRealisation(5e4, 10.0, 0.5, 0.5, impedance=0.5, impratio=10.0, dt=1e-3)
    assert realised.added_mass == pytest.approx(2.0)  # d / ((1 - d) A)
    assert realised.friction_damping == pytest.approx(10.0 * 2.0 / 1e-3)
    assert realised.solreffriction == (0.0, -500.0)


def test_a_reused_mujoco_world_runs_the_same_run_to_the_bit(quick_press):
    from unified_ic.scenarios.build import WorldCache, build_scenario

    spec = load_scenario(quick_press, ["world.engine=mujoco"])
    cache = WorldCache()
    try:
        setups = [build_scenario(spec, cache=cache) for _ in range(2)]
        assert setups[0].world is setups[1].world  # the second build reuses the first's
        runs = [run_scenario(spec, setup=setup) for setup in setups]
    finally:
        cache.close()
    first, second = (run.log for run in runs)
    assert first["f_contact_true"][-1, 2] > 5.0 and second["f_contact_true"][0, 2] == 0.0
    for name in ("f_contact_true", "wrench_measured", "tau", "q"):
        np.testing.assert_array_equal(first[name], second[name])
    assert runs[0].summary["engine"] == "mujoco"


def test_the_press_on_mujoco_presses_pybullet_s_force_without_joint_friction(quick_press):
    """The 3 s press without joint friction (PyBullet's hard Coulomb friction and MuJoCo's
    frictionloss differ): both engines realise the same spring and damper, so the hybrid
    presses the same force. Measured: 11.7966 N and 11.7970 N (4e-4 N apart); bound 0.01 N,
    a fifth of the ringing (std 0.05 N) that the window still holds after the approach,
    which the engines' contact integrations damp slightly differently."""
    runs = {
        name: run_scenario(load_scenario(quick_press, [f"world.engine={name}",
                                                       "robot.friction_scale=0"]))
        for name in engine_names()
    }  # fmt: skip
    for result in runs.values():
        assert result.summary["stable"] and not result.summary["other_contacts"]
    forces = {name: result.summary["contact_force_mean_N"] for name, result in runs.items()}
    assert forces["mujoco"] > 11.0
    assert forces["mujoco"] == pytest.approx(forces["pybullet"], abs=0.01)
    assert runs["mujoco"].summary["engine"] == "mujoco"


@pytest.mark.slow
def test_table_press_on_both_engines_agrees_in_steady_contact():
    """The whole table_press without joint friction: 11.79750 N on PyBullet and 11.79748 N on
    MuJoCo (2e-5 N apart; bound 1e-3 N: at steady state both are k * depth and the
    controller's equilibrium sets the depth)."""
    forces = [
        run_scenario(
            load_scenario("table_press", [f"world.engine={name}", "robot.friction_scale=0"])
        ).summary["contact_force_mean_N"]
        for name in engine_names()
    ]
    assert forces[0] == pytest.approx(forces[1], abs=1e-3)


# -- the command line ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--engine", "bullet"], "argument --engine: invalid choice: 'bullet' (choose from "
                                 "'pybullet', 'mujoco')"),
        (["--set", "world.engine=bullet"], "unknown world.engine 'bullet': available are mujoco, "
                                           "pybullet"),
        (["--set", "world.mujoco.impratio=10"], 'world.mujoco.impratio = 10 is not allowed: '
                                                'expected world.engine = "mujoco"'),
        (["--engine", "mujoco", "--set", "world.pybullet.solver_residual=1e-6"],
         "world.pybullet.solver_residual"),
        (["--engine", "mujoco", "--set", "world.mujoco.contact_impedance=1"],
         "world.mujoco.contact_impedance = 1 is not allowed: expected 0.0001 <= value <= 0.9999"),
    ],
)  # fmt: skip
def test_a_bad_engine_or_engine_setting_exits_2_in_one_line(tmp_path, capsys, args, fragment):
    from unified_ic.cli import main

    out = tmp_path / "out"
    assert main(["run", "--quiet", "--out", str(out), *args]) == 2
    error = capsys.readouterr().err
    assert fragment in error and error.count("\n") == 1, error
    assert not out.exists()


def test_a_robot_whose_urdf_mujoco_cannot_load_exits_2_naming_the_file(tmp_path, capsys):
    from unified_ic.cli import main

    _robot_with_a_broken_mesh(tmp_path)
    out = tmp_path / "out"
    robot = str(tmp_path / "broken.toml")
    assert main(["run", "--quiet", "--engine", "mujoco", "--robot", robot, "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and f"{tmp_path / 'arm.urdf'}: MuJoCo cannot read mesh" in error
    assert "broken.dae" in error and not out.exists()


def test_the_engine_option_is_the_world_engine_override_of_run_compare_and_sweep():
    from unified_ic.cli import build_parser
    from unified_ic.cli.scenario_commands import scenario_overrides

    parser = build_parser()
    for argv in (
        ["run", "--engine", "mujoco"],
        ["compare", "--engine", "mujoco"],
        ["sweep", "table_press", "--engine", "mujoco", "--grid", "controller.n=0.5", "--out", "x"],
    ):
        assert "world.engine=mujoco" in scenario_overrides(parser.parse_args(argv)), argv
    assert not any("engine" in item for item in scenario_overrides(parser.parse_args(["run"])))


@pytest.mark.slow
def test_run_on_mujoco_records_the_engine_and_writes_the_same_log(tmp_path, capsys, quick_press):
    from unified_ic.cli import main

    logs = {}
    for name in engine_names():
        out = tmp_path / name
        assert main(["run", quick_press, "--engine", name, "--quiet", "--out", str(out)]) == 0
        assert ("with hybrid (on MuJoCo):" in capsys.readouterr().out) == (name == "mujoco")
        assert json.loads((out / "summary.json").read_text())["engine"] == name
        logs[name] = np.load(out / "log.npz")
    assert logs["mujoco"].files == logs["pybullet"].files  # the log does not know the engine
    assert logs["mujoco"]["q"].shape == logs["pybullet"]["q"].shape


def test_robots_check_on_mujoco_reports_both_tables(capsys):
    from unified_ic.cli import main

    assert main(["robots", "--check", "panda", "--engine", "mujoco"]) == 0
    out = capsys.readouterr().out
    assert "MuJoCo vs Pinocchio near home" in out
    assert "the probe feels 3000 N/m on a 3000 N/m table" in out
    assert "the probe feels 50000 N/m on a 5e+04 N/m table" in out
    assert out.rstrip().endswith("ok")
