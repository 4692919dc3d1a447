"""The sampled analysis of an arm on MuJoCo: its contact plant (the soft constraint of the
step's start, its added mass, its soft sticking), chosen by the engine, against MuJoCo's own
step and against simulated ring-downs; ``border``/``stability-map --engine`` and a sweep's
predicted map on the sweep's engine."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from unified_ic.analysis.contact_plants import ContactPlants, sampled_contact
from unified_ic.analysis.sampled_plants import ImplicitContactPlant, SoftContactPlant
from unified_ic.cli import main
from unified_ic.models import load_robot
from unified_ic.plants.engines import engine, engine_names
from unified_ic.plants.mujoco_world import MujocoArmWorld
from unified_ic.scenarios.analysis import arm_contact_model, held_contact
from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import run_scenario

QUIET = ["robot.friction_scale=0", "sensor.noise_power=0"]


def _implicit(model):
    """``model`` with PyBullet's contact instead of its engine's (to show the difference)."""

    def plants(inertia, stiffness, damping, friction, normal, constraint):
        return ImplicitContactPlant(inertia, stiffness, damping, normal, constraint)

    return dataclasses.replace(model, contact=plants)


def test_the_soft_contact_plant_is_the_explicit_step_with_the_added_mass():
    """One degree of freedom, closed form: the acceleration of the step's start
    (m + m_a) a = F - k e - c de, then semi-implicit Euler; the wrench is m a - F."""
    m, m_a, k, c, dt = 2.0, 0.1, 3e4, 40.0, 1e-3
    plant = SoftContactPlant(np.array([[m]]), k, c, np.array([1.0]), m_a)
    a, b = plant.step_matrices(dt)
    acceleration = np.array([-k, -c, 1.0]) / (m + m_a)  # per (e, de, F)
    rate = np.array([0.0, 1.0, 0.0]) + dt * acceleration
    position = np.array([1.0, 0.0, 0.0]) + dt * rate
    wrench = m * acceleration - np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(np.hstack([a, b]), np.vstack([position, rate, wrench]), rtol=1e-14)
    # PyBullet's implicit contact: a different map (the spring of the step's end)
    implicit = np.hstack(
        ImplicitContactPlant(np.array([[m]]), k, c, np.array([1.0])).step_matrices(dt)
    )
    assert abs(implicit[2, 1] - wrench[1]) > 0.5 * abs(wrench[1])


def test_soft_sticking_is_a_damper_on_the_contact_point_s_velocity():
    """The friction rows with MuJoCo's dead-beat reference (c_t = m_t / dt): over a step the
    sticking contact point is a damper c_t on its velocity at the step's end,
    m (de+ - de) / dt = F - c_t de+, and the table's friction takes the rest of F."""
    m, m_t, dt = 3.0, 50.0, 1e-3
    c_t = m_t / dt
    plant = SoftContactPlant(
        np.eye(2) * m, 1e4, 10.0, np.array([0.0, 1.0]), 0.01, np.array([[1.0, 0.0]]), m_t, c_t
    )
    a, b = plant.step_matrices(dt)
    assert b[2, 0] == pytest.approx(dt / (m + c_t * dt), rel=1e-12)  # de_x+ per F_x
    assert a[2, 2] == pytest.approx(m / (m + c_t * dt), rel=1e-12)  # de_x+ per de_x
    assert b[4, 0] == pytest.approx(-c_t * b[2, 0], rel=1e-12)  # w_x per F_x: -c_t de_x+
    assert a[4, 2] == pytest.approx(-c_t * a[2, 2], rel=1e-12)


