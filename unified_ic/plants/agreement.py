"""How far the simulated arm is from the controller's model of it, and what the probe feels.

Every engine (:mod:`unified_ic.plants.engines`) and Pinocchio load the same derived URDF
(:mod:`unified_ic.robots.urdf`), so their mass matrices, gravity torques and accelerations
agree to rounding; these checks measure it for any robot and engine (a new robot file is
checked before it is trusted), and measure the contact stiffness the probe feels on a table.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from unified_ic.models.reach import arm_length, conditioning
from unified_ic.models.robot import RobotModel
from unified_ic.plants.calibration import StiffnessMeasurement, measure_probe_stiffness
from unified_ic.plants.engines import DEFAULT_ENGINE, arm_world
from unified_ic.plants.engines import engine as engine_named
from unified_ic.plants.table import Table
from unified_ic.validation import check_positive

__all__ = ["ModelAgreement", "RobotCheck", "check_model", "felt_stiffness", "model_agreement"]


@dataclass(frozen=True)
class ModelAgreement:
    """Largest relative errors of an engine against Pinocchio over the sampled postures.

    Attributes:
        postures: How many postures were compared.
        mass_matrix: max |M_engine - M| / max |M|.
        gravity: max |g_engine - g| / max |g|.
        one_step: max |(v1 - v0) / dt - aba(q, v, tau)| / max |aba|: one step without
            friction from a random velocity with random torques, against Pinocchio's forward
            dynamics (both engines step by semi-implicit Euler: the velocity change is exact).
    """

    postures: int
    mass_matrix: float
    gravity: float
    one_step: float


def _relative(measured: np.ndarray, expected: np.ndarray) -> float:
    return float(np.abs(measured - expected).max() / max(np.abs(expected).max(), 1e-300))


def model_agreement(
    robot: RobotModel,
    *,
    postures: int = 20,
    spread: float = 0.5,
    seed: int = 0,
    engine: str = DEFAULT_ENGINE,
) -> ModelAgreement:
    """Compare ``engine``'s mass matrix, gravity and one step with Pinocchio's at
    ``postures`` random postures within ``spread`` [rad] of the home posture (inside the
    joint limits)."""
    rng = np.random.default_rng(seed)
    world = arm_world(engine, robot, None, friction=False)
    data = robot.model.createData()
    nv = robot.nv
    low = np.maximum(robot.lower_limits, robot.home - spread)
    high = np.minimum(robot.upper_limits, robot.home + spread)
    mass_error = gravity_error = step_error = 0.0
    try:
        for _ in range(postures):
            q = low + (high - low) * rng.uniform(size=nv)
            mass, gravity = robot.joint_terms(q)
            engine_mass, engine_gravity = world.joint_terms(q)
            mass_error = max(mass_error, _relative(engine_mass, mass))
            gravity_error = max(gravity_error, _relative(engine_gravity, gravity))
            v = rng.normal(size=nv)
            torque = gravity + 0.05 * np.asarray(robot.settings.torque_limit) * rng.normal(size=nv)
            world.reset(q, v)
            world.step(torque)
            expected = pin.aba(robot.model, data, robot.configuration(q), v, torque)
            step_error = max(
                step_error, _relative((world.read_state()[1] - v) / world.dt, expected)
            )
    finally:
        world.close()
    return ModelAgreement(postures, mass_error, gravity_error, step_error)


def felt_stiffness(
    robot: RobotModel, stiffness: float, forces: Sequence[float], engine: str = DEFAULT_ENGINE
) -> StiffnessMeasurement:
    """The stiffness the probe feels in ``engine`` when it presses with ``forces`` [N] on a
    table of contact stiffness ``stiffness`` [N/m] whose top touches the probe at the home
    posture (friction off; :func:`~unified_ic.plants.calibration.measure_probe_stiffness`)."""
    check_positive("stiffness", stiffness)
    center = robot.frame_pose(robot.home).translation
    table = Table(
        height=float(center[2]) - robot.settings.tool.radius,
        center=(float(center[0]), float(center[1])), size=(0.3, 0.3), stiffness=stiffness,
    )  # fmt: skip
    world = arm_world(engine, robot, table, friction=False)
    try:
        return measure_probe_stiffness(world, forces)
    finally:
        world.close()


#: The largest relative errors :func:`check_model` accepts: the engine and Pinocchio load the
#: same file, so anything above rounding means they read it differently.
AGREEMENT_TOLERANCE = {"mass_matrix": 1e-6, "gravity": 1e-6, "one_step": 1e-5}
#: ... and the largest relative error of the stiffness the probe feels (PyBullet's; each
#: engine gives its own: :attr:`~unified_ic.plants.engines.Engine.felt_stiffness_tolerance`).
FELT_STIFFNESS_TOLERANCE = engine_named(DEFAULT_ENGINE).felt_stiffness_tolerance
#: ... and the largest angle [deg] of the probe off the vertical below its mount at home.
TOOL_DOWN_TOLERANCE_DEG = 5.0


@dataclass(frozen=True)
class RobotCheck:
    """The report of :func:`check_model` and of
    :func:`~unified_ic.scenarios.robot_check.check_robot` (its fields are JSON-ready).

    Attributes:
        robot: The robot's name; ``source`` its file.
        joints: Number of joints; ``pinocchio_nq`` Pinocchio's configuration size.
        continuous_joints: The joints without position limits.
        links_without_inertia: Links given zero inertia (they had no ``<inertial>``).
        home_probe_position_m: The probe centre at home [m].
        home_task_mass_kg: The largest apparent mass of the probe at home [kg].
        home_gravity_over_limit: The largest gravity torque at home over its joint's limit,
            ``home_gravity_joint`` that joint.
        mass_matrix_error, gravity_error, one_step_error: :class:`ModelAgreement`'s.
        felt_stiffness_n_per_m: What the probe feels on a table of
            ``felt_stiffness_set_n_per_m`` (the stiffest table checked).
        problems: What failed, one line each (empty: fit to run the scenarios).
        engine: The engine checked.
        felt_stiffness_checks: Each table's stiffness [N/m] and what the probe feels on it.
        felt_stiffness_tolerance: The largest relative error accepted there.
        home_conditioning: The Jacobian's conditioning at home (its smallest singular value,
            the linear rows divided by the arm's length ``arm_length_m``:
            :mod:`unified_ic.models.reach`).
        scenario_needs: What each scenario needs of the arm
            (:class:`~unified_ic.scenarios.needs_findings.ScenarioNeeds`), as dicts; their
            problems are also in ``problems``.
        warnings: What may make a run fail, one line each (not a failed check).
    """

    robot: str
    source: str
    joints: int
    pinocchio_nq: int
    continuous_joints: list[str]
    links_without_inertia: list[str]
    home_probe_position_m: list[float]
    home_task_mass_kg: float
    home_gravity_over_limit: float
    home_gravity_joint: str
    mass_matrix_error: float
    gravity_error: float
    one_step_error: float
    felt_stiffness_n_per_m: float
    felt_stiffness_set_n_per_m: float
    problems: list[str]
    engine: str = DEFAULT_ENGINE
    felt_stiffness_checks: list[list[float]] = field(default_factory=list)
    felt_stiffness_tolerance: float = FELT_STIFFNESS_TOLERANCE
    home_conditioning: float = float("nan")
    arm_length_m: float = float("nan")
    scenario_needs: list[dict[str, Any]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def engine_title(self) -> str:
        """The engine's name in reports."""
        return engine_named(self.engine).title


