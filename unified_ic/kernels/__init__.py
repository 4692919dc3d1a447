r"""Compiled kernels for the per-sample algebra of the control path.

Every sample, the arm stack does a few dozen operations on 6 x 6 matrices and 7-vectors. In
NumPy each of them costs about half a microsecond of call overhead, more than its
arithmetic. These kernels, compiled by Numba on first use and cached on disk, each do one
group of them in one call. The controllers call them where the formula is theirs: the task
inertia in :class:`~unified_ic.models.RobotModel`, the torque mapping and the limits in
:class:`~unified_ic.controllers.ArmController`, the impedance law with :math:`M_d = \Lambda`,
the inertia-shaped position loop, the trapezoidal admittance filter, the SO(3) maps of
:class:`~unified_ic.spaces.PoseSpace`, and on the pose space one whole sample of each law,
its errors included (:func:`impedance_pose_force`, :func:`admittance_pose_sample`), and the
hybrid controller's switch to admittance with its reset map (:func:`hybrid_pose_switch_into`).

The four kernels of the arm's sample have an ``_into`` form that writes its results into
arrays the caller passes (:func:`task_inertia_terms_into`, :func:`impedance_pose_force_into`,
:func:`admittance_pose_sample_into`, :func:`arm_torque_into`); the form without the suffix
allocates them and calls it (the hybrid's switch, :func:`hybrid_pose_switch_into`, has only
the ``_into`` form). The control path uses the ``_into`` forms: Numba wraps every
array a kernel returns in a new Python object, which costs more than the kernel's arithmetic
and two to three times an ``np.empty`` in the caller (``benchmarks/bench_controller_call.py``
measures both).

Each kernel evaluates the formula of its docstring for any task dimension ``d`` (the tests
use d = 1, 3 and 6). The paths they do not cover stay in NumPy: a fixed :math:`M_d` (the
paper's 1-DoF case study), fixed position-loop gains, the reset map but on the arm's
pose space (and the naive ``"position"`` map everywhere). The tests check each
kernel against the NumPy form of its formula (:mod:`unified_ic.controllers.laws` where the
law is there). The results agree to rounding: a kernel sums its products in its own order,
not BLAS's.

Arguments are float arrays of any memory layout (Numba compiles one version per layout; the
control path passes C-contiguous ones, as NumPy and Pinocchio produce them). Each kernel checks
that the shapes of its arguments agree (a ``ValueError`` otherwise: a compiled loop does not
check its indices). A nan or inf in the input gives nan in the output (torques, forces, the
filter state, the rotation vector), so that a diverging run stays detectable. The backend
(Numba, or plain Python with ``UNIFIED_IC_KERNELS=python``) and the cache, which lives in the
user's cache folder (:func:`unified_ic.data.cache_folder`, set by ``UNIFIED_IC_CACHE``), never
in the package's folder, are in :mod:`unified_ic.kernels._compile`.

Modules: :mod:`~unified_ic.kernels.laws` (the paper's laws, the one source of each),
:mod:`~unified_ic.kernels.filter` (the admittance filter: its ODE, step and anchor),
:mod:`~unified_ic.kernels.arm` (task inertia, torque mapping and limits),
:mod:`~unified_ic.kernels.so3` (the pose errors), :mod:`~unified_ic.kernels.pose` (one call per
sample of each law on the arm) and :mod:`~unified_ic.kernels.linalg`.
"""

from unified_ic.kernels._compile import BACKEND, BACKENDS
from unified_ic.kernels.arm import (
    arm_torque,
    arm_torque_into,
    regular_task_inertia,
    saturate,
    task_inertia_terms,
    task_inertia_terms_into,
)
from unified_ic.kernels.filter import anchor_drift, target_acceleration, trapezoid_step
from unified_ic.kernels.laws import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
    position_loop_force,
    reset_admittance_state,
)
from unified_ic.kernels.pose import (
    admittance_pose_sample,
    admittance_pose_sample_into,
    admittance_pose_step,
    hybrid_pose_switch_into,
    impedance_pose_force,
    impedance_pose_force_into,
)
from unified_ic.kernels.so3 import (
    pose_difference,
    pose_retract,
)

__all__ = [
    "BACKEND",
    "BACKENDS",
    "admittance_pose_sample",
    "admittance_pose_sample_into",
    "admittance_pose_step",
    "anchor_drift",
    "arm_torque",
    "arm_torque_into",
    "error_acceleration",
    "hybrid_pose_switch_into",
    "impedance_force",
    "impedance_force_rate",
    "impedance_pose_force",
    "impedance_pose_force_into",
    "pose_difference",
    "pose_retract",
    "position_loop_force",
    "regular_task_inertia",
    "reset_admittance_state",
    "saturate",
    "target_acceleration",
    "task_inertia_terms",
    "task_inertia_terms_into",
    "trapezoid_step",
]
