r"""The scenario gains derived from the robot's model where a scenario says ``"auto"``: the
rotational target stiffness and the null-space posture's gains, each the nominal value of
:mod:`unified_ic.scenarios.controller_section` where the arm holds it at the sampling rate,
lowered where it does not (:mod:`unified_ic.controllers.model_gains` says how). The other
gains are the scenario's constants, or derived by their law itself (the inner position
loop's :math:`K_p = \omega^2 \Lambda(q)`, the target damping from :math:`\Lambda` at home).
"""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.model_gains import home_nullspace_gains, limited_stiffness
from unified_ic.models.robot import RobotModel
from unified_ic.scenarios.controller_section import AUTO, NOMINAL_NULLSPACE, NOMINAL_STIFFNESS
from unified_ic.scenarios.spec import ScenarioSpec

__all__ = ["impedance_stiffness", "nullspace_gains"]


def impedance_stiffness(spec: ScenarioSpec, model: RobotModel) -> tuple[float, ...]:
    r"""The scenario's target stiffness :math:`K_d` on ``model`` [N/m, N m/rad]: its numbers,
    and each ``"auto"`` entry :data:`~unified_ic.scenarios.controller_section.
    NOMINAL_STIFFNESS`'s, lowered where the target inertia at home (:math:`\Lambda` or the
    scenario's) cannot hold it at the sampling rate
    (:func:`~unified_ic.controllers.model_gains.limited_stiffness`)."""
    c = spec.controller
    given = c.impedance_stiffness
    if AUTO not in given:
        return tuple(float(v) for v in given)
    nominal = [NOMINAL_STIFFNESS[i] if v == AUTO else float(v) for i, v in enumerate(given)]
    inertia = (
        model.compute(model.home, np.zeros(model.nv)).task_inertia
        if c.impedance_inertia == "model" else np.diag(c.impedance_inertia)
    )  # fmt: skip
    return limited_stiffness(inertia, nominal, [v == AUTO for v in given], spec.dt)


def nullspace_gains(spec: ScenarioSpec, model: RobotModel) -> tuple[float, float]:
    """The null-space posture's :math:`(K_n, D_n)` on ``model`` [N m/rad, N m s/rad]: the
    scenario's numbers, an ``"auto"`` one :data:`~unified_ic.scenarios.controller_section.
    NOMINAL_NULLSPACE`'s, lowered where the null-space inertia at home cannot hold it
    (:func:`~unified_ic.controllers.model_gains.limited_nullspace_gains`)."""
    c = spec.controller
    given = (c.nullspace_stiffness, c.nullspace_damping)
    if AUTO not in given:
        return float(given[0]), float(given[1])
    limited = home_nullspace_gains(model, spec.dt, *NOMINAL_NULLSPACE)
    stiffness, damping = (limited[i] if v == AUTO else float(v) for i, v in enumerate(given))
    return stiffness, damping
