"""Build the world, the models and the controller a scenario describes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from unified_ic.controllers import (
    AdmittanceController,
    ImpedanceController,
    InteractionController,
    StiffnessSource,
)
from unified_ic.controllers.arm import ArmController
from unified_ic.controllers.faults import SensorChecks, SensorMonitor
from unified_ic.controllers.safety import SafetyLimits
from unified_ic.controllers.torque import NullspacePosture, TorqueLimits
from unified_ic.exceptions import InvalidParameterError
from unified_ic.gains import InertiaShapedGains, TargetImpedance, damping_for_ratio
from unified_ic.models import load_robot
from unified_ic.models.robot import RobotModel
from unified_ic.plants import SurfacePatch, Table, WrenchSensor
from unified_ic.plants.base import ArmWorld, table_placement
from unified_ic.plants.engines import arm_world
from unified_ic.plants.sensors import SensorFault
from unified_ic.plants.table import default_damping
from unified_ic.robots import robot_settings
from unified_ic.scenarios.derived_gains import impedance_stiffness, nullspace_gains
from unified_ic.scenarios.kinds import LawParts, controller_kind
from unified_ic.scenarios.motion import Waypoint, WaypointMotion
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.spaces import PoseSpace

__all__ = [
    "CONTACT_NORMAL",
    "ScenarioSetup",
    "WorldCache",
    "build_scenario",
    "law_parts",
    "scenario_controller",
    "scenario_sensor",
    "scenario_table",
]

#: Direction into the table (world -z): the contact normal of the stiffness estimate.
CONTACT_NORMAL = (0.0, 0.0, -1.0)


@dataclass
class ScenarioSetup:
    """Everything a scenario run needs.

    Attributes:
        spec: The scenario.
        world: The simulated arm and table (true inertias), on the scenario's engine.
        model: The controller's model of the arm (with the scenario's uncertainty).
        controller: The arm controller (interaction controller, posture, limits).
        motion: The virtual equilibrium.
        estimator: The contact-stiffness estimate of the adaptive controller, else ``None``.
    """

    spec: ScenarioSpec
    world: ArmWorld
    model: RobotModel
    controller: ArmController
    motion: WaypointMotion
    estimator: StiffnessSource | None


def scenario_table(spec: ScenarioSpec, model: RobotModel) -> Table:
    """The scenario's table in world coordinates: with ``world.table.frame = "start"`` its
    height, centre and patches are placed relative to the probe centre at the robot's home
    (so one scenario fits every robot), with ``"world"`` as given."""
    _placed_table(spec, 0.0, 0.0, 0.0)  # the patches checked where the scenario gives them
    if spec.table_frame == "start":
        x, y, z = (float(value) for value in model.frame_pose(model.home).translation)
    else:
        x = y = z = 0.0
    return _placed_table(spec, x, y, z)


def _placed_table(spec: ScenarioSpec, x: float, y: float, z: float) -> Table:
    """The scenario's table moved by (x, y, z) [m]; a patch off the table or on another is
    named by its scenario key and the values as the scenario gives them (no move)."""
    try:
        return _table(spec, x, y, z)
    except InvalidParameterError as error:
        if (x, y, z) != (0.0, 0.0, 0.0) or not error.name.startswith("patch "):
            raise
        index = [p.name for p in spec.patches].index(error.name.removeprefix("patch "))
        where = "offsets from the probe's start" if spec.table_frame == "start" else "world"
        raise InvalidParameterError(
            f"world.table.patches[{index}] ({spec.patches[index].name})", error.value,
            f"{error.allowed} (world.table.frame = {spec.table_frame!r}: {where})",
        ) from None  # fmt: skip


def _table(spec: ScenarioSpec, x: float, y: float, z: float) -> Table:
    return Table(
        height=z + spec.table_height, center=(x + spec.table_center[0], y + spec.table_center[1]),
        size=spec.table_size, thickness=spec.table_thickness, stiffness=spec.table_stiffness,
        damping=spec.table_damping, lateral_friction=spec.table_friction,
        patches=tuple(
            SurfacePatch(
                p.name, (x + p.center[0], y + p.center[1]), p.size, p.stiffness, p.damping,
                p.lateral_friction,
            )
            for p in spec.patches
        ),
    )  # fmt: skip


def law_parts(spec: ScenarioSpec, model: RobotModel) -> LawParts:
    """The scenario's impedance and admittance laws on the pose space: what every kind is
    built from, and what the analysis of the arm reads its gains from."""
    c = spec.controller
    dt = spec.dt
    start = model.compute(model.home, np.zeros(model.nv))
    stiffness = np.diag(impedance_stiffness(spec, model))
    inertia = None if c.impedance_inertia == "model" else np.diag(c.impedance_inertia)
    damping = damping_for_ratio(
        start.task_inertia if inertia is None else inertia, stiffness, c.impedance_damping_ratio
    )
    target = TargetImpedance(inertia, damping, stiffness)
    space = PoseSpace()
    impedance = ImpedanceController(target, dt, space)
    admittance = AdmittanceController(
        target, InertiaShapedGains(c.position_bandwidth, c.position_damping_ratio), dt, space
    )
    return LawParts(impedance, admittance, dt, CONTACT_NORMAL)


def _interaction_controller(
    spec: ScenarioSpec, model: RobotModel
) -> tuple[InteractionController, StiffnessSource | None]:
    """The registered kind built from the scenario's laws (:mod:`unified_ic.scenarios.kinds`)."""
    return controller_kind(spec.controller.kind).build(spec.controller, law_parts(spec, model))


