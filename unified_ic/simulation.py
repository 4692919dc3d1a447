"""Closed-loop simulation of a task-space controller on a task-space plant."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple, TypeVar

import numpy as np
import numpy.typing as npt
from threadpoolctl import threadpool_limits

from unified_ic.controllers.base import InteractionController
from unified_ic.exceptions import InvalidParameterError
from unified_ic.interrupts import raise_if_requested
from unified_ic.plants.base import Plant
from unified_ic.references import Reference
from unified_ic.task import TaskState
from unified_ic.validation import FloatArray, check_positive, samples_in

__all__ = ["LoopEnd", "SimulationLog", "Stop", "closed_loop", "simulate"]


@dataclass
class SimulationLog:
    """Samples of one run, one row per controller sample (all SI units).

    Attributes:
        t: Sample times [s], shape (N,).
        position: Plant position :math:`x` [m], shape (N, d).
        velocity: Plant velocity [m/s], shape (N, d).
        reference: Virtual equilibrium :math:`x_0` [m], shape (N, d).
        force: Commanded force [N], shape (N, d), held until the next sample.
        wrench_true: True external force [N], shape (N, d).
        wrench_measured: Measured external force [N], shape (N, d).
        mode: 0 impedance, 1 admittance, shape (N,).
        duty_cycle: ``n`` in effect, shape (N,).
        switched: True where the admittance filter was reset, shape (N,).
        dt: Sampling period [s].
        duration: Requested simulated time [s] (longer than ``t[-1]`` if the run diverged).
        diverged: The run was stopped because the state left the bound.
        diverged_at: Time [s] of that stop, else ``None``.
    """

    t: FloatArray
    position: FloatArray
    velocity: FloatArray
    reference: FloatArray
    force: FloatArray
    wrench_true: FloatArray
    wrench_measured: FloatArray
    mode: np.ndarray
    duty_cycle: FloatArray
    switched: np.ndarray
    dt: float
    duration: float
    diverged: bool = False
    diverged_at: float | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged arrays by name (for ``numpy.savez``)."""
        names = (
            "t", "position", "velocity", "reference", "force", "wrench_true",
            "wrench_measured", "mode", "duty_cycle", "switched",
        )  # fmt: skip
        return {name: getattr(self, name) for name in names}


class Stop(NamedTuple):
    """What a sample returns to :func:`closed_loop` to end the run there (it diverged).

    Attributes:
        logged: The sample's row was written (it is kept in the log).
    """

    logged: bool


class LoopEnd(NamedTuple):
    """How :func:`closed_loop` ended.

    Attributes:
        samples: Samples logged (all of them unless stopped).
        stopped_at: Time [s] of the sample that returned :class:`Stop`, else ``None``.
    """

    samples: int
    stopped_at: float | None


Command = TypeVar("Command")

#: Samples between two progress reports (and two checks for a swallowed stop signal).
REPORT_EVERY = 200


def closed_loop(
    samples: int,
    dt: float,
    sample: Callable[[int, float], Command | Stop],
    step: Callable[[Command], object],
    *,
    progress: Callable[[int], object] | None = None,
) -> LoopEnd:
    """The sampled control loop that every simulation here runs (the 1-DoF plant's and the
    arm's): sample ``k`` at ``t = k dt`` reads, decides and logs (``sample(k, t)``, which
    returns the command to hold for one period, or :class:`Stop`), then ``step(command)``
    advances the plant by one period, except after the last sample.

    BLAS runs on one thread (the matrices are tiny: threads only cost) and NumPy's
    floating-point warnings are off (a diverging run overflows on its way out; the sample
    sees it and stops). ``progress(count)`` is told every :data:`REPORT_EVERY` samples how
    many were done since its last call, and the count of the rest at the end; a stop signal
    swallowed meanwhile (see :mod:`unified_ic.interrupts`) is raised at the same moments."""
    reported = 0
    end = LoopEnd(samples, None)
    with threadpool_limits(limits=1, user_api="blas"), np.errstate(all="ignore"):
        for k in range(samples):
            t = k * dt
            command = sample(k, t)
            if isinstance(command, Stop):
                end = LoopEnd(k + command.logged, t)
                break
            if k + 1 < samples:
                step(command)
            if (k + 1) % REPORT_EVERY == 0:
                raise_if_requested()
                if progress is not None:
                    progress(k + 1 - reported)
                    reported = k + 1
    if progress is not None and samples > reported:
        progress(samples - reported)
    return end


