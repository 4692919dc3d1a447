r"""Compiled kernels for the per-sample algebra of the control path: each law once.

Every sample, the arm stack does a few dozen operations on 6 x 6 matrices and 7-vectors. In
NumPy each of them costs about half a microsecond of call overhead, more than its
arithmetic. These kernels, compiled by Numba on first use and cached on disk, do one sample of
a law in one call. Each law and each sample is written once, and every caller runs that one
source:

- :mod:`~unified_ic.kernels.laws`: the equations, in error coordinates (impedance (3) and its
  rate, the error acceleration, the position loop (4), the reset (11));
  :mod:`~unified_ic.kernels.filter`: the admittance filter (6) over a sample;
- :mod:`~unified_ic.kernels.samples`: the recipes, one sample of each law (an admittance
  sample, the switch with (11), the handover's blend), which the sampled analysis evaluates
  on basis vectors;
- :mod:`~unified_ic.kernels.points`: the controllers' samples in one call each, on either
  task space (a vector or a 3 x 4 pose), gains packed as records
  (:mod:`~unified_ic.kernels.records`);
- :mod:`~unified_ic.kernels.arm` (task inertia, torque mapping and limits),
  :mod:`~unified_ic.kernels.so3` (the pose errors) and :mod:`~unified_ic.kernels.linalg`.

The control path's kernels write into arrays their callers make (the ``_into`` forms):
Numba wraps every array a kernel returns in a new Python object, which costs more than the
kernel's arithmetic (``benchmarks/bench_controller_call.py`` measures it).

Each kernel evaluates the formula of its docstring for any task dimension ``d`` (the tests
use d = 1, 3 and 6) and checks that the shapes of its arguments agree (a ``ValueError``
otherwise: a compiled loop does not check its indices). A nan or inf in the input gives nan
in the output (torques, forces, the filter state, the rotation vector), so that a diverging
run stays detectable. The backend is the one choice: Numba, or the same functions as plain
Python with ``UNIFIED_IC_KERNELS=python`` (the tests compare the two); the cache lives in the
user's cache folder (:func:`unified_ic.data.cache_folder`, set by ``UNIFIED_IC_CACHE``),
never in the package's folder (:mod:`unified_ic.kernels._compile`).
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
from unified_ic.kernels.filter import (
    anchor_drift,
    filter_step,
    target_acceleration,
    trapezoid_step,
)
from unified_ic.kernels.laws import (
    error_acceleration,
    impedance_force,
    impedance_force_rate,
    loop_matrices,
    loop_stiffness_inverse,
    position_loop_force,
    reset_admittance_state,
)
from unified_ic.kernels.points import (
    admittance_force_into,
    admittance_point_into,
    impedance_point_into,
    space_difference,
    space_retract,
    switch_point_into,
)
from unified_ic.kernels.records import (
    FilterGains,
    ImpedanceGains,
    LoopGains,
    filter_gains,
    impedance_gains,
    loop_gains,
    pack_filter,
    pack_impedance,
    pack_loop,
)
from unified_ic.kernels.samples import admittance_sample, blend, switch_sample
from unified_ic.kernels.so3 import (
    pose_difference,
    pose_retract,
)

__all__ = [
    "BACKEND",
    "BACKENDS",
    "FilterGains",
    "ImpedanceGains",
    "LoopGains",
    "admittance_force_into",
    "admittance_point_into",
    "admittance_sample",
    "anchor_drift",
    "arm_torque",
    "arm_torque_into",
    "blend",
    "error_acceleration",
    "filter_gains",
    "filter_step",
    "impedance_force",
    "impedance_force_rate",
    "impedance_gains",
    "impedance_point_into",
    "loop_gains",
    "loop_matrices",
    "loop_stiffness_inverse",
    "pack_filter",
    "pack_impedance",
    "pack_loop",
    "pose_difference",
    "pose_retract",
    "position_loop_force",
    "regular_task_inertia",
    "reset_admittance_state",
    "saturate",
    "space_difference",
    "space_retract",
    "switch_point_into",
    "switch_sample",
    "target_acceleration",
    "task_inertia_terms",
    "task_inertia_terms_into",
    "trapezoid_step",
]