class WorldCache:
    """The robot models and simulated worlds of earlier builds, kept for the next ones (one
    per process or thread: a sweep's worker builds its world once).

    A world is reused when the new scenario has the same engine (and engine settings), robot,
    joint friction, payload, time step and table placement
    (:func:`~unified_ic.plants.base.table_placement`): it goes
    back to the state saved when it was built and takes the new table properties and sensor,
    so a run in a reused world is the run in a new one, to the bit (the tests compare them).

    Args:
        size: The most worlds kept (the least recently used one is closed beyond it).
    """

    def __init__(self, size: int = 2) -> None:
        self.size = size
        self._robots: dict[tuple[object, ...], RobotModel] = {}
        self._worlds: dict[tuple[object, ...], ArmWorld] = {}

    def robot(self, name: str, inertia_scale: float = 1.0) -> RobotModel:
        """The robot model ``name`` with its inertias scaled by ``inertia_scale`` (kept by the
        content of its robot file: an edited file makes a new model)."""
        key = (name, inertia_scale, robot_settings(name))
        if key not in self._robots:
            self._robots[key] = (
                load_robot(name) if inertia_scale == 1.0
                else load_robot(name, inertia_scale=inertia_scale)
            )  # fmt: skip
        return self._robots[key]

    def world(self, spec: ScenarioSpec, table: Table, sensor: WrenchSensor) -> ArmWorld:
        """The world of ``spec`` with ``table`` and ``sensor``: a kept one made so, or a new
        one (kept)."""
        key = (spec.engine, tuple(sorted(spec.engine_settings.items())),
               robot_settings(spec.robot), spec.friction_scale, spec.payload_mass, spec.dt,
               table_placement(table))  # fmt: skip
        world = self._worlds.pop(key, None)
        if world is None:
            world = _new_world(spec, self.robot(spec.robot), table, sensor)
        else:
            world.rebuild(table, sensor)
        self._worlds[key] = world  # the most recently used last
        while len(self._worlds) > self.size:
            self._worlds.pop(next(iter(self._worlds))).close()
        return world

    def close(self) -> None:
        """Close every kept world."""
        for world in self._worlds.values():
            world.close()
        self._worlds.clear()


def _new_world(
    spec: ScenarioSpec, robot: RobotModel, table: Table, sensor: WrenchSensor, gui: bool = False
) -> ArmWorld:
    return arm_world(
        spec.engine, robot, table, dt=spec.dt, sensor=sensor, friction=spec.friction_scale > 0.0,
        friction_scale=spec.friction_scale, payload_mass=spec.payload_mass, gui=gui,
        **spec.engine_settings,
    )  # fmt: skip