def test_each_engine_s_analysis_takes_its_own_contact_plant():
    """The registry names each engine's contact plants; the analysis of a scenario on MuJoCo
    (its world.engine, no option) steps MuJoCo's soft contact, with the added mass and the
    sticking damping of the world's realisation on the probe (and the scenario's MuJoCo
    settings), never PyBullet's implicit one."""
    robot = load_robot("panda")
    assert {engine(name).contact_plants for name in engine_names()} == {
        "unified_ic.analysis.contact_plants:implicit_contact",
        "unified_ic.analysis.contact_plants:soft_contact",
    }
    for settings, impedance in (([], 0.01), (["world.mujoco.contact_impedance=0.2"], 0.2)):
        spec = load_scenario("table_press", [*QUIET, "world.engine=mujoco", *settings])
        model = arm_contact_model(spec, posture=robot.home)
        plant = model.system(3e4).plant
        assert isinstance(plant, SoftContactPlant)
        world = MujocoArmWorld(robot, None, contact_impedance=impedance)
        surface = world.realisation(3e4, model.damping(3e4), spec.table_friction)
        assert plant.added_mass == pytest.approx(surface.added_mass, rel=1e-12)
        assert plant.friction_mass == pytest.approx(surface.friction_mass, rel=1e-12)
        assert plant.friction_damping == pytest.approx(surface.friction_damping, rel=1e-12)
        assert plant.constraint is not None and plant.constraint.shape == (2, 6)
    assert plant.added_mass > 10 * 0.0156  # d = 0.2: a contact mass of 0.4 kg
    spec = load_scenario("table_press", QUIET)
    assert type(arm_contact_model(spec, posture=robot.home).system(3e4).plant) is (
        ImplicitContactPlant
    )
    contact: ContactPlants = sampled_contact(engine("mujoco"), robot, dt=1e-3, payload_mass=0.5)
    heavier = contact(np.eye(6), 1e4, 10.0, 0.5, np.eye(6)[2], None)
    assert isinstance(heavier, SoftContactPlant)
    # a payload on the probe lowers its inverse weight: the same d adds more contact mass
    light = MujocoArmWorld(robot, None).realisation(1e4, 10.0, 0.5)
    assert heavier.added_mass > light.added_mass * 1.01


@pytest.mark.slow
def test_one_mujoco_step_is_the_soft_contact_plant_s_linear_map():
    """Finite differences of one MuJoCo step in steady contact (impedance holding the probe
    on a 2e4 N/m table, no joint friction), in task coordinates: a task force held over the
    step, and a change of the task velocity or of the normal position at its start, change
    the twist and the table's wrench after it as MuJoCo's plant says (the forces of the
    step's start, the added mass, the soft sticking), where PyBullet's implicit plant is
    wrong by far in the damping. (A rotation's friction differs by up to 1.8 %: MuJoCo's
    contact point is half-way into the 0.55 mm penetration, the lever that much shorter than
    the probe's radius the model takes; the borders do not depend on it.)"""
    stiffness = 2e4
    spec = load_scenario(
        "table_press", ["controller.kind=impedance", *QUIET, f"world.table.stiffness={stiffness}",
                        "world.engine=mujoco"],
    )  # fmt: skip
    spec = dataclasses.replace(spec, duration=sum(spec.metrics.contact_window) / 2)
    setup = build_scenario(spec)
    torque = run_scenario(spec, setup=setup).log["tau"][-1]
    world, robot = setup.world, setup.model
    q, v = world.read_state()
    model = arm_contact_model(spec, posture=q)
    a, b = model.system(stiffness)._plant
    implicit_a, _ = _implicit(model).system(stiffness)._plant
    start = robot.compute(q, v)
    task_force = start.dynamically_consistent_inverse.T @ (torque - start.gravity)
    saved = mujoco.MjData(world.model)
    mujoco.mj_copyData(saved, world.model, world.data)

    def step(force=None, position=None, velocity=None):
        """The error and twist after the step, and the wrench of the step; the torque at a
        moved start made so that it commands the same task force (as the controller's)."""
        force = np.zeros(6) if force is None else force
        position = np.zeros(7) if position is None else position
        velocity = np.zeros(7) if velocity is None else velocity
        mujoco.mj_copyData(world.data, world.model, saved)
        world.data.qpos[world.scene.qpos] = q + position
        world.data.qvel[world.scene.dofs] = v + velocity
        moved = robot.compute(q + position, v)
        world.step(
            torque + start.jacobian.T @ force + moved.gravity - start.gravity
            + (moved.jacobian - start.jacobian).T @ task_force
        )  # fmt: skip
        after = robot.compute(*world.read_state())
        error = np.concatenate([after.position, pin.log3(after.rotation @ start.rotation.T)])
        return error, after.task_velocity, world.contact_wrench()

    base = step()
    assert base[2][2] > 5.0  # in contact
    inverse = start.dynamically_consistent_inverse
    columns = [(b[:, i], step(force=0.5 * np.eye(6)[i]), 0.5) for i in range(6)]
    columns += [(a[:, 6 + i], step(velocity=inverse @ np.eye(6)[i] * 1e-3), 1e-3)
                for i in range(6)]  # fmt: skip
    columns.append((a[:, 2], step(position=inverse @ np.eye(6)[2] * 2e-6), 2e-6))
    for predicted, (error, twist, wrench), size in columns:
        simulated = np.concatenate([error - base[0], twist - base[1], wrench - base[2]]) / size
        for rows, tolerance in ((slice(0, 12), 0.03), (slice(12, 18), 0.025)):
            gap = np.linalg.norm(simulated[rows] - predicted[rows])
            assert gap <= tolerance * np.linalg.norm(predicted[rows]) + 1e-4, (predicted, simulated)
    normal_damping = a[14, 8]  # w_z per de_z at the step's start: -c
    assert normal_damping == pytest.approx(-model.damping(stiffness), rel=0.01)
    assert abs(implicit_a[14, 8] - normal_damping) > 0.5 * abs(normal_damping)


