"""The arm controller: torque mapping against forward dynamics, saturation, singularities;
and the controllers on the simulated Panda: contact force, switch continuity, saturation."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from unified_ic.controllers import (
    IMPEDANCE,
    AdmittanceController,
    ImpedanceController,
    InteractionController,
)
from unified_ic.controllers.arm import ArmController, NullspacePosture, TorqueLimits
from unified_ic.exceptions import DimensionError
from unified_ic.gains import InertiaShapedGains, TargetImpedance
from unified_ic.models import load_robot
from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario
from unified_ic.scenarios.runner import run_scenario
from unified_ic.spaces import PoseSpace
from unified_ic.task import TaskReference, TaskState, WrenchMeasurement

IDEAL = ["robot.friction_scale=0", "sensor.noise_power=0", "sensor.delay=0"]


def test_impedance_in_contact_settles_to_the_force_its_stiffness_predicts():
    """x_0 is d below where the probe touches: K_d and the table act in series,
    F = K_d d k_e / (K_d + k_e) (no friction, exact model)."""
    spec = load_scenario("table_press", [*IDEAL, "controller.kind=impedance"])
    setup = build_scenario(spec)
    result = run_scenario(spec, setup=setup)
    stiffness_d, stiffness_e = spec.controller.impedance_stiffness[2], spec.table_stiffness
    radius = setup.model.settings.tool.radius
    assert setup.world.table is not None
    depth = setup.world.table.height + radius - result.log["x0"][-2000, 2]  # about 15 mm
    expected = stiffness_d * depth * stiffness_e / (stiffness_d + stiffness_e)
    assert result.summary["contact_force_mean_N"] == pytest.approx(expected, rel=1e-3)
    assert result.summary["contact_force_std_N"] < 0.01 * expected
    # and the probe is where the series springs put it
    t = result.log["t"]
    penetration = result.log["penetration"][(t > 5.0) & (t < 6.5)].mean()
    assert penetration == pytest.approx(expected / stiffness_e, rel=0.02)


def test_torque_is_continuous_at_switches_against_a_naive_reset():
    """Without the torque-rate limit (which would cap both): with the paper's reset the largest
    torque jump at a switch in contact (at the impact) is 0.2 N m, the median none; the naive
    reset x_d = x jumps by several N m at every switch."""
    overrides = [*IDEAL, "controller.limits.torque_rate=false", "controller.n=0.5"]
    jumps = {}
    for reset_map in ("continuous", "position"):
        log = run_scenario(
            load_scenario("table_press", [*overrides, f"controller.reset_map={reset_map}"])
        ).log
        steps = np.abs(np.diff(log["tau"], axis=0)).max(axis=1)
        switches = np.flatnonzero(log["switched"][1:]) + 1
        in_contact = log["f_contact_true"][switches, 2] > 1.0
        jumps[reset_map] = steps[switches - 1][in_contact]
        jumps[reset_map + " median"] = np.median(steps)
        # tau(k+1) - tau(k): the reset matches the force at the switch by construction; the
        # step one sample later shows that its rate continues too
        later = switches[switches < len(steps)]
        jumps[reset_map + " after"] = steps[later][log["f_contact_true"][later, 2] > 1.0]
    assert jumps["continuous"].max() < 0.25
    assert jumps["continuous after"].max() < 0.5
    assert np.median(jumps["continuous after"]) < 0.01
    assert jumps["continuous"].max() < 0.05 * np.median(jumps["position"])
    assert np.median(jumps["continuous"]) < 1e-3 * np.median(jumps["position"])
    assert np.median(jumps["position"]) > 3.0


@pytest.mark.slow
@pytest.mark.parametrize("controller", [["controller.n=0.9"], ["controller.kind=adaptive"]])
def test_the_default_handover_keeps_every_torque_step_within_a_franka_s_rate(controller):
    """table_press as shipped (friction, noise, delay): with the paper's switch back the
    torque jumps by 4.8 (adaptive) and 8.9 N m (n = 0.9) at its largest; with the default
    15 ms handover no step of the whole run (before saturation) exceeds 1 N m, the Panda's
    1000 N m/s at 1 kHz, and the contact is still stable."""
    summaries = {
        handover: run_scenario(
            load_scenario("table_press", [*controller, f"controller.handover_time={handover}"])
        ).summary
        for handover in (0.0, 0.015)
    }
    assert summaries[0.0]["max_torque_jump_back_Nm"] > 4.0
    handed = summaries[0.015]
    assert handed["max_torque_step_Nm"] <= 1.0 and handed["stable"] is True
    assert handed["saturated_fraction"] == 0.0  # the rate limit never had to act


def test_saturation_holds_the_torque_and_its_rate():
    # the paper's switch back (no handover) jumps by several N m: the rate limit acts
    spec = load_scenario("table_press", ["controller.n=0.9", "controller.handover_time=0"])
    log = run_scenario(spec).log
    limits = np.array([87.0, 87, 87, 87, 12, 12, 12])
    assert np.all(np.abs(log["tau"]) <= limits + 1e-9)
    assert np.all(np.abs(np.diff(log["tau"], axis=0)) <= 1000.0 * spec.dt + 1e-9)
    assert log["saturated"].any()  # the limits were active in this run
    assert np.abs(log["tau_raw"]).max() >= np.abs(log["tau"]).max()


def test_a_diverging_run_is_stopped_and_its_log_kept():
    result = run_scenario(load_scenario("table_press", ["controller.kind=admittance"]))
    assert result.diverged and not result.summary["stable"]
    assert result.summary["diverged_at_s"] < 8.0
    assert len(result.log["t"]) < 8001 and np.all(np.isfinite(result.log["q"]))
    # admittance was accurate in free motion before the contact
    assert result.summary["free_steady_state_error_m"] < 5e-4


# --- torque saturation: exact values --------------------------------------------------------


def test_torque_limits_clip_the_magnitude():
    limits = TorqueLimits([87.0, 87.0, 12.0, 12.0])
    raw = np.array([100.0, -87.5, 11.5, -12.0])
    np.testing.assert_array_equal(limits.apply(raw, None, 1e-3), [87.0, -87.0, 11.5, -12.0])
    # without a rate limit the previous torque does not matter
    np.testing.assert_array_equal(limits.apply(raw, np.zeros(4), 1e-3), [87.0, -87.0, 11.5, -12.0])
    unlimited = TorqueLimits(np.full(2, np.inf))
    np.testing.assert_array_equal(unlimited.apply(np.array([1e9, -1e9]), None, 1e-3), [1e9, -1e9])


def test_torque_limits_clip_the_rate():
    dt = 2.0**-10  # 1024 N m/s over dt: steps of exactly 1 N m
    limits = TorqueLimits(np.full(4, np.inf), rate=np.full(4, 1024.0))
    previous = np.array([10.0, 10.0, -3.0, 0.0])
    raw = np.array([12.5, 9.25, -7.0, 0.0])
    np.testing.assert_array_equal(limits.apply(raw, previous, dt), [11.0, 9.25, -4.0, 0.0])
    # a new sample period is used as given (the step is cached per period)
    np.testing.assert_array_equal(limits.apply(raw, previous, 2 * dt), [12.0, 9.25, -5.0, 0.0])
    np.testing.assert_array_equal(limits.apply(raw, previous, dt), [11.0, 9.25, -4.0, 0.0])
    # no previous torque (the first sample): only the magnitude (here none)
    np.testing.assert_array_equal(limits.apply(raw, None, dt), raw)


def test_torque_limits_clip_the_rate_then_the_magnitude():
    dt = 2.0**-10
    limits = TorqueLimits([87.0, 87.0, 12.0, 12.0, 12.0], rate=np.full(5, 1024.0))
    previous = np.array([86.5, 80.0, -11.5, 0.0, 20.0])
    raw = np.array([100.0, 100.0, -20.0, 0.5, 30.0])
    expected = [
        87.0,  # rate allows 87.5, the magnitude 87
        81.0,  # the rate binds first
        -12.0,  # rate allows -12.5, the magnitude -12
        0.5,  # neither
        12.0,  # a previous torque beyond the limit (not one apply made): rate 21, magnitude 12
    ]
    limited = limits.apply(raw, previous, dt)
    np.testing.assert_array_equal(limited, expected)
    assert limited is not raw and raw[0] == 100.0  # the input is left alone


# --- the torque mapping, end to end through Pinocchio's forward dynamics ---------------------


class _FixedForce(InteractionController):
    """A stand-in interaction controller that commands a given task force."""

    def __init__(self, force, dt: float = 1e-3) -> None:
        super().__init__(dt, 6)
        self.force = np.asarray(force, dtype=float)
        self.mode, self.duty_cycle = IMPEDANCE, 0.0

    def reset(self) -> None:
        pass

    def step(self, t, state, reference, measurement):
        return self.force.copy()


def _bare(panda, law, **parts):
    """The arm controller with only the parts a test names (no posture, limits or monitor)."""
    parts = {"nullspace": None, "limits": None, "monitor": None, **parts}
    return ArmController(panda, law, **parts)


_NO_WRENCH = WrenchMeasurement(np.zeros(6))
_SPACE = PoseSpace()


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _regular_state(panda, rng):
    low, high = panda.lower_limits, panda.upper_limits
    for _ in range(100):
        q = low + (high - low) * rng.uniform(0.1, 0.9, panda.nq)
        if not panda.compute(q, np.zeros(7)).inertia_bounded:
            return q, 0.5 * rng.normal(size=panda.nv)
    raise AssertionError("no regular posture in 100 draws")


def _reference_at(panda, q, offset=None, velocity=None, acceleration=None):
    """The reference pose ``offset`` (translation, rotation vector) from the task frame at q."""
    pose = panda.compute(q, np.zeros(7)).pose
    zero = np.zeros(6)
    return TaskReference(
        _SPACE.retract(pose, zero if offset is None else offset),
        zero if velocity is None else velocity,
        zero if acceleration is None else acceleration,
    )


def _forward(panda, arm, q, v, reference, wrench_ext):
    """One controller step, then the arm's forward dynamics (ABA) under that torque and the
    external wrench at the task frame: returns (torque, dynamics, task acceleration, task
    force)."""
    sample = arm.sample(0.0, q, v, reference, WrenchMeasurement(wrench_ext))
    torque, d = sample.torque, sample.dynamics
    qdd = pin.aba(panda.model, panda.model.createData(), q, v, torque + d.jacobian.T @ wrench_ext)
    return torque, d, d.jacobian @ qdd + d.jacobian_dot_v, sample.task_force


def test_arm_controller_saturates_and_reports_it(panda):
    """The first sample clips the magnitude only; the next its rate from the first."""
    arm = _bare(
        panda,
        _FixedForce(np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 400.0]),  # a large torque about z
        limits=TorqueLimits(panda.settings.torque_limit, panda.settings.torque_rate_limit),
    )
    q, v = panda.home, np.zeros(7)
    sample = arm.sample(0.0, q, v, _reference_at(panda, q), _NO_WRENCH)
    first, raw = sample.torque, sample.raw_torque
    limit = np.array(panda.settings.torque_limit)
    assert sample.saturated and np.abs(raw).max() > 87.0
    np.testing.assert_array_equal(first, np.clip(raw, -limit, limit))
    arm.controller.force = -arm.controller.force
    sample = arm.sample(1e-3, q, v, _reference_at(panda, q), _NO_WRENCH)
    step = np.array(panda.settings.torque_rate_limit) * 1e-3
    np.testing.assert_array_equal(
        sample.torque, np.clip(sample.raw_torque, first - step, first + step)
    )
    assert sample.saturated


def test_arm_controller_reports_no_saturation_within_the_limits(panda):
    """A small task force stays within the limits: the flag is down, the torque is the raw
    one; with no limits at all the flag stays down too."""
    limits = TorqueLimits(panda.settings.torque_limit, panda.settings.torque_rate_limit)
    q, v = panda.home, np.zeros(7)
    for arm_limits in (limits, None):
        arm = _bare(panda, _FixedForce(np.full(6, 0.1)), limits=arm_limits)
        for k in range(3):
            sample = arm.sample(k * 1e-3, q, v, _reference_at(panda, q), _NO_WRENCH)
            assert not sample.saturated
            np.testing.assert_array_equal(sample.torque, sample.raw_torque)


def test_arm_controller_takes_lists_and_passes_nan_through(panda):
    """q and v as lists give the array result; a nan state gives non-finite torques (what
    the runner detects as divergence), not an exception."""
    limits = TorqueLimits(panda.settings.torque_limit, panda.settings.torque_rate_limit)
    arm = _bare(panda, _FixedForce(np.full(6, 0.1)), limits=limits)
    q, v = panda.home, np.full(7, 0.01)
    reference = _reference_at(panda, q)
    expected = arm.step(0.0, q, v, reference, _NO_WRENCH)
    arm.reset()
    np.testing.assert_array_equal(arm.step(0.0, list(q), tuple(v), reference, _NO_WRENCH), expected)
    broken = q.copy()
    broken[3] = np.nan
    assert np.isnan(panda.compute(broken, v).task_inertia).all()
    assert not np.isfinite(arm.step(1e-3, broken, v, reference, _NO_WRENCH)).all()
    assert not np.isfinite(arm.step(2e-3, q, v, reference, _NO_WRENCH)).all()  # nan previous


def test_torque_limits_broadcast_one_limit_and_refuse_other_sizes():
    limits = TorqueLimits(10.0, 1000.0)
    np.testing.assert_array_equal(limits.apply(np.full(7, 100.0), None, 1e-3), np.full(7, 10.0))
    np.testing.assert_array_equal(limits.apply(np.full(3, 100.0), 0.0, 1e-3), np.ones(3))
    with pytest.raises(DimensionError, match=r"torque has shape \(7,\): expected \(3,\)"):
        TorqueLimits([1.0, 2.0, 3.0]).apply(np.ones(7), None, 1e-3)


def test_torque_mapping_gives_the_task_dynamics_the_laws_assume(panda, rng):
    """tau = J^T (F - Lambda dJ v) + C v + g + N tau_0 makes the arm's task obey
    Lambda xdd = F + F_ext (xdd = J qdd + dJ v from ABA), with a velocity and a posture torque;
    N tau_0 leaves xdd alone and exerts no task force (Lambda J M^-1 N tau_0 = 0)."""
    posture = NullspacePosture(panda.home, stiffness=20.0, damping=2.0)
    for _ in range(5):
        q, v = _regular_state(panda, rng)
        force, wrench = 10.0 * rng.normal(size=6), 5.0 * rng.normal(size=6)
        with_posture = _bare(panda, _FixedForce(force), nullspace=posture)
        without = _bare(panda, _FixedForce(force))
        reference = _reference_at(panda, q)
        torque, d, xdd, _ = _forward(panda, with_posture, q, v, reference, wrench)
        plain_torque, _, plain_xdd, _ = _forward(panda, without, q, v, reference, wrench)
        scale = np.abs(force + wrench).max()
        np.testing.assert_allclose(d.task_inertia @ xdd, force + wrench, atol=1e-9 * scale)
        np.testing.assert_allclose(xdd, plain_xdd, atol=1e-9 * np.abs(xdd).max())
        nullspace_torque = torque - plain_torque
        tau0 = posture.torque(q, v)
        assert np.linalg.norm(tau0) > 1.0  # a posture torque that matters
        np.testing.assert_allclose(nullspace_torque, d.nullspace_projector @ tau0, atol=1e-9)
        task_force = d.task_inertia @ d.jacobian @ d.mass_matrix_inverse @ nullspace_torque
        np.testing.assert_allclose(task_force, 0.0, atol=1e-9 * np.linalg.norm(tau0))


@pytest.mark.parametrize("fixed", [False, True], ids=["model inertia", "fixed inertia"])
def test_impedance_closes_the_desired_impedance(panda, rng, fixed):
    """M_d (xdd - xdd_0) + D_d de + K_d e = F_ext on the arm, for an error, a moving reference
    and an external wrench: with M_d = Lambda (no force measurement needed) and with a fixed
    M_d (force feedback, ideal sensor)."""
    inertia = np.diag([2.0, 3.0, 2.5, 0.1, 0.2, 0.15]) if fixed else None
    stiffness = np.diag([800.0, 600.0, 900.0, 30.0, 20.0, 40.0])
    damping = np.diag([60.0, 50.0, 70.0, 2.0, 1.5, 3.0])
    law = ImpedanceController(TargetImpedance(inertia, damping, stiffness), 1e-3, _SPACE)
    arm = _bare(panda, law, nullspace=NullspacePosture(panda.home, 20.0, 2.0))
    for _ in range(5):
        q, v = _regular_state(panda, rng)
        offset = np.r_[0.01 * rng.normal(size=3), 0.05 * rng.normal(size=3)]
        reference = _reference_at(panda, q, offset, rng.normal(size=6), rng.normal(size=6))
        wrench = 5.0 * rng.normal(size=6)
        _, d, xdd, _ = _forward(panda, arm, q, v, reference, wrench)
        error = _SPACE.difference(d.pose, reference.position)
        error_rate = d.jacobian @ v - reference.velocity
        desired_inertia = d.task_inertia if inertia is None else inertia
        residual = (
            desired_inertia @ (xdd - reference.acceleration)
            + damping @ error_rate
            + stiffness @ error
            - wrench
        )
        np.testing.assert_allclose(residual, 0.0, atol=1e-8)
        if inertia is not None:
            assert not np.allclose(d.task_inertia, inertia)  # M_d really differs from Lambda


def test_admittance_with_a_fixed_inertia_applies_its_position_loop(panda, rng):
    """Fixed M_d: the task force is the loop (4), K_p (e_d - e) - K_v de with
    K_p = w^2 Lambda and K_v = 2 zeta w Lambda, and the arm obeys Lambda xdd = F + F_ext."""
    inertia = np.diag([2.0, 3.0, 2.5, 0.1, 0.2, 0.15])
    target = TargetImpedance.with_damping_ratio(inertia, np.r_[[800.0] * 3, [30.0] * 3])
    gains = InertiaShapedGains(100.0, 0.7)
    law = AdmittanceController(target, gains, 1e-3, _SPACE)
    arm = _bare(panda, law, nullspace=NullspacePosture(panda.home, 20.0, 2.0))
    for _ in range(5):
        q, v = _regular_state(panda, rng)
        reference = _reference_at(panda, q, np.r_[0.01 * rng.normal(size=3), np.zeros(3)])
        d0 = panda.compute(q, v)
        desired = _SPACE.retract(
            d0.pose, np.r_[1e-3 * rng.normal(size=3), 1e-2 * rng.normal(size=3)]
        )
        law.start_at_motion(TaskState(desired, 0.1 * rng.normal(size=6), d0.task_inertia))
        desired_error = law.filter_error(reference)[0]
        wrench = 5.0 * rng.normal(size=6)
        _, d, xdd, force = _forward(panda, arm, q, v, reference, wrench)
        error = _SPACE.difference(d.pose, reference.position)
        error_rate = d.jacobian @ v - reference.velocity
        expected = d.task_inertia @ (1e4 * (desired_error - error) - 140.0 * error_rate)
        np.testing.assert_allclose(force, expected, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(d.task_inertia @ xdd, expected + wrench, atol=1e-8)


def test_task_state_carries_the_inverse_inertia(panda, rng):
    arm = _bare(panda, _FixedForce(np.zeros(6)))
    for q in (_regular_state(panda, rng)[0], np.r_[0.0, 0.0, 0.0, -1e-4, 0.0, 0.0, 0.0]):
        state, d = arm.task_state(q, np.zeros(7))
        assert state.inverse_inertia is d.task_inertia_inverse
        np.testing.assert_allclose(state.inertia @ state.inverse_inertia, np.eye(6), atol=1e-8)
        np.testing.assert_array_equal(state.position, d.pose)


# --- near singularities: the torque of a millimetre ------------------------------------------

_ELBOW_Q4 = -0.4670024236570734  # see tests/test_robot_model.py


def _singular_sweeps(panda):
    """Postures on the way into the elbow (q4) and shoulder (q2 = 0, q3 -> pi/2)
    singularities, from 1 rad away down to 1 urad, inside the joint limits; and into the
    straight-up posture q = 0 (q4 -> 0, beyond the q4 limit, where the reviewer measured
    664 N m for a 1 mrad error)."""
    postures = []
    for offset in np.r_[np.logspace(-6, 0, 25), -np.logspace(-6, 0, 25)]:
        elbow = panda.home.copy()
        elbow[3] = _ELBOW_Q4 + offset
        shoulder = panda.home.copy()
        shoulder[1], shoulder[2] = 0.0, np.pi / 2 + offset
        postures += [q for q in (elbow, shoulder) if np.all(q <= panda.upper_limits)]
        if offset > 0:
            postures.append(np.r_[0.0, 0.0, 0.0, -offset, 0.0, 0.0, 0.0])
    return postures


def test_a_millimetre_of_error_stays_within_the_torque_limits_near_singularities(panda):
    """The admittance loop's K_p = w^2 Lambda (w = 100 rad/s, the scenarios') turns an error
    delta into the torque J^T w^2 Lambda delta. With the former relative floor (1e-8) a 1 mm
    error needed 75 times the joint-2 limit 3 mrad from the elbow singularity, and a 1 mrad
    error 667 N m on joints 1 and 3 at q = 0 (q4 = -1e-4).

    Now, wherever the bound acts (near the singularities), 1 mm or 1 mrad in any direction
    stays below the joint limits (at most 86 % of one). Everywhere it stays below the derived
    bound w^2 sqrt(M_jj (m_max |delta_p|^2 + I_max |delta_r|^2)) of models.TaskInertiaBound;
    at postures where the bound does not act the exact Lambda may ask more than the limits (up
    to 113 % of the joint-2 limit at q = 0, q4 = -0.25): that is the gain w^2 Lambda, which
    only a lower bandwidth would change."""
    omega, small = 100.0, 1e-3  # [rad/s], 1 mm or 1 mrad
    target = TargetImpedance(None, np.eye(6), np.eye(6))
    law = AdmittanceController(target, InertiaShapedGains(omega, 0.7), 1e-3, _SPACE)
    arm = _bare(panda, law)
    limits = np.array(panda.settings.torque_limit)
    bound = panda.task_inertia_bound.bound

    def torque_per_unit(q):
        """The controller's torque for 1 mm or 1 mrad along each task axis, minus none."""
        v = np.zeros(7)
        pose = panda.compute(q, v).pose
        reference = TaskReference(pose, np.zeros(6), np.zeros(6))
        torques = []
        for axis in (None, 0, 1, 2, 3, 4, 5):
            delta = np.zeros(6)
            if axis is not None:
                delta[axis] = small
            law.start_at_motion(TaskState(_SPACE.retract(pose, delta), np.zeros(6), np.eye(6)))
            torques.append(arm.step(0.0, q, v, reference, _NO_WRENCH))
        return np.column_stack(torques[1:]) - torques[0][:, None], arm.last_dynamics

    worst_fraction = {True: 0.0, False: 0.0}  # by whether the bound acted
    for q in _singular_sweeps(panda):
        per_unit, d = torque_per_unit(q)
        np.testing.assert_allclose(  # it is J^T w^2 Lambda delta (exp3 is linear to 1e-9 here)
            per_unit, omega**2 * small * d.jacobian.T @ d.task_inertia, rtol=1e-6, atol=1e-6
        )
        for block, limit in ((slice(0, 3), bound[0]), (slice(3, 6), bound[3])):
            worst = np.linalg.norm(per_unit[:, block], axis=1)  # worst direction, each joint
            derived = omega**2 * small * np.sqrt(limit * np.diag(d.mass_matrix))
            assert np.all(worst <= derived * (1 + 1e-6))
            fraction = float(np.max(worst / limits))
            worst_fraction[d.inertia_bounded] = max(worst_fraction[d.inertia_bounded], fraction)
    assert worst_fraction[True] == pytest.approx(0.86, abs=0.02)  # within the limits
    # a regular posture where the gain itself exceeds a limit (joint 2, 1 mm)
    per_unit, d = torque_per_unit(np.r_[0.0, 0.0, 0.0, -0.25, 0.0, 0.0, 0.0])
    assert not d.inertia_bounded
    assert np.linalg.norm(per_unit[1, :3]) / limits[1] == pytest.approx(1.13, abs=0.01)


