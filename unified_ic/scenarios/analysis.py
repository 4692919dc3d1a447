r"""The linear sampled analysis of the arm in contact with the table, from a scenario.

At the scenario's contact posture :math:`q^*` (where the impedance controller holds the probe
on the table in the middle of the contact window), on the surface under the probe there (the
table or a patch: the stiffness the borders vary is that surface's key,
``world.table.stiffness`` or ``world.table.patches[i].stiffness``), the closed loop is
linearized in the 6-D task error coordinates of the probe centre:

- the task dynamics :math:`\Lambda(q^*) \ddot e = F + w` with its couplings (the arm
  controller compensates the bias terms with its model; the null-space posture does not
  reach the task), stepped as the scenario's physics engine (``world.engine``) steps them,
  with its contact (the engine's own sampled plant, :mod:`unified_ic.analysis.contact_plants`:
  on PyBullet the table's normal spring and damper evaluated at the end of the step and the
  contact point sticking on the table,
  :class:`~unified_ic.analysis.sampled_plants.ImplicitContactPlant`; on MuJoCo its soft
  contact of the step's start with its added mass and soft sticking friction,
  :class:`~unified_ic.analysis.sampled_plants.SoftContactPlant`): the probe is a sphere,
  so the normal force acts through its centre, and the friction's moment about the centre
  comes from the contact point one radius below it;
- the laws as the scenario builds them (:func:`~unified_ic.scenarios.build.law_parts`): the
  target impedance with :math:`M_d = \Lambda` (or the scenario's), the inner position loop
  :math:`K_p = \omega^2\Lambda`, :math:`K_v = 2\zeta\omega\Lambda`, the filter's trapezoidal
  step, the reset (11) from the delayed wrench and its backward difference
  (:class:`~unified_ic.analysis.SampledHybridSystem`, the same construction as the 1-DoF
  analysis);
- the wrist sensor's delay (a whole number of samples).

Outside the linear model: joint friction (run with ``robot.friction_scale=0`` to compare),
the torque and torque-rate limits, the change of :math:`\Lambda` along the motion, sliding
(the posture's run says whether the probe slides in the contact window, ``window.slides``:
the model's contact point sticks, and the commands flag such a scenario) and lift-off.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from unified_ic.analysis import (
    LinearHybridSystem,
    SampledHybridSystem,
    StabilityBorders,
    StabilityMap,
)
from unified_ic.analysis import stability_borders as _stability_borders
from unified_ic.analysis.contact_plants import ContactPlants, sampled_contact
from unified_ic.analysis.period_maps import sampled_stability_map
from unified_ic.analysis.sampled_system import MAX_DELAY_SAMPLES
from unified_ic.exceptions import InvalidParameterError
from unified_ic.gains import InertiaShapedGains, PositionLoopGains, TargetImpedance
from unified_ic.plants.table import default_damping
from unified_ic.scenarios.builtin_kinds import linear_laws
from unified_ic.scenarios.kinds import controller_kind, linearized_kinds
from unified_ic.scenarios.posture import (
    TABLE_STIFFNESS_KEY,
    ContactSurface,
    ContactWindow,
    contact_posture,
    contact_run,
    probe_surface,
)
from unified_ic.scenarios.spec import ScenarioSpec, held_contact
from unified_ic.validation import FloatArray

__all__ = [
    "ArmContactModel",
    "arm_contact_model",
    "contact_posture",
    "held_contact",
    "simulated_contact",
]

#: The contact normal in task coordinates (world z, the table's).
_NORMAL = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
#: An eigenvalue this close to 1 is the sticking contact's invariant place (see
#: :meth:`ArmContactModel.spectral_radius`).
_INVARIANT_TOLERANCE = 1e-7


@dataclass(frozen=True, eq=False)
class ArmContactModel:
    """The linearized arm in contact for one scenario (see the module's docstring).

    Attributes:
        spec: The scenario.
        posture: :math:`q^*` [rad].
        task_inertia: The controller model's :math:`\\Lambda(q^*)` (6 x 6).
        target: The target impedance with :math:`M_d` resolved (``None`` stays ``None``).
        position_gains: :math:`K_p, K_v` at :math:`\\Lambda(q^*)`.
        delay_samples: The wrist sensor's delay [samples].
        probe_radius: The probe's radius [m] (the contact point's offset).
        contact: The sampled plants of the contact on the scenario's engine
            (:func:`~unified_ic.analysis.contact_plants.sampled_contact`).
        linearization: How the kind is linearized (:data:`~unified_ic.scenarios.kinds.
            LINEARIZATIONS`): its laws above are read from the controller the kind builds.
        duty_cycle: The hybrid's fixed n (``None`` for a plain law).
        period: The hybrid's switching period [s] (``None`` for a plain law).
        handover_samples: The hybrid's handover [samples].
        surface: The surface under the probe at the posture, whose stiffness the borders
            and maps vary (default: the table's own).
        window: What the probe does in the contact window of the posture's run (where it
            presses, whether it slides), ``None`` for a posture given.
    """

    spec: ScenarioSpec
    posture: FloatArray
    task_inertia: FloatArray
    target: TargetImpedance
    position_gains: PositionLoopGains
    delay_samples: int
    probe_radius: float
    contact: ContactPlants
    linearization: str = "hybrid"
    duty_cycle: float | None = None
    period: float | None = None
    handover_samples: int = 0
    surface: ContactSurface | None = None
    window: ContactWindow | None = None

    def __post_init__(self) -> None:
        if self.surface is None:
            table = ContactSurface(
                TABLE_STIFFNESS_KEY, "table", self.spec.table_stiffness, self.spec.table_damping,
                self.spec.table_friction,
            )  # fmt: skip
            object.__setattr__(self, "surface", table)

    @property
    def pressed(self) -> ContactSurface:
        """:attr:`surface` (resolved)."""
        assert self.surface is not None
        return self.surface

    def damping(self, stiffness: float) -> float:
        """The pressed surface's contact damping [N s/m] at ``stiffness``: the scenario's, or
        the world's default for that stiffness."""
        given = self.pressed.damping
        return default_damping(stiffness) if given is None else given

    def system(self, stiffness: float) -> SampledHybridSystem:
        """The sampled closed loop on the pressed surface at the contact stiffness
        ``stiffness`` [N/m]."""
        r = self.probe_radius
        sticking = None
        if self.sticking:  # the contact point's tangential velocity
            sticking = np.array([[1.0, 0, 0, 0, -r, 0], [0, 1.0, 0, r, 0, 0]])
        plant = self.contact(
            self.task_inertia, stiffness, self.damping(stiffness), self.pressed.friction,
            _NORMAL, sticking,
        )  # fmt: skip
        laws = LinearHybridSystem.create(
            plant_inertia=self.task_inertia,
            model_inertia=self.task_inertia,
            target=self.target,
            position_gains=self.position_gains,
            environment_stiffness=np.zeros((6, 6)),  # the plant carries the environment
        )
        return SampledHybridSystem(
            laws, self.spec.dt, self.delay_samples, plant, self.handover_samples
        )

    @property
    def sticking(self) -> bool:
        """The contact point sticks (the pressed surface has friction)."""
        return self.pressed.friction > 0.0

    def spectral_radius(self, stiffness: float) -> float:
        """The radius deciding the scenario's controller at ``stiffness``: per period for the
        hybrid (:math:`\\rho(\\Phi_s)`), per sample for a fixed law.

        A sticking contact point keeps its tangential place: every place is an equilibrium,
        so the loop has two eigenvalues 1 that are no instability (the contact point stays
        where it stuck). They are left out."""
        system = self.system(stiffness)
        if self.linearization == "hybrid":
            assert self.duty_cycle is not None and self.period is not None
            matrix = system.monodromy(self.duty_cycle, self.period)
        elif self.linearization == "impedance":
            matrix = system.impedance_step
        else:
            matrix = system.admittance_step
        return self.radius_of(matrix)

    def radius_of(self, matrix: FloatArray) -> float:
        """The spectral radius of a period or sample map of :meth:`system`, the sticking
        contact's two invariant eigenvalues 1 left out (``inf`` if it overflowed)."""
        if not np.all(np.isfinite(matrix)):
            return float("inf")
        values = np.linalg.eigvals(matrix)
        if self.sticking:
            closest = np.argsort(np.abs(values - 1.0))[:2]
            keep = np.ones(len(values), dtype=bool)
            keep[closest[np.abs(values[closest] - 1.0) < _INVARIANT_TOLERANCE]] = False
            values = values[keep]
        return float(np.abs(values).max())

    def stability_map(
        self,
        ns: FloatArray,
        stiffnesses: FloatArray,
        deltas: FloatArray,
        *,
        progress: Callable[[int], object] | None = None,
    ) -> StabilityMap:
        """The predicted :math:`\\rho(\\Phi_s)` of the hybrid on the grid deltas x ns x
        stiffnesses (of the pressed surface), with the stiffness where plain admittance loses
        stability (:func:`~unified_ic.analysis.sampled_stability_map`, the invariants left
        out). ``progress(1)`` is called after each stiffness."""
        return sampled_stability_map(
            self.system, stiffnesses, ns, deltas, radius_of=self.radius_of, progress=progress
        )

    def borders(
        self,
        ke_min: float = 1e2,
        ke_max: float = 1e7,
        *,
        rtol: float = 1e-4,
        progress: Callable[[int, int], object] | None = None,
    ) -> StabilityBorders:
        """The stability borders in the pressed surface's stiffness (see
        :func:`~unified_ic.analysis.stability_borders`, ``progress`` too)."""
        return _stability_borders(
            self.spectral_radius, ke_min, ke_max, rtol=rtol, progress=progress
        )


