"""Exploration: what a compiled arm hot path would buy (needs ``pip install numba``).

The controllers are NumPy code, the reference implementation. This script asks how fast the
impedance controller's step on the arm would be with the law, the torque mapping (null space
included) and the torque limits fused into one Numba kernel, Pinocchio's calls unchanged:

- it checks the kernel against :class:`~unified_ic.controllers.ArmController` on states
  along a ``table_press`` run with the impedance controller (largest torque difference);
- it times both, median over those states, in the same process: the NumPy step, and
  Pinocchio's terms (:meth:`RobotModel.rigid_body_terms`, as in ``compute``) followed by
  the kernel.

It covers the regular path only (the Λ bound not active, rotation errors below pi), which
is all a table_press run visits; it is a measurement for a design decision, not a feature.

    python benchmarks/explore_compiled_law.py
"""

from __future__ import annotations

import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from unified_ic.scenarios.build import build_scenario
from unified_ic.scenarios.library import load_scenario

try:
    from numba import njit
except ImportError:  # not a dependency of the project
    sys.exit("explore_compiled_law.py needs numba: pip install numba")


@njit(cache=True)
def _log3(rotation: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Rotation vector of a rotation matrix (angles below pi)."""
    cosine = min(1.0, max(-1.0, 0.5 * (rotation[0, 0] + rotation[1, 1] + rotation[2, 2] - 1.0)))
    angle = np.arccos(cosine)
    axis = np.array(
        [
            rotation[2, 1] - rotation[1, 2],
            rotation[0, 2] - rotation[2, 0],
            rotation[1, 0] - rotation[0, 1],
        ]
    )
    scale = 0.5 if angle < 1e-8 else 0.5 * angle / np.sin(angle)
    return scale * axis


@njit(cache=True)
def _impedance_torque(  # pragma: no cover - compiled
    jacobian, inverse_mass, nonlinear, bias, pose, target, twist, velocity_ref, accel_ref,
    stiffness, damping, q, v, posture, posture_stiffness, posture_damping,
    torque_limit, previous, rate_step,
):  # fmt: skip
    """The impedance law with M_d = Lambda, the null-space posture torque and the limits."""
    inverse_inertia = jacobian @ inverse_mass @ jacobian.T
    inertia = np.linalg.inv(inverse_inertia)
    error = np.empty(6)
    error[:3] = pose[:, 3] - target[:, 3]
    error[3:] = _log3(pose[:, :3].copy() @ target[:, :3].T.copy())
    force = inertia @ accel_ref - damping @ (twist - velocity_ref) - stiffness @ error
    posture_torque = posture_stiffness * (posture - q) - posture_damping * v
    task = force - inertia @ (bias + jacobian @ (inverse_mass @ posture_torque))
    torque = jacobian.T @ task + nonlinear + posture_torque
    out = np.empty(torque.size)
    for i in range(torque.size):
        value = min(max(torque[i], previous[i] - rate_step[i]), previous[i] + rate_step[i])
        out[i] = min(max(value, -torque_limit[i]), torque_limit[i])
    return out


def main() -> None:
    spec = load_scenario("table_press", ["controller.kind=impedance"])
    setup = build_scenario(spec)
    world, arm, motion, model = setup.world, setup.controller, setup.motion, setup.model
    law, nullspace, limits = arm.controller, arm.nullspace, arm.limits
    assert nullspace is not None and limits is not None and limits.rate is not None
    target = law.target
    assert target.inertia is None  # M_d = Lambda, the scenarios' law
    stiffness, damping = (
        np.ascontiguousarray(target.stiffness),
        np.ascontiguousarray(target.damping),
    )
    rate_step = limits.rate * spec.dt
    world.reset()
    arm.reset()
    numpy_times, compiled_times, difference = [], [], 0.0
    previous = None
    with threadpool_limits(limits=1, user_api="blas"):
        for k in range(round(spec.duration / spec.dt)):
            t = k * spec.dt
            q, v = world.read_state()
            reference, measurement = motion(t), world.read_sensor()
            start = time.perf_counter()
            torque = arm.step(t, q, v, reference, measurement)
            numpy_times.append(time.perf_counter() - start)
            if previous is not None:
                start = time.perf_counter()
                pose, jacobian, bias, nonlinear, inverse_mass = model.rigid_body_terms(q, v)
                compiled = _impedance_torque(
                    jacobian, inverse_mass, nonlinear, bias, pose, reference.position,
                    jacobian @ v, reference.velocity, reference.acceleration, stiffness,
                    damping, q, v, nullspace.posture,
                    nullspace.stiffness, nullspace.damping, limits.torque, previous, rate_step,
                )  # fmt: skip
                compiled_times.append(time.perf_counter() - start)
                assert arm.last_dynamics is not None and not arm.last_dynamics.inertia_bounded
                scale = max(1.0, float(np.abs(torque).max()))
                difference = max(difference, float(np.abs(compiled - torque).max()) / scale)
            previous = torque
            world.step(torque)
    world.close()
    numpy_us, compiled_us = np.median(numpy_times) * 1e6, np.median(compiled_times) * 1e6
    print(
        f"impedance controller step on table_press: NumPy {numpy_us:.1f} us, Pinocchio + "
        f"fused Numba kernel {compiled_us:.1f} us ({numpy_us / compiled_us:.1f}x); largest "
        f"torque difference {difference:.1e} (relative to the largest torque, per sample)"
    )


if __name__ == "__main__":
    main()