def simulate(
    plant: Plant,
    controller: InteractionController,
    reference: Reference,
    duration: float,
    *,
    model_inertia: npt.ArrayLike,
    divergence_bound: float = 1e3,
    progress: Callable[[int], object] | None = None,
) -> SimulationLog:
    """Run ``controller`` on ``plant`` for ``duration`` [s] at the plant's sampling period.

    Each sample: read state and sensor, evaluate :math:`x_0(t)`, ask the controller, log,
    and step the plant with the force held. The run stops early (and is marked diverged)
    when the state stops being finite or :math:`|x - x_0|` exceeds ``divergence_bound`` [m];
    what was logged up to then is kept.

    Args:
        plant: A task-space plant (its state is the task position and velocity).
        controller: Controller sampled at the plant's ``dt``.
        reference: Virtual equilibrium.
        duration: Simulated time [s], a whole number of samples.
        model_inertia: The controller model's task inertia (the paper's :math:`\\hat m`).
        divergence_bound: Error bound [m] beyond which the run counts as diverged.
        progress: Told how many samples were done since its last call, now and then (e.g.
            a progress bar's ``update``), see :func:`closed_loop`.
    """
    if abs(controller.dt - plant.dt) > 1e-12:
        raise InvalidParameterError("controller.dt", controller.dt, f"the plant's dt = {plant.dt}")
    samples = samples_in("duration", duration, plant.dt) + 1
    bound = check_positive("divergence_bound", divergence_bound)
    d = controller.dimension
    inertia = np.asarray(model_inertia, dtype=float).reshape(d, d)
    log = _empty_log(samples, d)
    mode, duty, switched = log["mode"], log["duty_cycle"], log["switched"]
    plant.reset()
    controller.reset()
    wrench_true_of = getattr(plant, "external_wrench", None)

    def one_sample(k: int, t: float) -> FloatArray | Stop:
        position, velocity = plant.read_state()
        target = reference(t)
        if not (
            np.all(np.isfinite(position))
            and np.all(np.isfinite(velocity))
            and float(np.max(np.abs(position - target.position))) <= bound
        ):
            return Stop(logged=False)
        measurement = plant.read_sensor()
        force = controller.step(t, TaskState(position, velocity, inertia), target, measurement)
        log["position"][k] = position
        log["velocity"][k] = velocity
        log["reference"][k] = target.position
        log["force"][k] = force
        log["wrench_measured"][k] = measurement.wrench
        if wrench_true_of is not None:
            log["wrench_true"][k] = wrench_true_of()
        mode[k] = controller.mode
        duty[k] = controller.duty_cycle
        switched[k] = controller.switched
        if k + 1 < samples and (
            not np.all(np.isfinite(force)) or float(np.max(np.abs(force))) > 1e12
        ):
            return Stop(logged=True)
        return force

    count, diverged_at = closed_loop(samples, plant.dt, one_sample, plant.step, progress=progress)
    log["t"] = np.arange(samples) * plant.dt
    return SimulationLog(
        **{name: array[:count] for name, array in log.items()},
        dt=plant.dt,
        duration=float(duration),
        diverged=diverged_at is not None,
        diverged_at=diverged_at if diverged_at is None else float(diverged_at),
    )


def _empty_log(samples: int, dimension: int) -> dict[str, np.ndarray]:
    """The arrays of :class:`SimulationLog` for ``samples`` samples, unwritten (nan)."""
    log = {
        name: np.full((samples, dimension), np.nan)
        for name in ("position", "velocity", "reference", "force", "wrench_true", "wrench_measured")
    }
    log["mode"] = np.zeros(samples, dtype=np.int8)
    log["duty_cycle"] = np.full(samples, np.nan)
    log["switched"] = np.zeros(samples, dtype=bool)
    return log
