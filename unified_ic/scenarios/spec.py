"""Scenario files: declarative TOML, parsed strictly into validated settings.

A scenario names the robot (and the controller model's uncertainty), the world (table,
patches, friction), the sensor (delay, noise), the controller and its gains, the motion of
the virtual equilibrium and the duration. Unknown keys, wrong types and values out of range
raise a one-line error naming the key, the value and what is allowed. ``--set KEY=VALUE``
overrides are applied to the raw table before validation, so they are checked the same way.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.plants.engines import DEFAULT_ENGINE, engine_names
from unified_ic.robots import robot_reference
from unified_ic.robots.settings import SettingsFileError
from unified_ic.scenarios.checks import (
    DT_RANGE,
    MAX_SAMPLES,
    check_timing,
    check_window,
    check_windows,
)
from unified_ic.scenarios.controller_section import ControllerSpec, parse_controller
from unified_ic.scenarios.fault_keys import FaultSpec
from unified_ic.scenarios.keys import apply_overrides, scenario_schema
from unified_ic.scenarios.kinds import controller_kind, controller_kinds
from unified_ic.scenarios.protocol import APPROACH_S, HOLD_S, PROTOCOLS, held_timing
from unified_ic.scenarios.schema import PatchSpec, section

__all__ = [
    "DT_RANGE",
    "MAX_SAMPLES",
    "TABLE_DEFAULTS",
    "ControllerSpec",
    "MetricsSpec",
    "PatchSpec",
    "SafetySpec",
    "ScenarioSpec",
    "apply_overrides",
    "apply_protocol",
    "check_window",
    "held_contact",
    "parse_scenario",
    "read_scenario_table",
]

#: The table's height and centre [m] when a scenario does not give them, by its frame: 9 cm
#: below the probe centre at home and 20 cm beyond it, or the world's 0.3 m and (0.5, 0).
TABLE_DEFAULTS: dict[str, tuple[float, tuple[float, float]]] = {
    "start": (-0.09, (0.2, 0.0)),
    "world": (0.3, (0.5, 0.0)),
}


@dataclass(frozen=True)
class SafetySpec:
    """The safety stops of a scenario (``None``: that check is off)."""

    max_contact_force: float | None
    joint_velocity_scale: float | None
    torque_rate_scale: float | None
    workspace: tuple[float, ...] | None  # min corner then max corner, offsets from the start
    stop_duration: float


@dataclass(frozen=True)
class MetricsSpec:
    """Time windows [s] over which the summary metrics are taken, and the protocol the
    scenario is measured with (:mod:`unified_ic.scenarios.protocol`)."""

    free_window: tuple[float, float]
    contact_window: tuple[float, float]
    protocol: str = "plain"


@dataclass(frozen=True)
class ScenarioSpec:
    """A validated scenario."""

    name: str
    description: str
    duration: float
    robot: str
    model_inertia_scale: float
    payload_mass: float
    friction_scale: float
    dt: float
    #: "start": table_height, table_center and the patches' centres are offsets from the probe
    #: centre at the start posture (the same table for every robot); "world": coordinates
    table_frame: str
    table_height: float
    table_center: tuple[float, float]
    table_size: tuple[float, float]
    table_thickness: float
    table_stiffness: float
    table_damping: float | None
    table_friction: float
    patches: tuple[PatchSpec, ...]
    sensor_delay: float
    # per wrench axis (f_x, f_y, f_z, m_x, m_y, m_z): sensor.noise_power / sensor.bias on the
    # forces, sensor.torque_noise_power / sensor.torque_bias (default the same) on the moments
    sensor_noise_power: tuple[float, ...]
    sensor_bias: tuple[float, ...]
    sensor_seed: int
    sensor_force_range: float
    sensor_torque_range: float
    sensor_faults: tuple[FaultSpec, ...]
    controller: ControllerSpec
    motion_frame: str
    waypoints: tuple[tuple[float, tuple[float, float, float]], ...]
    metrics: MetricsSpec
    source: str
    safety: SafetySpec = SafetySpec(None, None, None, None, 0.5)
    #: the physics engine (unified_ic.plants.engines) and its own settings [world.<engine>]
    engine: str = DEFAULT_ENGINE
    engine_settings: Mapping[str, Any] = field(default_factory=dict)
    #: the force-change check of the sensor's samples, and the stiffest contact it allows
    #: [N/m] (``None``: the world's stiffest surface)
    sensor_rate_check: bool = True
    sensor_rate_check_stiffness: float | None = None


def read_scenario_table(path: Path) -> dict[str, Any]:
    """The raw TOML table of a scenario file."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8-sig"))  # a BOM is no error
    except OSError as error:
        raise SettingsFileError(path, f"cannot be read ({error.strerror})") from None
    except tomllib.TOMLDecodeError as error:
        raise SettingsFileError(path, f"is not valid TOML ({error})") from None
    except UnicodeDecodeError:
        raise SettingsFileError(path, "is not a text (UTF-8) file") from None


def _wrench_axes(force: float, torque: float | None) -> tuple[float, ...]:
    """Per-axis values of the six wrench axes: ``force`` on the forces, ``torque`` (default
    the same number) on the moments."""
    return (force,) * 3 + ((force if torque is None else torque),) * 3


