"""Scenario files: declarative TOML, parsed strictly into validated settings.

A scenario names the robot (and the controller model's uncertainty), the world (table,
patches, friction), the sensor (delay, noise), the controller and its gains, the motion of
the virtual equilibrium and the duration. Unknown keys, wrong types and values out of range
raise a one-line error naming the key, the value and what is allowed. ``--set KEY=VALUE``
overrides are applied to the raw table before validation, so they are checked the same way.
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.robots.settings import SettingsFileError
from unified_ic.scenarios.kinds import controller_kind, controller_kinds
from unified_ic.scenarios.schema import PatchSpec, parse_value, section

__all__ = [
    "DT_RANGE",
    "MAX_SAMPLES",
    "ControllerSpec",
    "MetricsSpec",
    "PatchSpec",
    "ScenarioSpec",
    "apply_overrides",
    "parse_scenario",
    "read_scenario_table",
]

#: Allowed sampling periods ``world.dt`` [s] (PyBullet steps at the control period).
DT_RANGE = (1e-5, 0.01)
#: Most samples (duration / world.dt) of a run: the log holds about 100 numbers a sample.
MAX_SAMPLES = 2_000_000

# key -> (type, default), the types of unified_ic.scenarios.schema; each registered controller
# kind with settings adds its table [controller.<kind>] (see _schema)
_BASE_SCHEMA: dict[str, Any] = {
    "name": ("str", ""),
    "description": ("str", ""),
    "duration": ("positive", None),
    "robot": {
        "name": ("str", "panda"),
        "model_inertia_scale": ("positive", 1.0),
        "payload_mass": ("nonneg", 0.0),
        "friction_scale": ("nonneg", 1.0),
    },
    "world": {
        "dt": ("positive", 1e-3),
        "table": {
            "height": ("float", 0.3),
            "center": ("vec2", (0.5, 0.0)),
            "size": ("vec2", (0.6, 0.8)),
            "thickness": ("positive", 0.05),
            "stiffness": ("positive", 5e4),
            "damping": ("nonneg_or_none", None),
            "lateral_friction": ("nonneg", 0.5),
            "patches": ("patches", ()),
        },
    },
    "sensor": {
        "delay": ("nonneg", 0.0),
        "noise_power": ("nonneg", 0.0),
        "bias": ("float", 0.0),
        "torque_noise_power": ("nonneg_or_none", None),
        "torque_bias": ("float_or_none", None),
        "seed": ("seed", 0),
    },
    "controller": {
        "kind": ("str", "hybrid"),
        "n": ("fraction", 0.5),
        "delta": ("positive", 0.02),
        "reset_map": ("str", "continuous"),
        "impedance": {
            "stiffness": ("vec6_nonneg", (800.0, 800.0, 800.0, 30.0, 30.0, 30.0)),
            "damping_ratio": ("positive", 0.7),
            "inertia": ("inertia", "model"),
        },
        "position_loop": {
            "bandwidth": ("positive", 100.0),
            "damping_ratio": ("positive", 0.7),
        },
        "nullspace": {
            "stiffness": ("nonneg", 10.0),
            "damping": ("nonneg", 1.0),
        },
        "limits": {
            "torque": ("bool", True),
            "torque_rate": ("bool", True),
        },
    },
    "motion": {
        "frame": ("str", "start"),
        "waypoints": ("waypoints", None),
    },
    "metrics": {
        "free_window": ("window", None),
        "contact_window": ("window", None),
    },
}


@dataclass(frozen=True)
class ControllerSpec:
    """The controller of a scenario (gains in SI units; see the schema in this module)."""

    kind: str
    n: float
    delta: float
    reset_map: str
    impedance_stiffness: tuple[float, ...]
    impedance_damping_ratio: float
    impedance_inertia: str | tuple[float, ...]
    position_bandwidth: float
    position_damping_ratio: float
    nullspace_stiffness: float
    nullspace_damping: float
    torque_limits: bool
    torque_rate_limits: bool
    #: each registered kind's own table ``[controller.<kind>]`` (for the kinds that have one)
    settings: Mapping[str, Mapping[str, Any]]


@dataclass(frozen=True)
class MetricsSpec:
    """Time windows [s] over which the summary metrics are taken."""

    free_window: tuple[float, float]
    contact_window: tuple[float, float]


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
    controller: ControllerSpec
    motion_frame: str
    waypoints: tuple[tuple[float, tuple[float, float, float]], ...]
    metrics: MetricsSpec
    source: str


def read_scenario_table(path: Path) -> dict[str, Any]:
    """The raw TOML table of a scenario file."""
    try:
        return tomllib.loads(path.read_text())
    except OSError as error:
        raise SettingsFileError(path, f"cannot be read ({error.strerror})") from None
    except tomllib.TOMLDecodeError as error:
        raise SettingsFileError(path, f"is not valid TOML ({error})") from None
    except UnicodeDecodeError:
        raise SettingsFileError(path, "is not a text (UTF-8) file") from None


def _schema() -> dict[str, Any]:
    """The scenario schema with the table of every registered kind that has settings."""
    schema = dict(_BASE_SCHEMA)
    controller = dict(schema["controller"])
    for name in controller_kinds():
        kind = controller_kind(name)
        if kind.settings:
            if name in controller:
                raise InvalidParameterError(
                    "controller kind", name, "a name that no controller setting has"
                )
            controller[name] = dict(kind.settings)
    schema["controller"] = controller
    return schema


def _schema_at(keys: list[str]) -> Any:
    node: Any = _schema()
    for depth, key in enumerate(keys):
        if not isinstance(node, dict) or key not in node:
            where = ".".join(keys[:depth]) or "the top level"
            allowed = list(node) if isinstance(node, dict) else []
            raise UnknownNameError(f"scenario key in {where}", ".".join(keys), allowed)
        node = node[key]
    return node


def apply_overrides(table: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A copy of ``table`` with ``KEY=VALUE`` overrides applied (KEY dotted, VALUE TOML).

    Raises:
        InvalidParameterError: An override without ``=``.
        UnknownNameError: A key the scenario schema does not have (the message lists the
            keys allowed at that level).
    """
    result = copy.deepcopy(dict(table))
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise InvalidParameterError("--set", item, "KEY=VALUE, e.g. controller.n=0.65")
        keys = key.strip().split(".")
        if isinstance(_schema_at(keys), dict):
            raise InvalidParameterError(
                "--set", item, f"a value key below {key.strip()} (it is a table)"
            )
        node = result
        for part in keys[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise InvalidParameterError("--set", item, f"{part} to be a table in the file")
            node = child
        node[keys[-1]] = parse_value(text.strip())
    return result


def _wrench_axes(force: float, torque: float | None) -> tuple[float, ...]:
    """Per-axis values of the six wrench axes: ``force`` on the forces, ``torque`` (default
    the same number) on the moments."""
    return (force,) * 3 + ((force if torque is None else torque),) * 3


def _check_timing(duration: float, dt: float, delay: float, controller: dict[str, Any]) -> None:
    """``world.dt`` and ``duration`` in range; the delay and the switching period whole
    numbers of samples of ``world.dt`` (named in the message: it may be the one to change)."""
    low, high = DT_RANGE
    if not low <= dt <= high:
        raise InvalidParameterError("world.dt", dt, f"{low:g} <= world.dt <= {high:g} s")
    if duration / dt > MAX_SAMPLES:
        raise InvalidParameterError(
            "duration", duration,
            f"at most {MAX_SAMPLES:g} samples of world.dt = {dt:g} s "
            f"(duration <= {MAX_SAMPLES * dt:g} s)",
        )  # fmt: skip
    periods = [("sensor.delay", delay)] if delay > 0.0 else []
    if controller_kind(controller["kind"]).switches:
        periods.append(("controller.delta", controller["delta"]))
    for key, value in periods:
        count = round(value / dt)
        if count < 1 or abs(count * dt - value) > 1e-9 * max(value, dt):
            raise InvalidParameterError(
                key, value, f"a whole number of samples of world.dt = {dt:g} s"
            )


def parse_scenario(table: Mapping[str, Any], source: str = "") -> ScenarioSpec:
    """Validate a raw scenario table (after overrides) into a :class:`ScenarioSpec`."""
    v = section(dict(table), _schema(), "")
    controller, robot, world, sensor = v["controller"], v["robot"], v["world"], v["sensor"]
    table_values, motion, metrics = world["table"], v["motion"], v["metrics"]
    controller_kind(controller["kind"])  # an unknown kind lists the registered ones
    if motion["frame"] not in ("start", "world"):
        raise UnknownNameError("motion.frame", motion["frame"], ("start", "world"))
    kinds = [controller_kind(name) for name in controller_kinds()]
    settings = {kind.name: controller[kind.name] for kind in kinds if kind.settings}
    for kind in kinds:
        if kind.check is not None and kind.name in settings:
            kind.check(settings[kind.name])
    duration, dt = v["duration"], world["dt"]
    _check_timing(duration, dt, sensor["delay"], controller)
    for key in ("free_window", "contact_window"):
        if metrics[key][1] > duration + 1e-12:
            raise InvalidParameterError(
                f"metrics.{key}", list(metrics[key]), f"within the duration {duration:g} s"
            )
        if metrics[key][1] - metrics[key][0] < world["dt"] * (1.0 - 1e-9):
            raise InvalidParameterError(
                f"metrics.{key}", list(metrics[key]), f"at least world.dt = {world['dt']:g} s long"
            )
    impedance, loop = controller["impedance"], controller["position_loop"]
    nullspace, limits = controller["nullspace"], controller["limits"]
    name = v["name"] or Path(source).stem
    if "/" in name or "\\" in name or name in (".", ".."):
        raise InvalidParameterError(
            "name", name, "a folder name without '/' or '\\', not '.' or '..' (it names the output)"
        )
    return ScenarioSpec(
        name=name,
        description=v["description"],
        duration=duration,
        robot=robot["name"],
        model_inertia_scale=robot["model_inertia_scale"],
        payload_mass=robot["payload_mass"],
        friction_scale=robot["friction_scale"],
        dt=world["dt"],
        table_height=table_values["height"],
        table_center=table_values["center"],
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
        controller=ControllerSpec(
            kind=controller["kind"],
            n=controller["n"],
            delta=controller["delta"],
            reset_map=controller["reset_map"],
            impedance_stiffness=impedance["stiffness"],
            impedance_damping_ratio=impedance["damping_ratio"],
            impedance_inertia=impedance["inertia"],
            position_bandwidth=loop["bandwidth"],
            position_damping_ratio=loop["damping_ratio"],
            nullspace_stiffness=nullspace["stiffness"],
            nullspace_damping=nullspace["damping"],
            torque_limits=limits["torque"],
            torque_rate_limits=limits["torque_rate"],
            settings=settings,
        ),
        motion_frame=motion["frame"],
        waypoints=motion["waypoints"],
        metrics=MetricsSpec(metrics["free_window"], metrics["contact_window"]),
        source=source,
    )
