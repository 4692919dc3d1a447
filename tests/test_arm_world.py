"""The Panda in PyBullet: agreement with Pinocchio, friction, contact stiffness, sensor."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pybullet
import pytest

from unified_ic.exceptions import InvalidParameterError
from unified_ic.models import load_robot
from unified_ic.plants import SurfacePatch, Table, WrenchSensor
from unified_ic.plants.arm_world import ArmTableWorld, SimulatorError
from unified_ic.plants.calibration import measure_probe_stiffness

# the probe hangs at z = 0.390 m at home: a table top 3 mm below its lowest point
TABLE_HEIGHT = 0.372


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture
def free_world(panda):
    world = ArmTableWorld(panda, None, friction=False)
    yield world
    world.close()


def test_mass_matrix_and_gravity_agree_with_pinocchio(panda, free_world, rng):
    data = panda.model.createData()
    for _ in range(10):
        q = panda.lower_limits + (panda.upper_limits - panda.lower_limits) * rng.uniform(size=7)
        bullet_mass = np.array(
            pybullet.calculateMassMatrix(
                free_world.body, q.tolist(), physicsClientId=free_world.client
            )
        )
        bullet_gravity = np.array(
            pybullet.calculateInverseDynamics(
                free_world.body,
                q.tolist(),
                [0.0] * 7,
                [0.0] * 7,
                physicsClientId=free_world.client,
            )
        )
        mass = pin.crba(panda.model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(panda.model, data, q)
        assert np.abs(bullet_mass - mass).max() <= 1e-8 * np.abs(mass).max()
        assert np.abs(bullet_gravity - gravity).max() <= 1e-8 * np.abs(gravity).max()


def test_one_step_without_friction_matches_aba(panda, free_world, rng):
    for _ in range(5):
        q = panda.home + 0.2 * rng.normal(size=7)
        v = rng.normal(size=7)
        for index, (angle, rate) in enumerate(zip(q, v, strict=True)):
            pybullet.resetJointState(free_world.body, free_world.arm_indices[index], angle, rate,
                                     physicsClientId=free_world.client)  # fmt: skip
        free_world._read(stepped=False)
        torque = 5.0 * rng.normal(size=7)
        free_world.step(torque)
        _, v_next = free_world.read_state()
        expected = pin.aba(panda.model, panda.model.createData(), q, v, torque)
        np.testing.assert_allclose((v_next - v) / free_world.dt, expected, rtol=1e-9, atol=1e-8)


@pytest.mark.parametrize("friction", [False, True])
def test_gravity_compensated_arm_stays_put(panda, friction):
    world = ArmTableWorld(panda, None, friction=friction)
    for _ in range(1000):
        q, v = world.read_state()
        world.step(panda.compute(q, v).gravity)
    q, v = world.read_state()
    assert np.abs(q - panda.home).max() < 1e-6
    assert np.abs(v).max() < 1e-5
    world.close()


def test_coulomb_friction_holds_below_and_slips_above(panda):
    world = ArmTableWorld(panda, None)
    joint, level = 3, panda.settings.coulomb_friction[3]
    for extra, moves in ((0.8 * level, False), (level + 1.0, True)):
        world.reset()
        for _ in range(300):
            q, v = world.read_state()
            torque = panda.compute(q, v).gravity
            torque[joint] += extra
            world.step(torque)
        moved = abs(world.read_state()[0][joint] - panda.home[joint])
        assert (moved > 1e-3) == moves, (extra, moved)
    world.close()


@pytest.mark.parametrize(
    ("stiffness", "forces"), [(300.0, (1, 2, 4)), (3e3, (2, 5, 10)), (5e4, (5, 10, 20))]
)
def test_probe_feels_the_stiffness_that_is_set(panda, stiffness, forces):
    world = ArmTableWorld(panda, Table(height=TABLE_HEIGHT, stiffness=stiffness), friction=False)
    result = measure_probe_stiffness(world, forces)
    assert result.stiffness == pytest.approx(stiffness, rel=0.05)
    assert world.other_contacts() == {}  # only the probe touches the table
    # the wrist sensor reads the contact force at rest
    np.testing.assert_allclose(result.sensor_forces, result.forces, atol=1e-3)
    world.close()


@pytest.mark.slow
def test_patch_has_its_own_stiffness(panda):
    table = Table(
        height=TABLE_HEIGHT, stiffness=5e4,
        patches=(SurfacePatch("pad", center=(0.30, 0.0), size=(0.1, 0.1), stiffness=2e3),),
    )  # fmt: skip
    world = ArmTableWorld(panda, table, friction=False)
    assert measure_probe_stiffness(world, (2, 4, 8)).stiffness == pytest.approx(2e3, rel=0.05)
    world.close()
    off_pad = ArmTableWorld(
        panda, Table(height=TABLE_HEIGHT, stiffness=5e4, patches=(
            SurfacePatch("pad", center=(0.60, 0.0), size=(0.1, 0.1), stiffness=2e3),)),
        friction=False,
    )  # fmt: skip
    assert measure_probe_stiffness(off_pad, (2, 4, 8)).stiffness == pytest.approx(5e4, rel=0.05)
    off_pad.close()


def test_sensor_model_applies_delay_noise_and_payload(panda):
    sensor = WrenchSensor(1e-3, 6, delay=2e-3, noise_power=1e-4, seed=3)
    world = ArmTableWorld(panda, None, sensor=sensor, friction=False, payload_mass=0.5)
    readings = []
    for _ in range(1000):
        q, v = world.read_state()
        # gravity compensation without the payload, and a critically damped computed-torque
        # hold (10 rad/s) that brings the arm to rest
        dynamics = panda.compute(q, v)
        hold = dynamics.mass_matrix @ (100.0 * (panda.home - q) - 20.0 * v)
        world.step(dynamics.gravity + hold)
        readings.append(world.read_sensor().wrench)
    readings = np.array(readings)
    # the unmodelled payload appears as a downward force of its weight (it is not tared)
    assert readings[500:, 2].mean() == pytest.approx(-0.5 * 9.81, abs=0.02)
    assert readings[500:, 0].std() == pytest.approx(np.sqrt(1e-4 / 1e-3), rel=0.15)
    world.close()


def test_the_sensor_reads_zero_before_the_first_step(panda):
    world = ArmTableWorld(panda, Table(height=TABLE_HEIGHT))
    np.testing.assert_array_equal(world.read_sensor().wrench, np.zeros(6))
    world.close()


def test_bad_world_settings_raise(panda):
    with pytest.raises(InvalidParameterError, match=r"table\.stiffness"):
        Table(stiffness=-1.0)
    with pytest.raises(InvalidParameterError, match=r"table\.lateral_friction"):
        Table(lateral_friction=-0.1)
    with pytest.raises(InvalidParameterError, match="patch pad"):
        Table(patches=(SurfacePatch("pad", center=(1.5, 0.0), size=(0.1, 0.1), stiffness=1e3),))
    with pytest.raises(InvalidParameterError, match="patch b"):
        Table(patches=(SurfacePatch("a", (0.5, 0.0), (0.2, 0.2), 1e3),
                       SurfacePatch("b", (0.55, 0.0), (0.2, 0.2), 1e3)))  # fmt: skip
    with pytest.raises(InvalidParameterError, match="stiffness"):
        SurfacePatch("pad", (0.5, 0.0), (0.1, 0.1), stiffness=0.0)
    with pytest.raises(InvalidParameterError, match="friction_scale"):
        ArmTableWorld(panda, None, friction_scale=-1.0)
    with pytest.raises(InvalidParameterError, match="payload_mass"):
        ArmTableWorld(panda, None, payload_mass=-0.1)
    with pytest.raises(InvalidParameterError, match="command"):
        world = ArmTableWorld(panda, None)
        world.step(np.full(7, np.nan))


def test_gui_without_display_is_a_clear_error(panda, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(SimulatorError, match="display"):
        ArmTableWorld(panda, None, gui=True)


def test_a_reused_world_reads_no_contact_before_its_first_step():
    """A world reused through the cache goes back to its built state; PyBullet still holds the
    contact points of the last step of the run before, which the first sample must not
    read: the second run's log is the first's, contact force included, to the bit."""
    from unified_ic.scenarios.build import WorldCache, build_scenario
    from unified_ic.scenarios.library import load_scenario
    from unified_ic.scenarios.runner import run_scenario

    spec = load_scenario("table_press", ["duration=3.5", "metrics.contact_window=[3.0, 3.5]"])
    cache = WorldCache()
    try:
        runs = [run_scenario(spec, setup=build_scenario(spec, cache=cache)) for _ in range(2)]
    finally:
        cache.close()
    first, second = (run.log for run in runs)
    assert first["f_contact_true"][-1, 2] > 5.0  # the first run ends in contact
    assert second["f_contact_true"][0, 2] == 0.0
    for name in ("f_contact_true", "f_other", "tau", "q"):
        np.testing.assert_array_equal(first[name], second[name])
    assert runs[0].summary["max_contact_force_N"] == runs[1].summary["max_contact_force_N"]
