"""The built-in controller kinds: impedance (3), admittance (4)+(6), the unified controller
(7) with a fixed duty cycle, and the adaptive one (n from the contact stiffness), registered
the first time the registry is read (:mod:`unified_ic.scenarios.kinds`). Builders import the
controllers when they run, so that the command line's ``--help`` stays light.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from unified_ic.exceptions import InvalidParameterError, UnknownNameError
from unified_ic.scenarios.kind_types import ControllerKind, LawParts

if TYPE_CHECKING:
    from unified_ic.gains import TargetImpedance

if TYPE_CHECKING:
    from unified_ic.scenarios.controller_section import ControllerSpec

__all__ = ["BUILTIN_KINDS", "linear_laws"]


def _impedance(spec: ControllerSpec, parts: LawParts) -> tuple[Any, None]:
    return parts.impedance, None


def _admittance(spec: ControllerSpec, parts: LawParts) -> tuple[Any, None]:
    return parts.admittance, None


def _hybrid(spec: ControllerSpec, parts: LawParts) -> tuple[Any, None]:
    from unified_ic.controllers import HybridController

    hybrid = HybridController(
        parts.impedance, parts.admittance, spec.delta, spec.n, reset_map=spec.reset_map,
        handover_time=spec.handover_time,
    )  # fmt: skip
    return hybrid, None


def _adaptive(spec: ControllerSpec, parts: LawParts) -> tuple[Any, Any]:
    from unified_ic.controllers import (
        ContactStiffnessEstimator,
        HybridController,
        KnownStiffness,
        StiffnessAdaptiveDutyCycle,
    )

    s = spec.settings["adaptive"]
    estimator: Any
    if s["stiffness"] == "known":
        if parts.known_stiffness is None:
            raise InvalidParameterError(
                "controller.adaptive.stiffness", "known",
                '"estimated" here (the true stiffness is known in a simulation of the case '
                "study only)",
            )  # fmt: skip
        estimator = KnownStiffness(parts.known_stiffness)
    elif parts.estimator is not None:
        estimator = parts.estimator(s)
    else:
        estimator = ContactStiffnessEstimator(
            parts.dt, parts.contact_normal, time_constant=s["time_constant"], prior=s["prior"],
            contact_force=s["contact_force"], space=parts.impedance.space,
        )  # fmt: skip
    schedule = StiffnessAdaptiveDutyCycle(
        estimator, s["reference_stiffness"], n_min=s["n_min"], n_max=s["n_max"]
    )
    hybrid = HybridController(
        parts.impedance, parts.admittance, spec.delta, schedule, reset_map=spec.reset_map,
        handover_time=spec.handover_time,
    )  # fmt: skip
    return hybrid, None if s["stiffness"] == "known" else estimator


def _check_adaptive(settings: Mapping[str, Any]) -> None:
    if settings["n_min"] > settings["n_max"]:
        raise InvalidParameterError(
            "controller.adaptive.n_min", settings["n_min"], f"<= n_max = {settings['n_max']:g}"
        )
    if settings["stiffness"] not in ("estimated", "known"):
        raise UnknownNameError(
            "controller.adaptive.stiffness", settings["stiffness"], ("estimated", "known")
        )


#: The built-in kinds, in the order the registry lists them.
BUILTIN_KINDS = (
    ControllerKind(
        "impedance",
        "impedance control, eq. (3): no force feedback",
        _impedance,
        linearization="impedance",
    ),
    ControllerKind(
        "admittance",
        "admittance control, eqs. (4) and (6)",
        _admittance,
        linearization="admittance",
    ),
    ControllerKind(
        "hybrid",
        "the unified controller, eq. (7): period delta, fixed duty cycle n",
        _hybrid,
        switches=True,
        fixed_duty_cycle=True,
        linearization="hybrid",
    ),
    ControllerKind(
        "adaptive",
        "the unified controller with n adapted to the contact stiffness estimated online",
        _adaptive,
        switches=True,
        settings={
            "reference_stiffness": ("positive", 1.5e5),  # [N/m]
            "n_min": ("fraction", 0.0),
            "n_max": ("fraction", 1.0),
            "time_constant": ("positive", 0.05, (0.0, 1e3)),  # [s]
            "prior": ("nonneg", 5e4),  # [N/m]
            "contact_force": ("positive", 2.0, (0.0, 1e6)),  # [N]
            # the stiffness n adapts to: "estimated" online (on the arm along the contact
            # normal), or "known" (the environment's true one, where a simulation knows it)
            "stiffness": ("str", "estimated"),
        },
        check=_check_adaptive,
    ),
)


def linear_laws(
    linearization: str, law: Any, admittance: Any
) -> tuple[TargetImpedance, Any, tuple[float | None, float | None, int]]:
    """The target impedance, the position loop's gains and the hybrid's (n, delta, handover
    samples) of the controller ``law`` a kind built, as its ``linearization``
    (:data:`~unified_ic.scenarios.kinds.LINEARIZATIONS`) reads them: what the sampled analysis
    analyses (``admittance``: the scenario's admittance law, whose gains a plain impedance
    law's analysis carries along)."""
    from unified_ic.controllers import (
        AdmittanceController,
        ConstantDutyCycle,
        HybridController,
        ImpedanceController,
    )

    expected = {
        "impedance": ImpedanceController, "admittance": AdmittanceController,
        "hybrid": HybridController,
    }[linearization]  # fmt: skip
    if not isinstance(law, expected):
        raise InvalidParameterError(
            "controller", type(law).__name__,
            f"a {expected.__name__}, as its kind's linearization {linearization!r} says",
        )  # fmt: skip
    if isinstance(law, HybridController):
        if not isinstance(law.schedule, ConstantDutyCycle):
            raise InvalidParameterError(
                "controller", type(law.schedule).__name__, "a hybrid with a fixed duty cycle"
            )
        timing = (law.schedule.n, law.period, law.handover_samples)
        return law.impedance.target, law.admittance.position_gains, timing
    gains = (
        law.position_gains if isinstance(law, AdmittanceController) else admittance.position_gains
    )
    return law.target, gains, (None, None, 0)
