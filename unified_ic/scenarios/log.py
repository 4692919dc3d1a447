"""A run's log: one row per sample of the controller's record and the world's contact."""

from __future__ import annotations

import numpy as np

from unified_ic.controllers.arm import ArmSample
from unified_ic.kernels import pose_difference
from unified_ic.scenarios.metrics import CONTACT_FORCE_MIN_N
from unified_ic.validation import FloatArray

__all__ = ["LOG_FIELDS", "RunLog", "log_shapes"]


def log_shapes(nq: int, nv: int) -> dict[str, int]:
    """The width of every logged array (0: one value per sample) of an arm with ``nq``
    joint coordinates and ``nv`` velocities."""
    return {
        "q": nq, "dq": nv, "tau": nv, "tau_raw": nv, "x_ee": 3, "x0": 3,
        "orientation_error": 3, "f_contact": 3, "f_contact_true": 3, "wrench_measured": 6,
        "k_estimate": 0, "n": 0, "mode": 0, "switched": 0, "saturated": 0, "penetration": 0,
        "f_other": 0, "fault": 0,
    }  # fmt: skip


#: Logged arrays: t [s], q [rad], dq [rad/s], tau (commanded, after saturation) and tau_raw
#: (before) [N m], x_ee (probe centre) and x0 (virtual equilibrium) [m],
#: orientation_error (log of R R0^T) [rad], f_contact (measured contact force, world) and
#: f_contact_true (from the simulator) [N], wrench_measured [N, N m], k_estimate [N/m],
#: n, mode (0 impedance, 1 admittance), switched, saturated, penetration [m], f_other (the
#: table's normal force on robot links other than the probe, summed) [N], fault (what the
#: sensor monitor made of the sample: 0 good, 1 replaced by the last good one, 2 fallback).
LOG_FIELDS = ("t", *log_shapes(0, 0))


class RunLog:
    """The arrays of a run of at most ``steps`` samples, written one sample at a time.

    Args:
        steps: The samples of the whole run.
        dt: The sampling period [s].
        nq: Joint coordinates of the arm.
        nv: Joint velocities.
    """

    def __init__(self, steps: int, dt: float, nq: int, nv: int) -> None:
        self.arrays: dict[str, np.ndarray] = {
            name: np.zeros((steps, size) if size else steps)
            for name, size in log_shapes(nq, nv).items()
        }
        self.arrays["t"] = np.arange(steps) * dt
        self._rotations = np.zeros((steps, 3, 3))
        self.other_links: set[str] = set()  # links other than the probe that carried load

    def record(
        self,
        k: int,
        q: FloatArray,
        v: FloatArray,
        measured: FloatArray,
        sample: ArmSample,
        contact: tuple[FloatArray, float, dict[str, float]],
    ) -> None:
        """Row ``k``: the joint state, the ``measured`` wrench as the sensor gave it, the
        controller's record and the world's ``contact`` (true force, depth, other links)."""
        a, dynamics = self.arrays, sample.dynamics
        a["q"][k], a["dq"][k] = q, v
        a["tau"][k], a["tau_raw"][k] = sample.torque, sample.raw_torque
        a["x_ee"][k], a["x0"][k] = dynamics.position, sample.reference.position[:, 3]
        self._rotations[k] = dynamics.rotation
        a["wrench_measured"][k] = measured
        a["f_contact_true"][k], a["penetration"][k], others = contact
        if others:
            a["f_other"][k] = total = sum(others.values())
            if total >= CONTACT_FORCE_MIN_N:  # the rule of the summary's verdict, on f_other
                self.other_links.update(others)
        a["n"][k], a["mode"][k] = sample.duty_cycle, sample.mode
        a["switched"][k], a["saturated"][k] = sample.switched, sample.saturated
        a["fault"][k], a["k_estimate"][k] = sample.fault, sample.stiffness

    def finish(self, count: int, reference_rotation: FloatArray) -> dict[str, np.ndarray]:
        """The log of the first ``count`` samples, with the measured contact force and the
        orientation error :math:`\\log(R R_0^T)` against ``reference_rotation``."""
        log = {name: array[:count] for name, array in self.arrays.items()}
        log["f_contact"] = log["wrench_measured"][:, :3].copy()
        log["orientation_error"] = _orientation_errors(self._rotations[:count], reference_rotation)
        return log


def _orientation_errors(rotations: np.ndarray, reference: np.ndarray) -> np.ndarray:
    r""":math:`\log(R_k R_0^T)` as rotation vectors, one row per sample, by the pose space's
    own log (:func:`unified_ic.kernels.pose_difference`), the one the controllers use."""
    pose, anchor = np.zeros((3, 4)), np.zeros((3, 4))
    anchor[:, :3] = reference
    errors = np.empty((len(rotations), 3))
    for k, rotation in enumerate(rotations):
        pose[:, :3] = rotation
        errors[k] = pose_difference(pose, anchor)[3:]
    return errors