def arm_contact_model(spec: ScenarioSpec, *, posture: FloatArray | None = None) -> ArmContactModel:
    """The linearized arm in contact of ``spec``, at ``posture`` (default: that of
    :func:`~unified_ic.scenarios.posture.contact_run`, which also says what the probe does
    in the contact window), on the surface under the probe there (the table or a patch:
    :func:`~unified_ic.scenarios.posture.probe_surface`), with the contact of its engine
    (``world.engine``): the controller its kind builds (a kind with a linearization,
    :func:`~unified_ic.scenarios.kinds.linearized_kinds`), read as that linearization says."""
    from unified_ic.models import load_robot
    from unified_ic.plants.engines import engine
    from unified_ic.scenarios.build import law_parts

    kind = controller_kind(spec.controller.kind)
    if kind.linearization is None:
        raise InvalidParameterError(
            "controller", kind.name,
            f"one of {', '.join(linearized_kinds())} (a linear analysis needs a fixed law)",
        )  # fmt: skip
    delay = round(spec.sensor_delay / spec.dt)
    if delay > MAX_DELAY_SAMPLES:
        raise InvalidParameterError(
            "sensor.delay", spec.sensor_delay,
            f"at most {MAX_DELAY_SAMPLES} samples of world.dt = {spec.dt:g} s (<= "
            f"{MAX_DELAY_SAMPLES * spec.dt:g} s) for the analysis, which keeps the wrench of "
            "every delayed sample",
        )  # fmt: skip
    model = (
        load_robot(spec.robot)
        if spec.model_inertia_scale == 1.0
        else load_robot(spec.robot, inertia_scale=spec.model_inertia_scale)
    )
    window = None
    if posture is None:
        run = contact_run(spec)
        q, window = run.posture, run.window
    else:
        q = np.asarray(posture, dtype=float)
    inertia = model.compute(q, np.zeros(model.nv)).task_inertia
    parts = law_parts(spec, model)
    law, _ = kind.build(spec.controller, parts)
    target, gains, timing = linear_laws(kind.linearization, law, parts.admittance)
    if isinstance(gains, InertiaShapedGains):
        gains = PositionLoopGains(*gains.matrices(inertia))
    true = model if spec.model_inertia_scale == 1.0 else load_robot(spec.robot)
    contact = sampled_contact(
        engine(spec.engine),
        true,
        dt=spec.dt,
        payload_mass=spec.payload_mass,
        settings=spec.engine_settings,
    )
    return ArmContactModel(
        spec, q, inertia, target, gains, delay, model.settings.tool.radius, contact,
        kind.linearization, *timing, probe_surface(spec, model, q), window,
    )  # fmt: skip


def simulated_contact(spec: ScenarioSpec) -> tuple[float, str]:
    """The growth rate [1/s] of the contact force's ringing when ``spec`` runs (the summary's
    ``contact_decay_rate_per_s``, negative when it dies out; ``inf`` if the run diverges),
    and the run's verdict (:func:`~unified_ic.scenarios.metrics.verdict`). Use it on
    :func:`held_contact` of a scenario: a linear instability grows until lift-off or the
    torque limits bound it, so the verdict (ringing above 10 % of the force) tells it from a
    decaying or periodic response, whose growth rate is near zero."""
    from unified_ic.scenarios.metrics import verdict
    from unified_ic.scenarios.runner import run_scenario

    result = run_scenario(spec)
    if result.diverged:
        return float("inf"), "diverged"
    rate = result.summary["contact_decay_rate_per_s"]
    return (float(rate) if isinstance(rate, float) else float("nan")), verdict(result.summary)
