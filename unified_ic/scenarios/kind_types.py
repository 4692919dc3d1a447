"""The records of a controller kind (:mod:`unified_ic.scenarios.kinds` registers them): what
every kind is built from, and what a kind tells the rest of the stack.

This module imports no controller: builders import what they need when they run.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from unified_ic.controllers import (
        AdmittanceController,
        ImpedanceController,
        InteractionController,
        StiffnessSource,
    )
    from unified_ic.scenarios.controller_section import ControllerSpec

__all__ = ["LINEARIZATIONS", "Builder", "ControllerKind", "LawParts"]

#: How the sampled analysis (:mod:`unified_ic.analysis`) linearizes a kind: the structure of
#: the controller the kind builds, whose laws (targets, gains, period) it reads from that
#: controller: an :class:`~unified_ic.controllers.ImpedanceController` (``"impedance"``), an
#: :class:`~unified_ic.controllers.AdmittanceController` (``"admittance"``) or a
#: :class:`~unified_ic.controllers.HybridController` with a fixed duty cycle (``"hybrid"``).
LINEARIZATIONS = ("impedance", "admittance", "hybrid")


@dataclass(frozen=True)
class LawParts:
    """What every kind is built from: the impedance and admittance controllers of the task
    (the target impedance, the inner position loop and ``dt`` as the scenario or the case
    study gives them), the contact normal into the environment, and the stiffness estimates
    the loop owner can offer an adaptive law.

    Attributes:
        impedance: The impedance law.
        admittance: The admittance law (same target).
        dt: The sampling period [s].
        contact_normal: The direction into the environment, in task coordinates.
        estimator: Makes the online stiffness estimate of the task from a kind's settings
            (the arm's: along the contact normal; the 1-DoF's: recursive least squares);
            ``None``: none is offered.
        known_stiffness: The environment's true stiffness [N/m] as a function of time, where
            the loop owner knows it (a simulation of the case study); ``None`` elsewhere.
    """

    impedance: ImpedanceController
    admittance: AdmittanceController
    dt: float
    contact_normal: tuple[float, ...]
    estimator: Callable[[Mapping[str, Any]], StiffnessSource] | None = None
    known_stiffness: Callable[[float], float] | None = None


#: ``build(controller_spec, parts) -> (controller, stiffness estimator or None)``
Builder = Callable[
    ["ControllerSpec", LawParts], "tuple[InteractionController, StiffnessSource | None]"
]


@dataclass(frozen=True)
class ControllerKind:
    """A controller kind of the scenarios.

    Attributes:
        name: The value of ``controller.kind`` (and of ``--controller``).
        description: One line, for ``--help`` and the docs.
        build: Makes the interaction controller (and a stiffness estimate, if the kind has
            one, which the runner logs).
        switches: Takes a switching period ``controller.delta``.
        fixed_duty_cycle: Takes a fixed duty cycle ``controller.n`` (``compare`` runs it for
            each ``--n``).
        settings: Schema of its own table ``[controller.<name>]``: key -> (type, default),
            the types of :mod:`unified_ic.scenarios.schema`.
        check: Validates that table once parsed (for relations between its keys).
        linearization: One of :data:`LINEARIZATIONS`, how the sampled analysis linearizes
            the controller it builds (``border`` and ``stability-map --scenario`` offer the
            kind); ``None``: not a linear law (the adaptive schedule's n moves).
    """

    name: str
    description: str
    build: Builder
    switches: bool = False
    fixed_duty_cycle: bool = False
    settings: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)
    check: Callable[[Mapping[str, Any]], None] | None = None
    linearization: str | None = None