def _rate_check_contact(spec: ScenarioSpec, table: Table) -> tuple[float | None, float]:
    """The contact stiffness [N/m] and damping [N s/m] of the sensor's force-change check:
    ``sensor.rate_check_stiffness`` or the world's stiffest surface, and the largest damping
    of its surfaces (no stiffness: the check is off)."""
    surfaces = [(table.stiffness, table.damping)]
    surfaces += [(patch.stiffness, patch.damping) for patch in table.patches]
    damping = max(default_damping(k) if c is None else c for k, c in surfaces)
    if not spec.sensor_rate_check:
        return None, damping
    stiffness = spec.sensor_rate_check_stiffness
    return (max(k for k, _ in surfaces) if stiffness is None else stiffness), damping


def build_scenario(
    spec: ScenarioSpec, *, gui: bool = False, cache: WorldCache | None = None
) -> ScenarioSetup:
    """Create the simulation, the controller model and the controller of ``spec``; with a
    ``cache``, its robot models and worlds are reused where that is exact (the world then
    belongs to the cache: do not close it)."""
    if cache is not None and gui:
        raise InvalidParameterError("gui", gui, "False with a cache (a kept world is headless)")
    robots = cache if cache is not None else WorldCache()
    true_model = robots.robot(spec.robot)
    model = robots.robot(spec.robot, spec.model_inertia_scale)
    table = scenario_table(spec, true_model)
    sensor = scenario_sensor(spec)
    world = (
        cache.world(spec, table, sensor) if cache is not None
        else _new_world(spec, true_model, table, sensor, gui)
    )  # fmt: skip
    controller, motion, estimator = scenario_controller(spec, model)
    return ScenarioSetup(spec, world, model, controller, motion, estimator)


def scenario_sensor(spec: ScenarioSpec) -> WrenchSensor:
    """The scenario's wrist sensor model (delay, noise, bias, injected faults)."""
    return WrenchSensor(
        spec.dt, 6, delay=spec.sensor_delay, noise_power=spec.sensor_noise_power,
        bias=spec.sensor_bias, seed=spec.sensor_seed,
        faults=tuple(SensorFault(f.kind, f.start, f.duration, f.magnitude)
                     for f in spec.sensor_faults),
    )  # fmt: skip


def scenario_controller(
    spec: ScenarioSpec, model: RobotModel, *, gravity: bool = True
) -> tuple[ArmController, WaypointMotion, StiffnessSource | None]:
    """The controller of ``spec`` on ``model``, its motion (the virtual equilibrium) and the
    adaptive law's stiffness estimate: what :func:`build_scenario` builds, without a world
    (a robot's loop drives it). ``gravity=False``: for a robot that compensates gravity
    itself (:class:`~unified_ic.controllers.arm.ArmController`'s ``gravity``)."""
    settings = model.settings
    interaction, estimator = _interaction_controller(spec, model)
    # the force-change check's contact and noise: the scenario's table and sensor model
    table, noise = scenario_table(spec, model), scenario_sensor(spec).noise_std
    c = spec.controller
    limits = None
    if c.torque_limits or c.torque_rate_limits:
        limits = TorqueLimits(
            settings.torque_limit if c.torque_limits else np.full(model.nv, np.inf),
            settings.torque_rate_limit if c.torque_rate_limits else None,
        )
    nullspace = NullspacePosture(model.home, *nullspace_gains(spec, model))
    checks = SensorChecks(
        spec.sensor_force_range, spec.sensor_torque_range, c.fallback_hold_time,
        c.fallback_recovery_time, *_rate_check_contact(spec, table),
        noise_std=float(noise[:3].max()),
    )  # fmt: skip
    safety = spec.safety
    controller = ArmController(
        model, interaction, nullspace=nullspace, limits=limits,
        monitor=SensorMonitor(checks, spec.dt), safety=SafetyLimits(
            safety.max_contact_force, safety.joint_velocity_scale, safety.torque_rate_scale,
            safety.workspace, safety.stop_duration,
        ), estimator=estimator, gravity=gravity,
    )  # fmt: skip
    start = model.frame_pose(model.home)
    origin = start.translation if spec.motion_frame == "start" else np.zeros(3)
    motion = WaypointMotion([Waypoint(t, p) for t, p in spec.waypoints], origin, start.rotation)
    return controller, motion, estimator