def _ringing(spec, stiffness):
    """The held press at ``stiffness``: its contact force's ringing frequency [Hz] (zero
    crossings of the force less its linear trend), its decay rate [1/s] (the summary's) and
    its verdict."""
    from unified_ic.scenarios.metrics import verdict

    held = held_contact(spec, approach=4.0, hold=6.0)
    held = dataclasses.replace(held, table_stiffness=stiffness)
    result = run_scenario(held)
    t, force = result.log["t"], result.log["f_contact_true"][:, 2]
    window = t >= held.metrics.contact_window[0]
    t, force = t[window], force[window]
    ringing = force - np.polyval(np.polyfit(t, force, 1), t)
    sign = np.signbit(ringing)
    at = np.flatnonzero(sign[1:] != sign[:-1])
    crossings = t[at] - ringing[at] * (t[at + 1] - t[at]) / (ringing[at + 1] - ringing[at])
    frequency = (len(crossings) - 1) / (2 * (crossings[-1] - crossings[0]))
    return frequency, result.summary["contact_decay_rate_per_s"], verdict(result.summary)


def _contact_mode(model, stiffness):
    """The predicted decay rate [1/s] and frequency [Hz] of admittance's oscillating contact
    mode (the largest eigenvalue above 2 Hz of the sample map)."""
    values = np.linalg.eigvals(model.system(stiffness).admittance_step)
    dt = model.spec.dt
    values = values[np.abs(np.angle(values)) > 2 * np.pi * 2.0 * dt]
    value = values[np.argmax(np.abs(values))]
    return np.log(abs(value)) / dt, abs(np.angle(value)) / (2 * np.pi * dt)