# --- one component, wherever it runs ---------------------------------------------------------


def _readme_namespace():
    """The README's example run in this process (as pasted), and what it defined."""
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    (example,) = re.findall(r"```python\n(.+?)\n```", readme, re.S)
    namespace: dict[str, object] = {}
    exec(compile(example, "README.md", "exec"), namespace)
    return namespace


def _lockstep(setup, others, seconds, change=None, driver=0):
    """Run ``setup``'s world for ``seconds`` with its controller and those of ``others`` on
    the same samples (``change(t, measurement)`` may alter the wrench sample), the torque of
    the ``driver``-th (0: the setup's) sent to the world; the records of each, one list per
    controller."""
    world, motion, dt = setup.world, setup.motion, setup.spec.dt
    controllers = [setup.controller, *others]
    for controller in controllers:
        controller.reset()
    world.reset()
    records: list[list] = [[] for _ in controllers]
    for k in range(round(seconds / dt)):
        t = k * dt
        q, v = world.read_state()
        measurement = world.read_sensor()
        if change is not None:
            measurement = change(t, measurement)
        for rows, controller in zip(records, controllers, strict=True):
            rows.append(controller.sample(t, q, v, motion(t), measurement))
        world.step(records[driver][-1].torque)
    return records


@pytest.mark.slow
def test_the_readme_s_hand_built_controller_is_the_scenario_s():
    """The controller the README builds by hand (its defaults: handover, null space, limits,
    the sensor monitor) and the one build_scenario makes of table_press (with the README's
    safety limit) give the same torques, bit for bit, on the same samples: through the free
    motion, the switches, the handovers and into the table."""
    hand = _readme_namespace()["controller"]
    spec = load_scenario("table_press", ["safety.max_contact_force=40"])
    setup = build_scenario(spec)
    scenario_rows, hand_rows = _lockstep(setup, [hand], 4.6)
    assert sum(r.switched for r in scenario_rows) > 200  # the hybrid switched all along
    assert max(r.wrench[2] for r in scenario_rows) > 5.0  # and pressed the table
    for ours, theirs in zip(scenario_rows, hand_rows, strict=True):
        np.testing.assert_array_equal(ours.torque, theirs.torque)
        assert (ours.mode, ours.switched, ours.fault) == (
            theirs.mode,
            theirs.switched,
            theirs.fault,
        )
    setup.world.close()


