"""What a scenario needs of an arm (:class:`ScenarioNeeds`, which
:func:`~unified_ic.scenarios.robot_needs.scenario_needs` measures), and its problems and
warnings, each one line naming what fails, by how much, and the fix."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from unified_ic.controllers.model_gains import fastest_mode, limited_stiffness, sampled_mode_limit
from unified_ic.models.friction_lag import FRICTION_CERTAIN, FRICTION_WARNING
from unified_ic.models.reach import CONDITIONING_WARNING
from unified_ic.models.robot import RobotModel
from unified_ic.scenarios.controller_section import AUTO, NOMINAL_STIFFNESS
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.validation import FloatArray

__all__ = ["RESET_NOISE_WARNING", "ScenarioNeeds", "findings"]

#: The reset's noise jump (``reset_noise_jump``) from which the hybrids may ring: the xArm7's
#: 0.067 rad keeps them stable, Tiago's arm without its hand, 0.77 rad, rings in contact
#: (and is stable without the sensor's noise), docs/robots.md.
RESET_NOISE_WARNING = 0.2


@dataclass(frozen=True)
class ScenarioNeeds:
    """What one scenario needs of an arm, and what the arm offers (JSON-ready).

    Attributes:
        scenario: The scenario's name.
        reached: The probe follows the whole motion inside the joint limits.
        stopped_at_m: Where it stops (an offset from the probe at home [m]), if not.
        conditioning: The smallest :math:`\\sigma` along the motion, ``conditioning_at_m``
            where.
        task_inertia_min: The smallest eigenvalue of :math:`\\Lambda` along the motion [kg,
            kg m^2], ``task_inertia_at_m`` where.
        stiffness: The target stiffness :math:`K_d` the scenario gives this arm [N/m,
            N m/rad] (its "auto" entries resolved); ``nullspace`` its :math:`(K_n, D_n)`.
        fastest_mode: :math:`\\omega_{max} \\Delta t` of :math:`K_d` on :math:`\\Lambda` where
            it is smallest (stable below :func:`~unified_ic.controllers.model_gains.
            sampled_mode_limit`, 1.04 for a damping ratio 0.7).
        free_space_radius: Each law's per-sample (hybrid: per-period) spectral radius in
            free space (stable below 1).
        gravity_over_limit: The largest gravity torque along the motion over its limit,
            ``gravity_joint`` whose.
        friction_lag_m: The probe's lag behind its reference in z at the deepest point
            [m], ``press_depth_m`` how far the reference goes into the table there
            (``None`` without a press).
        table_clearance_m: The least height [m] of a link above the table along the motion
            (the lowest corner of a box around its collision shapes, the probe's aside;
            ``inf`` if none is over the table).
        reset_noise_jump: The standard deviation of the jump the reset map (11) gives the
            admittance filter's state from the wrist sensor's noise, :math:`K_p^{-1}
            \tilde F` with :math:`K_p = \\omega^2 \\Lambda`, along the smallest eigenvalue's
            direction of :math:`\\Lambda` [rad or m].
    """

    scenario: str
    reached: bool
    stopped_at_m: list[float] | None
    conditioning: float
    conditioning_at_m: list[float]
    task_inertia_min: float
    task_inertia_at_m: list[float]
    stiffness: list[float]
    nullspace: list[float]
    fastest_mode: float
    free_space_radius: dict[str, float]
    gravity_over_limit: float
    gravity_joint: str
    friction_lag_m: float | None
    press_depth_m: float | None
    table_clearance_m: float
    reset_noise_jump: float = 0.0
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _place(offset: list[float]) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in offset) + ") m from the probe's start"


def findings(
    needs: ScenarioNeeds, spec: ScenarioSpec, model: RobotModel, light_inertia: FloatArray
) -> tuple[list[str], list[str]]:
    """The problems (a run fails) and warnings (a run may fail) of ``needs``;
    ``light_inertia`` is :math:`\\Lambda` where its smallest eigenvalue is smallest."""
    name, problems, warnings = needs.scenario, [], []
    if not needs.reached and needs.stopped_at_m is not None:
        problems.append(
            f"{name}: from this home the probe cannot follow the motion inside the joint "
            f"limits (it stops at {_place(needs.stopped_at_m)}): choose another home "
            "(`unified-ic robots --new` finds one that reaches the scenarios' motions)"
        )
    unstable = [law for law, radius in needs.free_space_radius.items() if not radius < 1.0]
    if unstable:
        problems.append(_unstable(needs, spec, model, light_inertia, unstable))
    if needs.gravity_over_limit >= 1.0:
        problems.append(
            f"{name}: gravity along the motion exceeds the torque limit of "
            f"{needs.gravity_joint} ({needs.gravity_over_limit:.0%} of it): a posture the "
            "arm can hold (another home) or a lighter tool"
        )
    if needs.conditioning < CONDITIONING_WARNING:
        warnings.append(
            f"{name}: the motion comes near a singularity (conditioning "
            f"{needs.conditioning:.3f} at {_place(needs.conditioning_at_m)}, below "
            f"{CONDITIONING_WARNING:g}): joint friction holds the probe further off there; a "
            "home of `unified-ic robots --new` keeps away from it"
        )
    if needs.reset_noise_jump >= RESET_NOISE_WARNING:
        warnings.append(
            f"{name}: each switch's reset map (11) turns the wrist sensor's noise into a jump "
            f"of the admittance filter's state of {needs.reset_noise_jump:.2g} (rad or m) "
            f"along the task inertia's lightest direction ({needs.task_inertia_min:.2g}; "
            f"K_p = omega^2 Lambda): the hybrids may ring in contact, or diverge where no joint "
            "friction damps the jumps; a quieter sensor "
            "(sensor.noise_power, sensor.torque_noise_power) or a heavier tool (tool.mass)"
        )
    if needs.table_clearance_m < 0.0:
        warnings.append(
            f"{name}: a link's collision shapes come {-1e3 * needs.table_clearance_m:.0f} mm "
            "below the table's top over it along the motion (a box around them): it may touch "
            "the table (other contact); choose another home (`unified-ic robots --new` keeps "
            "the links 2 cm above it)"
        )
    lag, depth = needs.friction_lag_m, needs.press_depth_m
    if lag is not None and depth is not None and lag >= FRICTION_WARNING * depth:
        need = needs.stiffness[2] * lag / depth
        certain = lag >= FRICTION_CERTAIN * depth
        (problems if certain else warnings).append(
            f"{name}: joint friction {'holds' if certain else 'may hold'} the probe "
            f"{1e3 * lag:.1f} mm above its reference where it presses, which goes "
            f"{1e3 * depth:.0f} mm into the table: impedance, and the hybrids (each switch "
            f"restarts the admittance filter where the probe is), {'will' if certain else 'may'} "
            f"stop short of the table (no contact); raise controller.impedance.stiffness[2] "
            f"above {need:.3g} N/m, lower the friction or keep the motion away from a singularity"
        )
    return problems, warnings


def _unstable(
    needs: ScenarioNeeds,
    spec: ScenarioSpec,
    model: RobotModel,
    inertia: FloatArray,
    laws: list[str],
) -> str:
    """The problem of the laws unstable in free space: the cause and the fix."""
    radii = ", ".join(f"{law} {needs.free_space_radius[law]:.3g}" for law in laws)
    head = (
        f"{needs.scenario}: {' and '.join(laws)} unstable in free space at "
        f"{1.0 / spec.dt:.4g} Hz on this arm (spectral radius {radii})"
    )
    limit = sampled_mode_limit(spec.controller.impedance_damping_ratio)
    if "admittance" in laws:
        return (
            f"{head}: lower controller.position_loop.bandwidth "
            f"({spec.controller.position_bandwidth:g} rad/s)"
        )
    if needs.fastest_mode < limit:
        return f"{head}: the switching itself; change controller.n or controller.delta"
    stiffness = np.diag(needs.stiffness)
    _, direction = fastest_mode(inertia, stiffness)
    k = float(direction @ stiffness @ direction)
    have = float(direction @ inertia @ direction)
    need = k * (spec.dt / limit) ** 2
    rotation = np.linalg.norm(direction[3:]) >= np.linalg.norm(direction[:3])
    if not rotation:
        ceiling = needs.stiffness[2] * (limit / needs.fastest_mode) ** 2
        return (
            f"{head}: the target stiffness {k:.3g} N/m needs a task mass of at least {need:.2g} "
            f"kg along its fastest mode, the arm has {have:.2g} kg: lower "
            f"controller.impedance.stiffness[0:3] below {ceiling:.3g} N/m or make the tool "
            "heavier (tool.mass)"
        )
    axis = direction[3:] / np.linalg.norm(direction[3:])
    about = (
        "about the tool axis" if abs(axis[2]) > 0.95
        else "about (" + ", ".join(f"{v:.2f}" for v in axis) + ")"
    )  # fmt: skip
    given = spec.controller.impedance_stiffness
    rotational = max(needs.stiffness[3:])
    ceiling = rotational * (limit / needs.fastest_mode) ** 2
    nominal = [NOMINAL_STIFFNESS[i] if v == AUTO else float(v) for i, v in enumerate(given)]
    home = model.compute(model.home, np.zeros(model.nv)).task_inertia
    auto = limited_stiffness(home, nominal, [False] * 3 + [True] * 3, spec.dt)[3]
    return (
        f"{head}: the rotational stiffness {rotational:.3g} N m/rad needs a task inertia of "
        f"at least {need:.2g} kg m^2 {about}, the arm has {have:.2g}: set "
        f'controller.impedance.stiffness[3:6] to "{AUTO}" ({auto:.3g} N m/rad on this arm) '
        f"or below {ceiling:.3g} N m/rad, or add the hand's mass to the tool (tool.mass)"
    )
