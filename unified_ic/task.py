"""What a task-space controller sees at one sample: state, reference and measured wrench.

Task coordinates are a vector space of dimension ``d`` (the 1-DoF mass: ``d = 1``). The
error coordinates of the paper are :math:`e = x - x_0`, :math:`\\dot e = \\dot x - \\dot x_0`.
"""

from __future__ import annotations

from typing import NamedTuple

from unified_ic.validation import FloatArray

__all__ = ["FAULT_KINDS", "FAULT_MAGNITUDES", "TaskReference", "TaskState", "WrenchMeasurement"]


class TaskState(NamedTuple):
    """Measured task state and the controller model's task inertia.

    Attributes:
        position: Task position :math:`x`, shape (d,) [m].
        velocity: Task velocity :math:`\\dot x`, shape (d,) [m/s].
        inertia: The controller model's task inertia :math:`\\Lambda` (the paper's
            :math:`\\hat m`), shape (d, d) [kg].
        inverse_inertia: :math:`\\Lambda^{-1}` if the model has it at hand (saves a solve);
            ``None`` to let the controllers solve with :attr:`inertia`.
    """

    position: FloatArray
    velocity: FloatArray
    inertia: FloatArray
    inverse_inertia: FloatArray | None = None


class TaskReference(NamedTuple):
    """The virtual equilibrium :math:`x_0` and its derivatives, each shape (d,).

    Attributes:
        position: :math:`x_0` [m].
        velocity: :math:`\\dot x_0` [m/s].
        acceleration: :math:`\\ddot x_0` [m/s^2].
    """

    position: FloatArray
    velocity: FloatArray
    acceleration: FloatArray


#: The kinds of fault a wrench sensor can have (:class:`~unified_ic.plants.sensors.SensorFault`,
#: a scenario's ``[[sensor.faults]]``).
FAULT_KINDS = ("nan", "dropout", "spike", "bias_step", "delay_spike")
#: The kinds of fault that have a ``magnitude``, and what it is (the others have none).
FAULT_MAGNITUDES = {
    "spike": "a force [N]",
    "bias_step": "a force [N]",
    "delay_spike": "an extra delay [s]",
}


class WrenchMeasurement(NamedTuple):
    """Measured external force :math:`F_{ext}` acting on the task, shape (d,) [N].

    Attributes:
        wrench: The measured external force (as the sensor reports it: delayed, noisy).
        rate: Its time derivative [N/s] if the sensor provides one; ``None`` lets the
            controller estimate it by a backward difference over one sample.
        stamp: The sample index of the data (negative before the first sample of a delayed
            sensor; ``None``: not told); a fresh sample's stamp is larger than the last one's
            (a sensor whose data stops coming repeats its last stamp).
    """

    wrench: FloatArray
    rate: FloatArray | None = None
    stamp: int | None = None
