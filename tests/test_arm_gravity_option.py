"""ArmController(gravity=False): the torque for a robot that compensates gravity itself,
and the scenario's controller built without a world."""

from __future__ import annotations

import numpy as np

from unified_ic.scenarios.build import build_scenario, scenario_controller
from unified_ic.scenarios.library import load_scenario
from unified_ic.task import WrenchMeasurement


def test_without_gravity_the_torque_is_the_same_less_the_model_s_gravity():
    """Same samples, one controller with g and one without: the raw torques differ by g(q)
    exactly, at every sample (the limits off: they would act on different torques)."""
    spec = load_scenario("table_press", ["controller.limits.torque=false",
                                         "controller.limits.torque_rate=false"])  # fmt: skip
    setup = build_scenario(spec)
    try:
        model = setup.model
        with_g = setup.controller
        without_g, motion, _ = scenario_controller(spec, model, gravity=False)
        rng = np.random.default_rng(0)
        for k in range(30):
            q = model.home + 0.05 * rng.standard_normal(model.nv)
            v = 0.1 * rng.standard_normal(model.nv)
            wrench = WrenchMeasurement(rng.standard_normal(6), None, k)
            a = with_g.sample(k * spec.dt, q, v, motion(k * spec.dt), wrench)
            b = without_g.sample(k * spec.dt, q, v, motion(k * spec.dt), wrench)
            gravity = model.joint_terms(q)[1]
            np.testing.assert_allclose(a.raw_torque - b.raw_torque, gravity, atol=1e-9)
            np.testing.assert_allclose(a.task_force, b.task_force, atol=1e-12)
    finally:
        setup.world.close()


def test_the_scenario_s_controller_is_the_one_build_scenario_makes():
    spec = load_scenario("table_press")
    setup = build_scenario(spec)
    try:
        controller, motion, estimator = scenario_controller(spec, setup.model)
        assert controller.gravity and setup.controller.gravity
        assert type(controller.controller) is type(setup.controller.controller)
        np.testing.assert_array_equal(controller._run_limits, setup.controller._run_limits)
        np.testing.assert_array_equal(controller._posture, setup.controller._posture)
        for t in (0.0, 1.0, 3.0, 5.0):
            np.testing.assert_array_equal(motion(t).position, setup.motion(t).position)
        assert estimator is None and setup.estimator is None
    finally:
        setup.world.close()
