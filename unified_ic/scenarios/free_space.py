r"""Will a scenario's laws be stable in free space on an arm? The sampled analysis answers.

At a posture :math:`q` the arm's task dynamics are :math:`\Lambda(q) \ddot e = F` (the
controller compensates the bias terms with its model; the null-space posture does not reach
the task), stepped as the simulator steps them: the free-space case of
:class:`~unified_ic.analysis.sampled_plants.ImplicitContactPlant` (no contact). The laws are
the scenario's (:func:`~unified_ic.scenarios.build.law_parts`: the target impedance with its
damping from :math:`\Lambda` at home, the inner position loop :math:`K_p = \omega^2
\Lambda(q)`), each linearized as its kind says and sampled as the controller samples it
(:class:`~unified_ic.analysis.SampledHybridSystem`, with the wrist sensor's delay). A law is
stable iff its per-sample map's spectral radius is below 1 (the hybrid: its per-period map,
at the scenario's duty cycle and period).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from unified_ic.analysis import LinearHybridSystem, SampledHybridSystem
from unified_ic.analysis.sampled_plants import ImplicitContactPlant
from unified_ic.gains import InertiaShapedGains, PositionLoopGains
from unified_ic.models.robot import RobotModel
from unified_ic.scenarios.builtin_kinds import linear_laws
from unified_ic.scenarios.kinds import controller_kind
from unified_ic.scenarios.spec import ScenarioSpec
from unified_ic.validation import FloatArray

__all__ = ["FREE_SPACE_LAWS", "free_space_radii"]

#: The laws analysed: the registered kinds of these linearizations, built from the
#: scenario's gains (the hybrid at its duty cycle and period).
FREE_SPACE_LAWS = ("impedance", "admittance", "hybrid")
_NORMAL = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def free_space_radii(
    spec: ScenarioSpec, model: RobotModel, postures: Sequence[FloatArray]
) -> dict[str, float]:
    """Each of :data:`FREE_SPACE_LAWS` with its largest spectral radius over ``postures``
    (``inf`` if a map overflows)."""
    from unified_ic.scenarios.build import law_parts

    parts = law_parts(spec, model)
    delay = round(spec.sensor_delay / spec.dt)
    radii = dict.fromkeys(FREE_SPACE_LAWS, 0.0)
    for name in FREE_SPACE_LAWS:
        kind = controller_kind(name)
        assert kind.linearization is not None
        law, _ = kind.build(spec.controller, parts)
        target, gains, (n, period, handover) = linear_laws(
            kind.linearization, law, parts.admittance
        )
        for q in postures:
            inertia = model.compute(np.asarray(q, float), np.zeros(model.nv)).task_inertia
            loop = (
                PositionLoopGains(*gains.matrices(inertia))
                if isinstance(gains, InertiaShapedGains) else gains
            )  # fmt: skip
            laws = LinearHybridSystem.create(
                plant_inertia=inertia, model_inertia=inertia, target=target,
                position_gains=loop, environment_stiffness=np.zeros((6, 6)),
            )  # fmt: skip
            plant = ImplicitContactPlant(inertia, 0.0, 0.0, _NORMAL)
            system = SampledHybridSystem(laws, spec.dt, delay, plant, handover)
            if kind.linearization == "hybrid":
                assert n is not None and period is not None
                matrix = system.monodromy(n, period)
            elif kind.linearization == "impedance":
                matrix = system.impedance_step
            else:
                matrix = system.admittance_step
            radii[name] = max(radii[name], _radius(matrix))
    return radii


def _radius(matrix: FloatArray) -> float:
    if not np.all(np.isfinite(matrix)):
        return float("inf")
    return float(np.abs(np.linalg.eigvals(matrix)).max())
