"""The case study's controllers, built by the registry of controller kinds.

Every kind of :mod:`unified_ic.scenarios.kinds` runs on the paper's 1-DoF mass: the case
study gives the kinds its laws (:func:`law_parts`: the target impedance of Section IV-A with
:math:`M_d = \\hat m`, the position loop :math:`k_p, k_d`) and a ``[controller]`` table
(:func:`controller_spec`: the kind, ``n``, ``delta``, the handover and the kinds' own
settings, validated as a scenario's). The adaptive kind's stiffness is ``"known"`` (the
environment's profile, Fig. 15's first law) or ``"estimated"`` (recursive least squares,
:class:`~unified_ic.controllers.RecursiveStiffnessEstimator`), with the paper's
:math:`n = 1 - k_e / 2500` N/m.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from unified_ic.casestudy.parameters import NOMINAL, CaseStudyParameters
from unified_ic.controllers import (
    AdmittanceController,
    DutyCycleSchedule,
    HybridController,
    ImpedanceController,
    InteractionController,
    RecursiveStiffnessEstimator,
)
from unified_ic.gains import PositionLoopGains, TargetImpedance
from unified_ic.scenarios.controller_section import (
    ControllerSpec,
    controller_schema,
    parse_controller,
)
from unified_ic.scenarios.kinds import LawParts, controller_kind, controller_kinds
from unified_ic.scenarios.schema import section

__all__ = [
    "CASE_STUDY_SETTINGS",
    "Stiffness",
    "build_controller",
    "controller_spec",
    "law_parts",
    "target_impedance",
]

Stiffness = float | Callable[[float], float]

#: The case study's own settings of the kinds (the paper's adaptive law, Figs. 12-15:
#: n = 1 - k_e / 2500 N/m, the recursive estimate's prior 2500 N/m, k_e known).
CASE_STUDY_SETTINGS: dict[str, dict[str, Any]] = {
    "adaptive": {"reference_stiffness": 2500.0, "prior": 2500.0, "stiffness": "known"},
}


def target_impedance(params: CaseStudyParameters) -> TargetImpedance:
    """:math:`M_d, D_d, K_d` of the case study."""
    return TargetImpedance(params.desired_inertia, params.desired_damping, params.K_d)


def law_parts(params: CaseStudyParameters, stiffness: Stiffness | None = None) -> LawParts:
    """The case study's laws for the registry's builders; ``stiffness`` is the environment's
    :math:`k_e` [N/m] (constant or a profile), known to an adaptive law that asks for it."""
    target = target_impedance(params)
    impedance = ImpedanceController(target, params.dt)
    admittance = AdmittanceController(
        target, PositionLoopGains(params.k_p, params.position_damping), params.dt
    )
    known: Callable[[float], float] | None = None
    if stiffness is not None:
        known = stiffness if callable(stiffness) else (lambda t, k=float(stiffness): k)

    def estimator(settings: Mapping[str, Any]) -> RecursiveStiffnessEstimator:
        return RecursiveStiffnessEstimator(
            params.dt, time_constant=settings["time_constant"], prior=settings["prior"]
        )

    return LawParts(impedance, admittance, params.dt, (1.0,), estimator, known)


def controller_spec(
    kind: str,
    params: CaseStudyParameters = NOMINAL,
    *,
    n: float = 0.5,
    delta: float = 0.02,
    settings: Mapping[str, Mapping[str, Any]] | None = None,
) -> ControllerSpec:
    """The ``[controller]`` table of the case study for ``kind``, validated as a scenario's:
    ``n``, ``delta``, the parameters' handover, and the kinds' settings
    (:data:`CASE_STUDY_SETTINGS` with ``settings`` over them, ``{kind: {key: value}}``)."""
    kinds = [controller_kind(name) for name in controller_kinds()]
    controller_kind(kind)  # an unknown kind lists the registered ones
    table: dict[str, Any] = {
        "kind": kind, "n": n, "delta": delta, "handover_time": params.handover_time,
    }  # fmt: skip
    for name, defaults in CASE_STUDY_SETTINGS.items():
        table[name] = dict(defaults)
    for name, given in (settings or {}).items():
        table.setdefault(name, {}).update(given)
    values = section(table, controller_schema(kinds), "controller")
    return parse_controller(values, kinds)


def build_controller(
    kind: str,
    params: CaseStudyParameters = NOMINAL,
    *,
    n: float = 0.5,
    delta: float = 0.02,
    stiffness: Stiffness | None = None,
    settings: Mapping[str, Mapping[str, Any]] | None = None,
    schedule: DutyCycleSchedule | None = None,
) -> InteractionController:
    """A case-study controller of the registered ``kind``.

    Args:
        kind: A registered kind (:func:`~unified_ic.scenarios.kinds.controller_kinds`).
        params: Case-study parameters.
        n: Duty cycle of a kind with a fixed one.
        delta: Switching period [s] of a switching kind.
        stiffness: The environment's :math:`k_e` [N/m] (constant or profile), known to
            ``adaptive`` with ``stiffness = "known"`` (the default here).
        settings: The kinds' own settings over :data:`CASE_STUDY_SETTINGS`, e.g.
            ``{"adaptive": {"stiffness": "estimated"}}``.
        schedule: Replaces a hybrid controller's duty-cycle schedule (a recording wrapper).
    """
    spec = controller_spec(kind, params, n=n, delta=delta, settings=settings)
    controller, _ = controller_kind(kind).build(spec, law_parts(params, stiffness))
    if schedule is not None and isinstance(controller, HybridController):
        controller.schedule = schedule
        controller.clock.reset()
    return controller