def _engine(world: dict[str, Any], raw: Any) -> tuple[str, dict[str, Any]]:
    """``world.engine`` and its own settings; a setting of another engine given in the file
    (``raw``: its ``[world]`` table) is refused by name."""
    name = world["engine"]
    names = engine_names()
    if name not in names:
        raise UnknownNameError("world.engine", name, names)
    given = raw if isinstance(raw, dict) else {}
    for other in names:
        settings = given.get(other)
        if other != name and isinstance(settings, dict) and settings:
            key = next(iter(settings))
            raise InvalidParameterError(
                f"world.{other}.{key}", settings[key],
                f'world.engine = "{other}" (a setting of that engine; this scenario runs on '
                f"{name})",
            )  # fmt: skip
    return name, dict(world.get(name, {}))


def parse_scenario(table: Mapping[str, Any], source: str = "") -> ScenarioSpec:
    """Validate a raw scenario table (after overrides) into a :class:`ScenarioSpec`."""
    v = section(dict(table), scenario_schema(), "")
    controller, robot, world, sensor = v["controller"], v["robot"], v["world"], v["sensor"]
    table_values, motion, metrics = world["table"], v["motion"], v["metrics"]
    controller_kind(controller["kind"])  # an unknown kind lists the registered ones
    for key, value in (
        ("motion.frame", motion["frame"]),
        ("world.table.frame", table_values["frame"]),
    ):
        if value not in ("start", "world"):
            raise UnknownNameError(key, value, ("start", "world"))
    controller_spec = parse_controller(
        controller, [controller_kind(name) for name in controller_kinds()]
    )
    engine, engine_settings = _engine(world, table.get("world"))
    duration, dt = v["duration"], world["dt"]
    check_timing(duration, dt, sensor["delay"], controller, sensor["faults"])
    check_windows(v)
    height, center = TABLE_DEFAULTS[table_values["frame"]]
    table_height = height if table_values["height"] is None else table_values["height"]
    table_center = center if table_values["center"] is None else table_values["center"]
    if not robot["name"]:
        raise InvalidParameterError(
            "robot.name", "", "a robot name (see 'unified-ic robots') or a robot file"
        )
    name = v["name"] or Path(source).stem
    if "/" in name or "\\" in name or name in (".", "..") or any(ord(c) < 32 for c in name):
        raise InvalidParameterError(
            "name", name,
            "a folder name without '/', '\\' or control characters, not '.' or '..' (it "
            "names the output)",
        )  # fmt: skip
    spec = ScenarioSpec(
        name=name,
        description=v["description"],
        duration=duration,
        robot=robot_reference(robot["name"]),
        model_inertia_scale=robot["model_inertia_scale"],
        payload_mass=robot["payload_mass"],
        friction_scale=robot["friction_scale"],
        dt=world["dt"],
        table_frame=table_values["frame"],
        table_height=table_height,
        table_center=table_center,
        table_size=table_values["size"],
        table_thickness=table_values["thickness"],
        table_stiffness=table_values["stiffness"],
        table_damping=table_values["damping"],
        table_friction=table_values["lateral_friction"],
        patches=table_values["patches"],
        sensor_delay=sensor["delay"],
        sensor_noise_power=_wrench_axes(sensor["noise_power"], sensor["torque_noise_power"]),
        sensor_bias=_wrench_axes(sensor["bias"], sensor["torque_bias"]),
        sensor_seed=sensor["seed"],
        sensor_force_range=sensor["force_range"],
        sensor_torque_range=sensor["torque_range"],
        sensor_faults=sensor["faults"],
        sensor_rate_check=sensor["rate_check"],
        sensor_rate_check_stiffness=sensor["rate_check_stiffness"],
        controller=controller_spec,
        motion_frame=motion["frame"],
        waypoints=motion["waypoints"],
        metrics=MetricsSpec(metrics["free_window"], metrics["contact_window"], metrics["protocol"]),
        safety=SafetySpec(**v["safety"]),
        source=source,
        engine=engine,
        engine_settings=engine_settings,
    )
    return apply_protocol(spec)  # "held": the contact hold the predictions are checked on


def held_contact(
    spec: ScenarioSpec, *, approach: float = APPROACH_S, hold: float = HOLD_S
) -> ScenarioSpec:
    """``spec`` made into a measurement of the contact's growth rate, the held protocol
    (:func:`~unified_ic.scenarios.protocol.held_timing`: the motion up to its deepest
    waypoint, approached over ``approach`` [s], then held for ``hold`` [s])."""
    timing = held_timing(
        spec.waypoints, spec.dt, spec.metrics.free_window, name=spec.name,
        approach=approach, hold=hold,
    )  # fmt: skip
    metrics = dataclasses.replace(
        spec.metrics, free_window=timing.free_window, contact_window=timing.contact_window,
        protocol="held",
    )  # fmt: skip
    return dataclasses.replace(
        spec, waypoints=timing.waypoints, duration=timing.duration, metrics=metrics
    )


def apply_protocol(spec: ScenarioSpec) -> ScenarioSpec:
    """``spec`` measured with its ``metrics.protocol`` (:mod:`~unified_ic.scenarios.protocol`).

    Raises:
        UnknownNameError: An unknown protocol (the message lists the protocols).
        InvalidParameterError: The held protocol of a motion that does not move down, or
            one longer than a run may be.
    """
    protocol = spec.metrics.protocol
    if protocol not in PROTOCOLS:
        raise UnknownNameError("metrics.protocol", protocol, PROTOCOLS)
    if protocol == "plain":
        return spec
    held = held_contact(spec)
    if held.duration / held.dt > MAX_SAMPLES:
        raise InvalidParameterError(
            "metrics.protocol", protocol,
            f"a run of at most {MAX_SAMPLES:g} samples: the held contact takes "
            f"{held.duration:g} s of world.dt = {held.dt:g} s",
        )  # fmt: skip
    return held
