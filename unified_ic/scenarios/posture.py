"""The posture an arm's analysis is linearized at, and what the probe does in the contact
window: its scenario's impedance run in contact (:func:`contact_run`).

The run tells the analysis which question the scenario asks: the surface under the probe in
the contact window (the table, or a patch: its stiffness is the key the analysis varies) and
whether the probe slides there (the analysis' contact sticks).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from unified_ic.exceptions import InvalidParameterError, RunFailedError
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.validation import FloatArray

if TYPE_CHECKING:
    from unified_ic.models.robot import RobotModel

__all__ = [
    "SLIDING_FRACTION",
    "SLIDING_SPEED_M_PER_S",
    "TABLE_STIFFNESS_KEY",
    "ContactRun",
    "ContactSurface",
    "ContactWindow",
    "contact_posture",
    "contact_run",
    "probe_surface",
    "stiffness_key",
    "surface_under",
]

#: The scenario key of the table's own stiffness ...
TABLE_STIFFNESS_KEY = "world.table.stiffness"
#: The contact point slides when it moves along the table faster than this [m/s] (a sticking
#: contact creeps far slower: under 1 mm/s on MuJoCo's soft friction) ...
SLIDING_SPEED_M_PER_S = 0.005
#: ... and the probe slides in the contact window when it does so for at least this fraction
#: of the window's samples in contact.
SLIDING_FRACTION = 0.1


def stiffness_key(patch: int | None) -> str:
    """The scenario key of the stiffness of patch ``patch`` (``None``: the table's)."""
    return TABLE_STIFFNESS_KEY if patch is None else f"world.table.patches[{patch}].stiffness"


def surface_under(table: object, x: FloatArray, y: FloatArray) -> np.ndarray:
    """The patch of ``table`` (a :class:`~unified_ic.plants.table.Table`) under each point
    (``x``, ``y``) [m] of the world, -1 for the table itself (the first patch that holds the
    point, as the worlds take it)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    under = np.full(x.shape, -1)
    for index, patch in reversed(list(enumerate(getattr(table, "patches", ())))):
        inside = (np.abs(x - patch.center[0]) <= 0.5 * patch.size[0]) & (
            np.abs(y - patch.center[1]) <= 0.5 * patch.size[1]
        )
        under[inside] = index
    return under


@dataclass(frozen=True)
class ContactSurface:
    """The surface under the probe, whose stiffness the analysis varies.

    Attributes:
        key: Its stiffness's scenario key (:func:`stiffness_key`).
        name: ``"table"`` or the patch's name.
        stiffness: The scenario's value of that key [N/m].
        damping: Its contact damping [N s/m] (``None``: the world's default for the
            stiffness, :func:`~unified_ic.plants.table.default_damping`).
        friction: Its Coulomb friction coefficient (a patch without one: the table's).
    """

    key: str
    name: str
    stiffness: float
    damping: float | None
    friction: float


def probe_surface(spec: ScenarioSpec, model: RobotModel, posture: FloatArray) -> ContactSurface:
    """The :class:`ContactSurface` under the probe centre of ``model`` at ``posture`` [rad]
    on the scenario's table."""
    from unified_ic.scenarios.build import scenario_table

    x, y, _ = (float(v) for v in model.frame_pose(np.asarray(posture, dtype=float)).translation)
    index = int(surface_under(scenario_table(spec, model), np.array([x]), np.array([y]))[0])
    if index < 0:
        return ContactSurface(
            TABLE_STIFFNESS_KEY, "table", spec.table_stiffness, spec.table_damping,
            spec.table_friction,
        )  # fmt: skip
    patch = spec.patches[index]
    friction = spec.table_friction if patch.lateral_friction is None else patch.lateral_friction
    return ContactSurface(
        stiffness_key(index), patch.name, patch.stiffness, patch.damping, friction
    )


@dataclass(frozen=True)
class ContactWindow:
    """What the probe does in the contact window of the posture's run.

    Attributes:
        surfaces: For each surface's stiffness key the probe presses in the window, the
            fraction of the window's samples in contact it presses it.
        sliding_fraction: The fraction of those samples whose contact point moves along the
            table faster than :data:`SLIDING_SPEED_M_PER_S`.
        sliding_speed: The median speed of the contact point over those samples [m/s] (0 if
            none).
    """

    surfaces: dict[str, float] = field(default_factory=dict)
    sliding_fraction: float = 0.0
    sliding_speed: float = 0.0

    @property
    def slides(self) -> bool:
        """The probe slides for at least :data:`SLIDING_FRACTION` of the window."""
        return self.sliding_fraction >= SLIDING_FRACTION

    def caveats(self, key: str) -> list[str]:
        """One line for each way this window asks another question than the analysis of
        the stiffness ``key`` (a scenario key) answers: the probe slides in it (the
        analysis' contact sticks), or it presses other surfaces there too."""
        lines = []
        if self.slides:
            lines.append(
                f"the probe slides over {self.sliding_fraction:.0%} of the contact window "
                f"(median {100 * self.sliding_speed:.2g} cm/s): this is the border of a "
                "sticking contact (the analysis has no sliding friction; --protocol held "
                "measures the press without the slide)"
            )
        others = {name: share for name, share in self.surfaces.items() if name != key}
        if others:
            shares = ", ".join(f"{name} {share:.0%}" for name, share in others.items())
            lines.append(
                f"the probe also presses {shares} of the contact window: this is the border "
                f"of {key}, under it at the posture (the window's middle)"
            )
        return lines

    def to_dict(self) -> dict[str, object]:
        """JSON-ready."""
        return {
            "surfaces": dict(self.surfaces),
            "sliding_fraction": self.sliding_fraction,
            "sliding_speed_m_per_s": self.sliding_speed,
            "slides": self.slides,
        }


@dataclass(frozen=True)
class ContactRun:
    """The posture's run: :math:`q^*` [rad] and the :class:`ContactWindow`."""

    posture: FloatArray
    window: ContactWindow


def contact_posture(spec: ScenarioSpec) -> FloatArray:
    """:math:`q^*` of :func:`contact_run`."""
    return contact_run(spec).posture


def contact_run(spec: ScenarioSpec) -> ContactRun:
    """The scenario run with the impedance controller and without joint friction (the
    linear model has none; friction can hold a light arm off the table) to the end of its
    contact window: :math:`q^*` is its posture in the middle of the window (impedance holds
    the contact at every stiffness), and the window's samples say where the probe presses
    and whether it slides.

    Raises:
        RunFailedError: The run stopped before the middle of the window (it says how).
        InvalidParameterError: The probe is off the table there.
    """
    from unified_ic.scenarios.build import build_scenario
    from unified_ic.scenarios.runner import run_scenario

    start, end = spec.metrics.contact_window
    middle = 0.5 * (start + end)
    probe = dataclasses.replace(
        spec,
        duration=end,
        friction_scale=0.0,
        controller=dataclasses.replace(spec.controller, kind="impedance"),
    )
    setup = build_scenario(probe)
    try:
        result = run_scenario(probe, setup=setup)
    finally:
        setup.world.close()
    log = result.log
    at = round(middle / spec.dt)
    if len(log["t"]) < at + 1:  # it stopped early: say where and how
        raise RunFailedError(
            f"the analysis of scenario {spec.name!r} linearizes at the posture of its impedance "
            f"run (without joint friction) at t = {middle:g} s, but that run "
            f"{_early_end(spec, result.summary, log)}"
        )
    if not log["penetration"][at] > 0.0:
        raise InvalidParameterError(
            "scenario", spec.name, "one whose impedance run touches the table in its contact window"
        )
    return ContactRun(np.array(log["q"][at]), _window(spec, setup.world.table, log))


def _window(spec: ScenarioSpec, table: object, log: dict[str, FloatArray]) -> ContactWindow:
    """The :class:`ContactWindow` of a run's ``log`` on ``table``."""
    t, position = log["t"], log["x_ee"]
    start, end = spec.metrics.contact_window
    touching = (t >= start - 1e-9) & (t <= end + 1e-9) & (log["penetration"] > 0.0)
    if not touching.any():
        return ContactWindow()
    under = surface_under(table, position[:, 0], position[:, 1])[touching]
    keys, counts = np.unique(under, return_counts=True)
    surfaces = {
        stiffness_key(None if key < 0 else int(key)): float(count / touching.sum())
        for key, count in zip(keys, counts, strict=True)
    }
    # the contact point's speed along the table: the probe centre's (a sphere on a plane)
    speed = np.zeros(len(t))
    speed[1:] = np.hypot(*np.diff(position[:, :2], axis=0).T) / spec.dt
    moving = speed[touching] > SLIDING_SPEED_M_PER_S
    fraction = float(moving.mean())
    median = float(np.median(speed[touching][moving])) if moving.any() else 0.0
    return ContactWindow(surfaces, fraction, median)


def _early_end(spec: ScenarioSpec, summary: dict[str, object], log: dict[str, FloatArray]) -> str:
    """How a run that ended early ended, in words: its failure, its safety stop, or the
    bound its last sample crossed when it diverged (see :mod:`~unified_ic.scenarios.runner`)."""
    from unified_ic.robots import robot_settings
    from unified_ic.scenarios.runner import DIVERGENCE_ERROR_M, DIVERGENCE_VELOCITY_FACTOR

    if summary.get("failure"):
        return f"failed {summary['failure']}"
    if summary.get("stopped_by"):
        return f"made a safety stop at t = {summary['stopped_at_s']:.4g} s: {summary['stopped_by']}"
    if not len(log["t"]):
        return "diverged at its first sample"
    error = float(np.linalg.norm(log["x_ee"][-1] - log["x0"][-1]))
    settings = robot_settings(spec.robot)
    limits = np.array(settings.velocity_limit)
    joint = int(np.argmax(np.abs(log["dq"][-1]) / limits))
    if not np.all(np.isfinite(log["tau"][-1])):
        how = "its torque is not finite"
    elif error > DIVERGENCE_ERROR_M:
        how = f"the probe is {error:.3g} m from its reference (the bound: {DIVERGENCE_ERROR_M:g} m)"
    else:
        how = (
            f"{settings.arm_joints[joint]} moves at {abs(log['dq'][-1][joint]):.4g} rad/s, over "
            f"{DIVERGENCE_VELOCITY_FACTOR:g} times its velocity limit {limits[joint]:g} rad/s"
        )
    return f"diverged at t = {log['t'][-1]:.4g} s: {how}"
