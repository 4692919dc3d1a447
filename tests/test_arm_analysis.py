"""The linearized arm in contact (unified_ic.scenarios.analysis) against the simulator it
models: one PyBullet step, finite-differenced, against the plant's matrices; the predicted
border against simulated runs on each side; and ``border --scenario``."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from unified_ic.cli import main
from unified_ic.plants._pybullet import pybullet
from unified_ic.scenarios.analysis import (
    ArmContactModel,
    arm_contact_model,
    held_contact,
    simulated_contact,
)
from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import run_scenario

pytestmark = pytest.mark.slow  # each needs the contact posture: a simulated run

QUIET = ["robot.friction_scale=0", "sensor.noise_power=0"]


@pytest.fixture(scope="module")
def admittance():  # the contact posture comes from a simulated run
    spec = load_scenario("table_press", ["controller.kind=admittance", *QUIET])
    return arm_contact_model(spec)


def test_one_simulator_step_is_the_plant_s_linear_map():
    """Finite differences of one PyBullet step in steady contact (impedance holding the probe
    on a 2e4 N/m table, no joint friction), in task coordinates: a task force held over the
    step changes the twist and the table's wrench after it as the implicit-contact plant's
    input matrix B says (normal spring-damper at the end of the step, sticking contact
    point, Lambda's couplings)."""
    stiffness = 2e4
    spec = load_scenario(
        "table_press", ["controller.kind=impedance", *QUIET, f"world.table.stiffness={stiffness}"]
    )
    spec = dataclasses.replace(spec, duration=sum(spec.metrics.contact_window) / 2)
    setup = build_scenario(spec)
    torque = run_scenario(spec, setup=setup).log["tau"][-1]
    world, robot = setup.world, setup.model
    q, v = world.read_state()
    model = arm_contact_model(spec, posture=q)
    _, b = model.system(stiffness)._plant  # (e+, de+, w+) from the held force
    jacobian = robot.compute(q, v).jacobian
    saved = pybullet.saveState(physicsClientId=world.client)  # contacts and friction anchors

    def step(force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pybullet.restoreState(saved, physicsClientId=world.client)
        pybullet.setJointMotorControlArray(
            world.body, world.arm_indices, pybullet.TORQUE_CONTROL,
            forces=(torque + jacobian.T @ force).tolist(), physicsClientId=world.client,
        )  # fmt: skip
        pybullet.stepSimulation(physicsClientId=world.client)
        states = pybullet.getJointStates(
            world.body, world.arm_indices, physicsClientId=world.client
        )
        q_next, v_next = (np.array([s[i] for s in states]) for i in (0, 1))
        return robot.compute(q_next, v_next).jacobian @ v_next, world.contact_wrench()

    base_twist, base_wrench = step(np.zeros(6))
    assert base_wrench[2] > 5.0  # in contact
    for i in range(6):
        size = 0.5 if i < 3 else 0.05  # N, N m: small against the 11 N contact
        twist, wrench = step(size * np.eye(6)[i])
        predicted = b[:, i] * size
        for simulated, expected, tolerance in (
            (twist - base_twist, predicted[6:12], 0.05),
            (wrench - base_wrench, predicted[12:], 0.01),
        ):
            error = np.linalg.norm(simulated - expected)
            assert error <= tolerance * np.linalg.norm(expected), (i, simulated, expected)
    world.close()


def test_the_simulated_contact_decays_below_the_predicted_border_and_grows_above(admittance):
    """Admittance on table_press without joint friction: 10 % below the predicted border the
    contact's ringing dies out, 10 % above it grows, as the predicted rates say, and the
    verdict says so."""
    border = admittance.borders(1e3, 1e5).first_unstable_ke
    assert border is not None and 6e3 < border < 1e4  # the 5.6 Hz contact mode
    held = held_contact(admittance.spec, approach=4.0, hold=6.0)
    for factor in (0.9, 1.1):
        stiffness = factor * border
        predicted = np.log(admittance.spectral_radius(stiffness)) / admittance.spec.dt
        simulated, state = simulated_contact(dataclasses.replace(held, table_stiffness=stiffness))
        assert (predicted > 0) == (factor > 1) and (simulated > 0) == (factor > 1)
        assert (state == "oscillating") == (factor > 1), state


@pytest.mark.parametrize(("n", "stiffness"), [(1.0, 7e4), (0.9, 3e5)])
def test_the_handover_is_in_the_arm_s_prediction(admittance, n, stiffness):
    """The hybrid's handover at the switch back changes where it is stable, and the analysis
    says so: at these stiffnesses the paper's law (no handover) is predicted unstable and the
    default 15 ms handover stable, and the held contacts simulated without joint friction
    oscillate and settle as predicted."""
    spec = load_scenario("table_press", ["controller.kind=hybrid", f"controller.n={n}", *QUIET])
    assert spec.controller.handover_time == 0.015  # the default
    for handover, stable in ((0.0, False), (0.015, True)):
        case = dataclasses.replace(
            spec, controller=dataclasses.replace(spec.controller, handover_time=handover)
        )
        model = arm_contact_model(case, posture=admittance.posture)
        assert (model.spectral_radius(stiffness) < 1.0) == stable, handover
        held = held_contact(case, approach=4.0, hold=6.0)
        _, state = simulated_contact(dataclasses.replace(held, table_stiffness=stiffness))
        assert state == ("stable" if stable else "oscillating"), (handover, state)


def test_border_with_a_scenario_reports_json(capsys):
    args = ["border", "--scenario", "table_press", "--controller", "hybrid", "--n", "0.9"]
    assert main([*args, "--set", "robot.friction_scale=0", "--ke-min", "1e4", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["controller"] == "hybrid" and result["n"] == 0.9
    assert 1e5 < result["first_unstable_ke"] < 2e5
    assert len(result["posture_rad"]) == 7 and np.array(result["task_inertia"]).shape == (6, 6)
    assert result["sticking_contact"] is True and result["sensor_delay_samples"] == 2


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scenario", "nope"], "unknown scenario 'nope'"),
        (["--scenario", "varying_stiffness"], "controller = 'adaptive' is not allowed"),
        (["--scenario", "table_press", "--m", "2"], "--m: 2 is not allowed with --scenario"),
        (["--scenario", "table_press", "--analysis", "continuous"], "sampled analysis only"),
        (["--scenario", "table_press", "--controller", "admittance", "--n", "0.5"], "--n: 0.5"),
        (["--controller", "admittance"], "not allowed without --scenario"),
        (["--robot", "ur5"], "--robot: 'ur5' is not allowed without --scenario"),
        (["--set", "controller.n=0.9"], "--set: 'controller.n=0.9' is not allowed without"),
    ],
)
def test_border_with_a_scenario_refuses_bad_input(capsys, args, message):
    assert main(["border", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_the_verdict_calls_the_arm_s_contact_ringing_oscillating():
    """Admittance on table_press at 7e3 N/m (joint friction on, below its frictionless
    border): the 5-6 Hz contact mode rings at about 12 N peak to peak on a 10 N contact,
    which the 50 ms chatter measure does not see; the verdict is oscillating."""
    from unified_ic.scenarios.metrics import verdict

    spec = load_scenario(
        "table_press", ["controller.kind=admittance", "world.table.stiffness=7000"]
    )
    summary = run_scenario(spec).summary
    assert summary["contact_force_chatter"] is False
    assert summary["contact_ringing_end_ptp_N"] > 0.5 * summary["contact_force_mean_N"]
    assert summary["contact_decay_rate_per_s"] > -0.5  # it holds: no settling
    assert verdict(summary) == "oscillating" and summary["stable"] is False


def test_the_arm_s_map_is_its_per_point_radius_and_reports_progress(admittance):
    """The map's spectral radius at each (n, k_e) is the hybrid's period radius, sticking
    invariants left out, and it reports one step per stiffness."""

    def hybrid(n: float) -> ArmContactModel:  # its own linearization and handover
        controller = dataclasses.replace(admittance.spec.controller, kind="hybrid", n=n)
        spec = dataclasses.replace(admittance.spec, controller=controller)
        return arm_contact_model(spec, posture=admittance.posture)

    calls = []
    ns, stiffnesses = np.array([0.5, 0.9]), np.array([5e3, 1e5, 2e5])
    smap = hybrid(0.5).stability_map(ns, stiffnesses, np.array([0.02]), progress=calls.append)
    assert calls == [1, 1, 1]
    for j, n in enumerate(ns):
        for k, stiffness in enumerate(stiffnesses):
            expected = hybrid(n).spectral_radius(stiffness)
            assert smap.spectral_radius[0, j, k] == pytest.approx(expected, rel=1e-12)
    # n = 0.9 at delta = 20 ms: stable at 1e5, unstable at 2e5 (its border is about 1.45e5)
    assert smap.stable[0, 1].tolist() == [True, True, False]
    assert 7e3 < smap.admittance_limit < 9e3