def test_a_user_s_loop_gets_the_safe_stop_and_the_sensor_fallback():
    """In a loop that is not the runner: a contact force beyond the safety limit trips a safe
    stop that holds the arm where it is, with the torque rate limited from the tripping
    sample on, and ends after stop_duration; a burst of NaN wrenches is held, then the
    impedance fallback takes over with finite torques, and the scheduled law returns once the
    sensor has been good for the recovery time."""
    from unified_ic.controllers import ArmController, SafetyLimits

    spec = load_scenario("table_press", ["sensor.noise_power=0"])
    setup = build_scenario(spec)
    model = setup.model
    law = build_scenario(spec).controller.controller  # the scenario's hybrid, a second one
    guarded = ArmController(model, law, safety=SafetyLimits(max_contact_force=5.0,
                                                            stop_duration=0.3))  # fmt: skip
    _, stopped = _lockstep(setup, [guarded], 4.6, driver=1)
    first = next(k for k, r in enumerate(stopped) if r.trip is not None)
    trips = stopped[first:]
    assert all(r.trip is not None and "contact force" in r.trip for r in trips)
    assert np.linalg.norm(trips[0].wrench[:3]) > 5.0  # it tripped on the force
    rate = np.array(model.settings.torque_rate_limit) * spec.dt
    steps = np.abs(np.diff([r.torque for r in stopped[first - 1 :]], axis=0))
    assert np.all(steps <= rate + 1e-9)  # the tripping sample's torque is the stop's already
    held = trips[0].reference.position[:, 3]
    np.testing.assert_allclose(held, trips[0].dynamics.position)
    assert all(np.array_equal(r.reference.position[:, 3], held) for r in trips)
    # the arm stays where it stopped (the motion goes on pressing 1.5 cm deeper meanwhile)
    drift = max(np.linalg.norm(r.dynamics.position - held) for r in trips)
    assert drift < 2e-3, drift
    over = [r.stop_over for r in trips]
    assert over.index(True) == round(0.3 / spec.dt)  # stop_duration after the trip

    def burst(t, measurement):  # NaN for 0.1 s in steady contact
        if 4.4 <= t < 4.5:
            return WrenchMeasurement(np.full(6, np.nan), None, measurement.stamp)
        return measurement

    monitored = ArmController(model, build_scenario(spec).controller.controller)
    _, faulted = _lockstep(setup, [monitored], 4.8, change=burst, driver=1)
    faults = [r.fault for r in faulted]
    t = np.arange(len(faulted)) * spec.dt
    assert set(faults[4400:4405]) == {1} and faults[4410] == 2  # held 5 ms, then the fallback
    assert all(r.mode == IMPEDANCE for r in faulted[4410:4500])
    assert all(np.isfinite(r.torque).all() for r in faulted)
    back = next(k for k in range(4500, len(faults)) if faults[k] == 0)
    assert t[back] == pytest.approx(4.5 + 0.05, abs=2e-3)  # good again for the recovery time
    assert any(r.mode != IMPEDANCE for r in faulted[back:])  # the scheduled law returned
    setup.world.close()