def check_model(robot: RobotModel, engine: str = DEFAULT_ENGINE) -> RobotCheck:
    """The checks of a robot's model and its simulation: its home posture (the probe's
    place, the task mass, the gravity torques against the limits, the tool pointing down,
    the Jacobian's conditioning), ``engine`` against Pinocchio (:func:`model_agreement`), and
    the stiffness the probe feels on the engine's tables
    (:attr:`~unified_ic.plants.engines.Engine.felt_stiffness`: 5e4 N/m on PyBullet, 3e3 and
    5e4 N/m on MuJoCo; :func:`felt_stiffness`). What the scenarios need of the arm is added
    above the plants, by :func:`unified_ic.scenarios.robot_check.check_robot` (``unified-ic
    robots --check``)."""
    from unified_ic.robots.urdf import links_without_inertia

    settings = robot.settings
    probe_position = robot.frame_pose(robot.home).translation
    gravity = np.abs(robot.joint_terms(robot.home)[1]) / np.array(settings.torque_limit)
    worst = int(np.argmax(gravity))
    agreement = model_agreement(robot, engine=engine)
    checked = engine_named(engine)
    presses = [
        (table, felt_stiffness(robot, table, (5.0, 10.0, 20.0), engine))
        for table in checked.felt_stiffness
    ]
    stiffness, felt = presses[-1][0], presses[-1][1].stiffness
    problems = [
        f"{name.replace('_', ' ')}: relative error {getattr(agreement, name):.1e} > {limit:g}"
        for name, limit in AGREEMENT_TOLERANCE.items()
        if not getattr(agreement, name) <= limit
    ]
    home = robot.home  # inside the joint limits (the model checks it)
    hang = robot.frame_pose(home, settings.tool.parent).translation - probe_position
    tilt = math.degrees(math.atan2(math.hypot(hang[0], hang[1]), hang[2]))
    if np.linalg.norm(settings.tool.position) > 0.0 and tilt > TOOL_DOWN_TOLERANCE_DEG:
        problems.append(
            f"the tool does not point down at home: the probe is {tilt:.1f} deg off the "
            f"vertical below {settings.tool.parent} (the scenarios press along -z)"
        )
    if gravity[worst] >= 1.0:
        problems.append(f"gravity at home exceeds the torque limit of {settings.arm_joints[worst]}")
    problems += _press_problems(presses, checked.felt_stiffness_tolerance)
    continuous = zip(settings.arm_joints, robot.coordinates.continuous, strict=True)
    length = arm_length(robot.model, robot.task_frame_id, robot.configuration(home))
    data = robot.model.createData()
    return RobotCheck(
        robot=settings.name,
        source=settings.source,
        joints=robot.nv,
        pinocchio_nq=robot.model.nq,
        continuous_joints=[name for name, flag in continuous if flag],
        links_without_inertia=links_without_inertia(settings),
        home_probe_position_m=[float(v) for v in probe_position],
        home_task_mass_kg=robot.home_task_mass,
        home_gravity_over_limit=float(gravity[worst]),
        home_gravity_joint=settings.arm_joints[worst],
        mass_matrix_error=agreement.mass_matrix,
        gravity_error=agreement.gravity,
        one_step_error=agreement.one_step,
        felt_stiffness_n_per_m=felt,
        felt_stiffness_set_n_per_m=stiffness,
        problems=problems,
        engine=engine,
        felt_stiffness_checks=[[table, press.stiffness] for table, press in presses],
        felt_stiffness_tolerance=checked.felt_stiffness_tolerance,
        home_conditioning=conditioning(
            robot.model, data, robot.configuration(home), robot.task_frame_id, length
        ),
        arm_length_m=length,
    )


def _press_problems(
    presses: Sequence[tuple[float, StiffnessMeasurement]], tolerance: float
) -> list[str]:
    """The problems of the probe's presses on tables of known stiffness: no stiffness, or
    one more than ``tolerance`` (relative) off."""
    problems = []
    for table, press in presses:
        value = press.stiffness
        if not math.isfinite(value):
            depths = ", ".join(f"{1e3 * d:.3g}" for d in press.penetrations)
            problems.append(
                f"the probe's press on a {table:g} N/m table gives no stiffness (penetrations "
                f"{depths} mm under {', '.join(f'{f:.3g}' for f in press.forces)} N)"
            )
        elif not abs(value / table - 1.0) <= tolerance:
            problems.append(
                f"the probe feels {value:.7g} N/m on a {table:g} N/m table (relative error "
                f"{value / table - 1.0:.1e}, at most {tolerance:g})"
            )
    return problems