@pytest.mark.slow
def test_mujoco_s_ring_down_and_border_are_its_plant_s():
    """Admittance on table_press on MuJoCo without joint friction: at 0.8 of the predicted
    border the contact force rings down at the predicted frequency (to 0.3 %) and rate (to
    0.2 /s), which PyBullet's plant misses; 5 % above it, where PyBullet's plant still
    predicts a stable contact, the simulated press oscillates."""
    spec = load_scenario("table_press", ["controller.kind=admittance", *QUIET,
                                         "world.engine=mujoco"])  # fmt: skip
    model = arm_contact_model(spec)
    border = model.borders(1e3, 1e5).first_unstable_ke
    pybullet_border = _implicit(model).borders(1e3, 1e5).first_unstable_ke
    assert border is not None and pybullet_border is not None
    assert 6e3 < border < pybullet_border / 1.06
    frequency, rate, state = _ringing(spec, 0.8 * border)
    predicted_rate, predicted_frequency = _contact_mode(model, 0.8 * border)
    assert state == "stable" and rate < 0
    assert frequency == pytest.approx(predicted_frequency, rel=3e-3)
    assert rate == pytest.approx(predicted_rate, abs=0.2)
    assert abs(_contact_mode(_implicit(model), 0.8 * border)[0] - rate) > 0.2
    _, rate, state = _ringing(spec, 1.05 * border)
    assert (
        model.spectral_radius(1.05 * border) > 1.0 > _implicit(model).spectral_radius(1.05 * border)
    )
    assert state == "oscillating" and rate > -0.1


@pytest.mark.slow
def test_border_on_mujoco_reports_its_engine(capsys):
    """``border --scenario --engine mujoco``: the hybrid n = 0.9's border of MuJoCo's contact
    (below PyBullet's 1.45e5 N/m), named so."""
    args = ["border", "--scenario", "table_press", "--controller", "hybrid", "--n", "0.9",
            "--engine", "mujoco", "--set", "robot.friction_scale=0", "--ke-min", "1e4"]  # fmt: skip
    assert main([*args, "--json", "--quiet"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["engine"] == "mujoco" and result["controller"] == "hybrid"
    assert 1.2e5 < result["first_unstable_ke"] < 1.4e5
    assert main([*args, "--quiet"]) == 0
    assert "linearized in contact, on MuJoCo): first unstable" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["border", "stability-map"])
def test_engine_without_a_scenario_is_refused(capsys, command):
    extra = ["--delta", "0.02"] if command == "stability-map" else []
    assert main([command, *extra, "--engine", "mujoco"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--engine: 'mujoco' is not allowed without --scenario" in err


def test_an_unknown_engine_is_refused_by_border(capsys):
    assert main(["border", "--scenario", "table_press", "--engine", "bullet"]) == 2
    err = capsys.readouterr().err
    assert "argument --engine: invalid choice: 'bullet' (choose from 'pybullet', 'mujoco')" in err


def test_a_sweep_s_predicted_map_is_of_the_sweep_s_engine(monkeypatch):
    """A sweep on MuJoCo draws the border of MuJoCo's contact (the analysis at the same
    posture; the posture's run replaced by the home here), not PyBullet's."""
    from unified_ic.scenarios import analysis
    from unified_ic.scenarios.library import load_scenario_table
    from unified_ic.scenarios.posture import ContactRun, ContactWindow
    from unified_ic.scenarios.spec import parse_scenario
    from unified_ic.sweep.grid import parse_axis
    from unified_ic.sweep.maps import PredictedMap, predicted_map
    from unified_ic.sweep.results import SweepPlan

    home = load_robot("panda").home
    monkeypatch.setattr(analysis, "contact_run", lambda spec: ContactRun(home, ContactWindow()))
    axes = tuple(parse_axis(a) for a in ("world.table.stiffness=1e5,2e5", "controller.n=0.9"))
    radii = {}
    for name in engine_names():
        table, source = load_scenario_table("table_press", [
            "controller.kind=hybrid", "controller.n=0.9", *QUIET, f"world.engine={name}",
        ])  # fmt: skip
        predicted = predicted_map(SweepPlan("press", source, table, (), axes, (), "0"))
        assert isinstance(predicted, PredictedMap) and predicted.engine == name
        model = arm_contact_model(parse_scenario(table, source), posture=home)
        some = slice(0, None, 8)  # of the 49 stiffnesses
        expected = [model.spectral_radius(k) for k in predicted.stiffnesses[some]]
        np.testing.assert_allclose(predicted.radius[0][some], expected, rtol=1e-10)
        radii[name] = predicted.radius[0]
    assert np.abs(radii["mujoco"] - radii["pybullet"]).max() > 1e-3
