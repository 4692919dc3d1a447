r"""What a scenario needs of an arm, checked on the model before any run (``robots --check``).

For each scenario, from the arm's home:

- **reach and conditioning**: the probe follows the scenario's motion by inverse kinematics
  inside the joint limits (:func:`~unified_ic.models.reach.follow_motion`), and the
  Jacobian's conditioning :math:`\sigma` (its smallest singular value with the linear rows
  divided by the arm's length: :mod:`unified_ic.models.reach`) along it;
- **the task inertia against the gains**: the smallest eigenvalue of :math:`\Lambda` along
  the motion, the fastest mode of the target stiffness on it, and whether the scenario's
  impedance, admittance and hybrid laws are stable in free space at the sampling rate
  (:func:`~unified_ic.scenarios.free_space.free_space_radii`, at home and where
  :math:`\Lambda` is smallest);
- **gravity** against the torque limits along the motion;
- **joint friction** against the press: the lag of the probe behind its reference where the
  motion goes deepest, :math:`e = K_d^{-1} \bar J^T (\tau_c \odot \mathrm{sign}(J^+ v))`
  for the downward approach :math:`v` (all joints sliding, their Coulomb friction
  :math:`\tau_c` against the motion, :math:`\bar J^T = \Lambda J M^{-1}`), against how far
  the reference goes into the table.

Each finding that makes a run fail is a problem, named with its fix; one that may make it
fail is a warning.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from unified_ic.controllers.model_gains import fastest_mode
from unified_ic.models.friction_lag import press_depth, task_lag
from unified_ic.models.home import Motion
from unified_ic.models.reach import CONDITIONING_WARNING, arm_length, conditioning, follow_motion
from unified_ic.models.robot import RobotModel
from unified_ic.robots.collision_shapes import link_boxes
from unified_ic.scenarios.free_space import free_space_radii
from unified_ic.scenarios.needs_findings import ScenarioNeeds, findings
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.validation import FloatArray

__all__ = [
    "CONDITIONING_WARNING",
    "ScenarioNeeds",
    "grouped",
    "scenario_motion",
    "scenario_needs",
]


def scenario_motion(spec: ScenarioSpec, home_position: Sequence[float] = (0.0, 0.0, 0.0)) -> Motion:
    """The scenario's motion and table as offsets from the probe at home (a motion or
    table given in world coordinates is made relative to ``home_position`` [m])."""
    origin = np.zeros(3) if spec.motion_frame == "start" else np.asarray(home_position, float)
    offsets = tuple(
        (float(p[0] - origin[0]), float(p[1] - origin[1]), float(p[2] - origin[2]))
        for _, p in spec.waypoints
    )
    place = np.zeros(3) if spec.table_frame == "start" else np.asarray(home_position, float)
    (cx, cy), (sx, sy) = spec.table_center, spec.table_size
    cx, cy = cx - place[0], cy - place[1]
    rectangle = (cx - sx / 2, cx + sx / 2, cy - sy / 2, cy + sy / 2)
    floor = (spec.table_height - float(place[2]), rectangle)
    press = spec.controller.impedance_stiffness[2]
    return Motion(spec.name, offsets, floor, float(press), spec.friction_scale)


def _gains(spec: ScenarioSpec, model: RobotModel) -> tuple[list[float], list[float]]:
    from unified_ic.scenarios.derived_gains import impedance_stiffness, nullspace_gains

    return list(impedance_stiffness(spec, model)), list(nullspace_gains(spec, model))


def scenario_needs(spec: ScenarioSpec, model: RobotModel) -> ScenarioNeeds:
    """:class:`ScenarioNeeds` of ``spec`` on ``model`` from its home (see the module's
    docstring), with its problems and warnings."""
    home = model.home
    start = model.frame_pose(home).translation
    motion = scenario_motion(spec, start)
    length = arm_length(model.model, model.task_frame_id, model.configuration(home))
    limits = (model.lower_limits, model.upper_limits)
    boxes = link_boxes(model.model, model.urdf_path, exclude=(model.settings.tool.name,))
    reach = follow_motion(
        model.model, model.task_frame_id, home, motion.offsets, limits, length, motion.floor, boxes
    )
    postures = [home, *reach.postures]
    offsets = [model.frame_pose(q).translation - start for q in postures]
    data = model.model.createData()
    values = [
        conditioning(model.model, data, model.configuration(q), model.task_frame_id, length)
        for q in postures
    ]
    inertias = [model.compute(q, np.zeros(model.nv)).task_inertia for q in postures]
    smallest = [float(np.linalg.eigvalsh(inertia)[0]) for inertia in inertias]
    light = int(np.argmin(smallest))
    stiffness, nullspace = _gains(spec, model)
    mode = fastest_mode(inertias[light], np.diag(stiffness))[0] * spec.dt
    jump = _reset_noise_jump(spec, inertias[light])
    gravity = [
        np.abs(model.joint_terms(q)[1]) / np.array(model.settings.torque_limit) for q in postures
    ]
    worst = max(range(len(postures)), key=lambda i: float(gravity[i].max()))
    lag, depth = _friction_lag(spec, model, motion, postures, stiffness)
    weakest = int(np.argmin(values))
    needs = ScenarioNeeds(
        scenario=spec.name,
        reached=reach.reached,
        stopped_at_m=None if reach.reached else _offset_of_failure(motion, len(reach.postures)),
        conditioning=float(values[weakest]),
        conditioning_at_m=[float(v) for v in offsets[weakest]],
        task_inertia_min=smallest[light],
        task_inertia_at_m=[float(v) for v in offsets[light]],
        stiffness=stiffness,
        nullspace=nullspace,
        fastest_mode=float(mode),
        free_space_radius=free_space_radii(spec, model, [home, postures[light]]),
        gravity_over_limit=float(gravity[worst].max()),
        gravity_joint=model.settings.arm_joints[int(np.argmax(gravity[worst]))],
        friction_lag_m=lag,
        press_depth_m=depth,
        table_clearance_m=reach.lowest_joint_clearance,
        reset_noise_jump=jump,
    )

    problems, warnings = findings(needs, spec, model, inertias[light])
    needs.problems.extend(problems)
    needs.warnings.extend(warnings)
    return needs


def _reset_noise_jump(spec: ScenarioSpec, inertia: FloatArray) -> float:
    r"""``reset_noise_jump`` of :class:`ScenarioNeeds` on the task inertia ``inertia``: the
    noise's standard deviation along the direction of :math:`\Lambda`'s smallest
    eigenvalue :math:`\lambda`, over :math:`\omega^2 \lambda`."""
    values, vectors = np.linalg.eigh(inertia)
    direction = vectors[:, 0]
    noise = np.sqrt(np.asarray(spec.sensor_noise_power, dtype=float) / spec.dt)
    along = float(np.sqrt(np.sum((direction * noise) ** 2)))
    return along / (spec.controller.position_bandwidth**2 * float(values[0]))


def grouped(lines: Sequence[str]) -> list[str]:
    """Findings of several scenarios (``"NAME: what"``) with the same ``what`` in one line
    (``"NAME, NAME: what"``), in the order they first come."""
    names: dict[str, list[str]] = {}
    for line in lines:
        name, _, what = line.partition(": ")
        names.setdefault(what, []).append(name)
    return [f"{', '.join(found)}: {what}" for what, found in names.items()]


def _offset_of_failure(motion: Motion, reached_steps: int) -> list[float]:
    from unified_ic.models.reach import motion_steps

    steps = motion_steps(motion.offsets)
    return [float(v) for v in steps[min(reached_steps, len(steps) - 1)]]


def _friction_lag(
    spec: ScenarioSpec,
    model: RobotModel,
    motion: Motion,
    postures: Sequence[FloatArray],
    stiffness: Sequence[float],
) -> tuple[float | None, float | None]:
    """The probe's friction lag in z at the deepest posture of the motion
    (:func:`~unified_ic.models.friction_lag.task_lag`), and the press's depth there
    (``None``, ``None`` without a press below the table's top)."""
    if motion.floor is None or len(postures) < 2:
        return None, None
    depth = press_depth(motion.offsets, motion.floor[0], model.settings.tool.radius)
    if depth is None:
        return None, None
    q = postures[int(np.argmin([model.frame_pose(p).translation[2] for p in postures]))]
    dynamics = model.compute(q, np.zeros(model.nv))
    friction = spec.friction_scale * np.asarray(model.settings.coulomb_friction)
    lag = task_lag(
        dynamics.jacobian, dynamics.task_inertia, model.joint_terms(q)[0], friction, stiffness[2]
    )
    return lag, depth
