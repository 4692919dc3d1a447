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
filter state, the rotation vector), so that a diverging run stays detectable. The compiled
code is cached in the user's cache folder (:func:`unified_ic.data.cache_folder`, set by
``UNIFIED_IC_CACHE``), never in the package's folder.
"""

from __future__ import annotations

import inspect
import math
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit
from numba.core import caching

from unified_ic.data import cache_folder
from unified_ic.validation import FloatArray


def _numba_cache_class(name: str) -> Any:
    """A class of Numba's cache machinery (public names in current Numba, with a leading
    underscore in older releases)."""
    return getattr(caching, name, None) or getattr(caching, f"_{name}")


_CacheImpl = _numba_cache_class("CacheImpl")
_NumbaCacheDirLocator = _numba_cache_class("UserProvidedCacheLocator")
_NumbaCacheLocator: Any = caching._CacheLocator
_SourceFileBackedLocatorMixin: Any = caching._SourceFileBackedLocatorMixin

__all__ = [
    "admittance_pose_sample",
    "admittance_pose_sample_into",
    "admittance_pose_step",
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
    "task_inertia_terms",
    "task_inertia_terms_into",
    "trapezoid_step",
]

_uncached: list[str] = []  # kernels that could not be cached (no writable location)
_PACKAGE = Path(__file__).resolve().parent


class _CacheLocator(_SourceFileBackedLocatorMixin, _NumbaCacheLocator):
    """Numba's cache location for this package's functions: ``cache_folder()/numba``, never
    the package's own folder (the installed files are pip's: a cache written there outlives
    ``pip uninstall`` and, left alone, turns the folder into a namespace package that shadows
    a later editable install). Functions of other files are left to Numba's own locators."""

    def __init__(self, py_func: Callable[..., Any], py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        folder = cache_folder() / "numba" / self.get_suitable_cache_subpath(py_file)
        self._cache_path = str(folder)

    def get_cache_path(self) -> str:
        return self._cache_path

    @classmethod
    def from_function(cls, py_func: Callable[..., Any], py_file: str) -> Any:
        if Path(py_file).resolve().parent != _PACKAGE:
            return None
        return super().from_function(py_func, py_file)


# ahead of Numba's in-tree locator (the package's folder); behind its NUMBA_CACHE_DIR locator,
# so that a folder the user names for Numba is honoured (NUMBA_CACHE_LOCATOR_CLASSES, where a
# user sets it, replaces the whole list)
if _CacheLocator not in _CacheImpl._locator_classes:
    _CacheImpl._locator_classes.insert(
        _CacheImpl._locator_classes.index(_NumbaCacheDirLocator) + 1, _CacheLocator
    )


def _compile(function: Callable[..., Any]) -> Any:
    """Numba's ``njit``, cached on disk in :func:`~unified_ic.data.cache_folder` (or in
    ``NUMBA_CACHE_DIR`` where the user sets it); without a writable cache location there,
    compiled uncached (once per process, with one warning) rather than cached anywhere else."""
    source = inspect.getfile(function)
    if any(
        locator.from_function(function, source) is not None
        for locator in (_NumbaCacheDirLocator, _CacheLocator)
    ):
        try:
            return njit(cache=True, nogil=True)(function)
        except RuntimeError:  # a user's NUMBA_CACHE_LOCATOR_CLASSES found no location
            pass
    if not _uncached:
        warnings.warn(
            f"unified_ic: the compiled kernels cannot be cached in {cache_folder() / 'numba'} "
            "(not a writable folder; set UNIFIED_IC_CACHE to one): they compile anew in "
            "every process",
            RuntimeWarning,
            stacklevel=2,
        )
    _uncached.append(function.__name__)
    return njit(nogil=True)(function)


@_compile
def _cholesky(matrix: FloatArray, factor: FloatArray) -> bool:
    """Lower Cholesky factor of the symmetric ``matrix`` (lower triangle read) into the lower
    triangle of ``factor``; False (``factor`` partly written) if not positive definite."""
    size = matrix.shape[0]
    for j in range(size):
        total = matrix[j, j]
        for k in range(j):
            total -= factor[j, k] * factor[j, k]
        if not total > 0.0:  # also catches nan
            return False
        pivot = math.sqrt(total)
        factor[j, j] = pivot
        for i in range(j + 1, size):
            total = matrix[i, j]
            for k in range(j):
                total -= factor[i, k] * factor[j, k]
            factor[i, j] = total / pivot
    return True


@_compile
def _cholesky_inverse(factor: FloatArray) -> FloatArray:
    """:math:`(L L^T)^{-1} = L^{-T} L^{-1}` for the lower factor L, symmetric."""
    size = factor.shape[0]
    inverse_factor = np.zeros((size, size))
    for i in range(size):
        inverse_factor[i, i] = 1.0 / factor[i, i]
        for j in range(i):
            total = 0.0
            for k in range(j, i):
                total -= factor[i, k] * inverse_factor[k, j]
            inverse_factor[i, j] = total / factor[i, i]
    result = np.empty((size, size))
    for i in range(size):
        for j in range(i, size):
            total = 0.0
            for k in range(j, size):
                total += inverse_factor[k, i] * inverse_factor[k, j]
            result[i, j] = total
            result[j, i] = total
    return result


@_compile
def _matvec(matrix: FloatArray, vector: FloatArray) -> FloatArray:
    rows, cols = matrix.shape
    out = np.empty(rows)
    for i in range(rows):
        total = 0.0
        for k in range(cols):
            total += matrix[i, k] * vector[k]
        out[i] = total
    return out


@_compile
def _transposed_matvec(matrix: FloatArray, vector: FloatArray) -> FloatArray:
    rows, cols = matrix.shape
    out = np.zeros(cols)
    for k in range(rows):
        value = vector[k]
        for i in range(cols):
            out[i] += matrix[k, i] * value
    return out


@_compile
def regular_task_inertia(
    inverse_inertia: FloatArray, inverse_bound: FloatArray
) -> tuple[FloatArray, bool]:
    r""":math:`(\Lambda, \mathrm{regular})` from :math:`A = J M^{-1} J^T` and the diagonal
    :math:`b^{-1}` of :math:`B^{-1}`: :math:`\Lambda = A^{-1}` when :math:`A - B^{-1} \succ 0`
    (that is :math:`\Lambda \prec B`); otherwise ``regular`` is False and :math:`\Lambda` is
    not computed (a zero matrix): the caller takes the bounded path."""
    size = inverse_inertia.shape[0]
    if inverse_inertia.shape[1] != size or inverse_bound.shape != (size,):
        raise ValueError("regular_task_inertia: expected a (d, d) matrix and d bounds")
    shifted = inverse_inertia.astype(np.float64)  # a copy, in floats
    for i in range(size):
        shifted[i, i] -= inverse_bound[i]
    factor = np.zeros((size, size))
    if not _cholesky(shifted, factor) or not _cholesky(inverse_inertia, factor):
        return np.zeros((size, size)), False
    return _cholesky_inverse(factor), True


@_compile
def task_inertia_terms_into(
    jacobian: FloatArray,
    inverse_mass: FloatArray,
    velocity: FloatArray,
    inverse_bound: FloatArray,
    inverse_inertia: FloatArray,
    inertia: FloatArray,
    twist: FloatArray,
) -> bool:
    r""":func:`task_inertia_terms` written into the caller's arrays ``inverse_inertia``
    :math:`A` and ``inertia`` :math:`\Lambda` (m x m) and ``twist`` :math:`J \dot q` (m,);
    returns ``regular``. (Numba returns each new array as a fresh Python object, which costs
    more than the arithmetic here: the control path passes arrays it made itself.)"""
    rows, cols = jacobian.shape
    if (
        inverse_mass.shape != (cols, cols)
        or velocity.shape != (cols,)
        or inverse_inertia.shape != (rows, rows)
        or inertia.shape != (rows, rows)
        or twist.shape != (rows,)
    ):
        raise ValueError(
            "task_inertia_terms: expected J (m, n), M^-1 (n, n), v (n,) and outputs (m, m), "
            "(m, m), (m,)"
        )
    product = np.zeros((rows, cols))  # J M^-1
    for i in range(rows):
        for k in range(cols):
            value = jacobian[i, k]
            for j in range(cols):
                product[i, j] += value * inverse_mass[k, j]
    for i in range(rows):
        for j in range(i, rows):
            total = 0.0
            for k in range(cols):
                total += product[i, k] * jacobian[j, k]
            inverse_inertia[i, j] = total
            inverse_inertia[j, i] = total
    regular_inertia, regular = regular_task_inertia(inverse_inertia, inverse_bound)
    inertia[:, :] = regular_inertia
    for i in range(rows):
        total = 0.0
        for k in range(cols):
            total += jacobian[i, k] * velocity[k]
        twist[i] = total
    return regular


@_compile
def task_inertia_terms(
    jacobian: FloatArray, inverse_mass: FloatArray, velocity: FloatArray, inverse_bound: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, bool]:
    r""":math:`(A, \Lambda, J \dot q, \mathrm{regular})` with :math:`A = J M^{-1} J^T`
    (symmetric) and :math:`\Lambda, \mathrm{regular}` as :func:`regular_task_inertia`."""
    rows = jacobian.shape[0]
    inverse_inertia, inertia, twist = np.empty((rows, rows)), np.empty((rows, rows)), np.empty(rows)
    regular = task_inertia_terms_into(
        jacobian, inverse_mass, velocity, inverse_bound, inverse_inertia, inertia, twist
    )
    return inverse_inertia, inertia, twist, regular


@_compile
def _saturate_into(
    torque: FloatArray,
    previous: FloatArray,
    has_previous: bool,
    limits: FloatArray,
    out: FloatArray,
) -> bool:
    """:func:`saturate` written into ``out``; returns whether it differs from ``torque``."""
    size = torque.size
    if (
        torque.ndim != 1
        or previous.shape != (size,)
        or limits.shape != (2, size)
        or out.shape != (size,)
    ):
        raise ValueError("saturate: expected torques (n,), previous (n,) and limits (2, n)")
    changed = False
    for i in range(size):
        value = torque[i]
        if has_previous:
            low, high = previous[i] - limits[1, i], previous[i] + limits[1, i]
            if math.isnan(low) or math.isnan(high):  # a nan bound gives nan, as np.clip does
                value = math.nan
            if value < low:
                value = low
            if value > high:
                value = high
        if value < -limits[0, i]:
            value = -limits[0, i]
        if value > limits[0, i]:
            value = limits[0, i]
        out[i] = value
        if value != torque[i]:
            changed = True
    return changed


@_compile
def saturate(
    torque: FloatArray, previous: FloatArray, has_previous: bool, limits: FloatArray
) -> tuple[FloatArray, bool]:
    r""":math:`\mathrm{clip}(\mathrm{clip}(\tau, \tau_{prev} \pm s), \pm\tau_{max})` and whether
    it differs from :math:`\tau`. ``limits`` is (2, n): :math:`\tau_{max}`, then the rate step
    :math:`s = \dot\tau_{max} \Delta t` (``inf``: no limit); without ``has_previous`` only the
    magnitude is limited. NaN passes through (and counts as saturated)."""
    out = np.empty(torque.size)
    changed = _saturate_into(torque, previous, has_previous, limits, out)
    return out, changed


@_compile
def arm_torque_into(
    force: FloatArray,
    jacobian: FloatArray,
    task_inertia: FloatArray,
    jacobian_dot_v: FloatArray,
    inverse_mass: FloatArray,
    nonlinear: FloatArray,
    q: FloatArray,
    v: FloatArray,
    posture: FloatArray,
    previous: FloatArray,
    has_previous: bool,
    limits: FloatArray,
    raw: FloatArray,
    limited: FloatArray,
) -> bool:
    """:func:`arm_torque` written into the caller's arrays ``raw`` and ``limited`` (n,);
    returns whether they differ."""
    size = q.size
    rows = force.size
    if (
        force.shape != (rows,)
        or jacobian.shape != (rows, size)
        or task_inertia.shape != (rows, rows)
        or jacobian_dot_v.shape != (rows,)
        or inverse_mass.shape != (size, size)
        or nonlinear.shape != (size,)
        or q.shape != (size,)
        or v.shape != (size,)
        or posture.shape != (3, size)
        or raw.shape != (size,)
        or limited.shape != (size,)
    ):
        raise ValueError("arm_torque: the shapes of the task and joint terms do not agree")
    posture_torque = np.empty(size)
    for i in range(size):
        posture_torque[i] = posture[1, i] * (posture[0, i] - q[i]) - posture[2, i] * v[i]
    accel = jacobian_dot_v + _matvec(jacobian, _matvec(inverse_mass, posture_torque))
    task = force - _matvec(task_inertia, accel)
    mapped = _transposed_matvec(jacobian, task)
    for i in range(size):
        raw[i] = mapped[i] + nonlinear[i] + posture_torque[i]
    return _saturate_into(raw, previous, has_previous, limits, limited)


@_compile
def arm_torque(
    force: FloatArray,
    jacobian: FloatArray,
    task_inertia: FloatArray,
    jacobian_dot_v: FloatArray,
    inverse_mass: FloatArray,
    nonlinear: FloatArray,
    q: FloatArray,
    v: FloatArray,
    posture: FloatArray,
    previous: FloatArray,
    has_previous: bool,
    limits: FloatArray,
) -> tuple[FloatArray, FloatArray, bool]:
    r"""The arm's joint torque for the task force :math:`F`, raw and saturated.

    .. math::
        \tau_0 = K_n (q_n - q) - D_n \dot q, \qquad
        \tau = J^T \big(F - \Lambda (\dot J \dot q + J M^{-1} \tau_0)\big) + C \dot q + g
               + \tau_0

    (:math:`J^T (F - \Lambda \dot J \dot q) + N \tau_0` with the dynamically consistent null
    space, in one product with :math:`J^T`). ``posture`` is (3, n): :math:`q_n, K_n, D_n`
    (zero gains: no posture control); ``limits`` as in :func:`saturate`. Returns
    ``(raw, saturated torque, whether they differ)``.
    """
    raw, limited = np.empty(q.size), np.empty(q.size)
    changed = arm_torque_into(
        force, jacobian, task_inertia, jacobian_dot_v, inverse_mass, nonlinear, q, v, posture,
        previous, has_previous, limits, raw, limited,
    )  # fmt: skip
    return raw, limited, changed


# -- the laws of the paper: the one source of eqs. (3), (4) and (11) ---------------------------
# unified_ic.controllers.laws (the NumPy callers and the stability analysis) and the arm's
# one-call samples below both call these.
@_compile
def _square(name: str, size: int, a: FloatArray, b: FloatArray, c: FloatArray) -> None:
    if a.shape != (size, size) or b.shape != (size, size) or c.shape != (size, size):
        raise ValueError(name)


@_compile
def _vectors(name: str, size: int, a: FloatArray, b: FloatArray, c: FloatArray) -> None:
    if a.shape != (size,) or b.shape != (size,) or c.shape != (size,):
        raise ValueError(name)


@_compile
def impedance_force(
    error: FloatArray,
    error_rate: FloatArray,
    wrench_ext: FloatArray,
    inertia_ratio: FloatArray | None,
    task_inertia: FloatArray,
    reference_acceleration: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""Impedance control, eq. (3) lifted to task space:

    .. math::
        F = (\Lambda M_d^{-1} - I) F_{ext} + \Lambda \ddot x_0
            - \Lambda M_d^{-1} (D_d \dot e + K_d e)

    ``inertia_ratio`` is :math:`\Lambda M_d^{-1}`, or ``None`` for :math:`M_d = \Lambda`:
    then :math:`F = \Lambda \ddot x_0 - D_d \dot e - K_d e` and :math:`F_{ext}` is not read
    (impedance control with the model's inertia needs no force sensor)."""
    size = error.size
    message = "impedance_force: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error, error_rate, wrench_ext)
    _vectors(message, size, reference_acceleration, error, error)
    _square(message, size, task_inertia, damping, stiffness)
    force = np.empty(size)
    if inertia_ratio is None:
        for i in range(size):
            inertial = 0.0
            damped = 0.0
            elastic = 0.0
            for k in range(size):
                inertial += task_inertia[i, k] * reference_acceleration[k]
                damped += damping[i, k] * error_rate[k]
                elastic += stiffness[i, k] * error[k]
            force[i] = (inertial - damped) - elastic
        return force
    _square(message, size, inertia_ratio, inertia_ratio, inertia_ratio)
    inner = np.empty(size)  # F_ext - D_d de - K_d e
    for i in range(size):
        damped = 0.0
        elastic = 0.0
        for k in range(size):
            damped += damping[i, k] * error_rate[k]
            elastic += stiffness[i, k] * error[k]
        inner[i] = (wrench_ext[i] - damped) - elastic
    for i in range(size):
        shaped = 0.0
        inertial = 0.0
        for k in range(size):
            shaped += inertia_ratio[i, k] * inner[k]
            inertial += task_inertia[i, k] * reference_acceleration[k]
        force[i] = (shaped - wrench_ext[i]) + inertial
    return force


@_compile
def impedance_force_rate(
    error_rate: FloatArray,
    error_accel: FloatArray,
    wrench_rate: FloatArray,
    inertia_ratio: FloatArray | None,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""The time derivative of (3) along the motion, for constant :math:`\Lambda` and
    :math:`\dddot x_0 = 0`:

    .. math::
        \dot F = (\Lambda M_d^{-1} - I) \dot F_{ext} - \Lambda M_d^{-1} (D_d \ddot e + K_d \dot e)

    (``inertia_ratio`` ``None``: :math:`M_d = \Lambda`, and :math:`\dot F_{ext}` drops out)."""
    size = error_rate.size
    message = "impedance_force_rate: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error_rate, error_accel, wrench_rate)
    _square(message, size, damping, stiffness, stiffness)
    inner = np.empty(size)  # dF_ext - D_d dde - K_d de (without dF_ext for M_d = Lambda)
    for i in range(size):
        damped = 0.0
        elastic = 0.0
        for k in range(size):
            damped += damping[i, k] * error_accel[k]
            elastic += stiffness[i, k] * error_rate[k]
        inner[i] = -damped - elastic if inertia_ratio is None else wrench_rate[i] - damped - elastic
    if inertia_ratio is None:
        return inner
    _square(message, size, inertia_ratio, inertia_ratio, inertia_ratio)
    rate = np.empty(size)
    for i in range(size):
        total = 0.0
        for k in range(size):
            total += inertia_ratio[i, k] * inner[k]
        rate[i] = total - wrench_rate[i]
    return rate


@_compile
def error_acceleration(
    force: FloatArray,
    wrench_ext: FloatArray,
    inverse_inertia: FloatArray,
    reference_acceleration: FloatArray,
) -> FloatArray:
    r"""The model-predicted error acceleration
    :math:`\ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0`."""
    size = force.size
    _vectors("error_acceleration: expected (d,) vectors", size, force, wrench_ext,
             reference_acceleration)  # fmt: skip
    _square("error_acceleration: expected a (d, d) inverse inertia", size, inverse_inertia,
            inverse_inertia, inverse_inertia)  # fmt: skip
    accel = np.empty(size)
    for i in range(size):
        total = 0.0
        for k in range(size):
            total += inverse_inertia[i, k] * (force[k] + wrench_ext[k])
        accel[i] = total - reference_acceleration[i]
    return accel


@_compile
def position_loop_force(
    error: FloatArray,
    error_rate: FloatArray,
    desired_error: FloatArray,
    stiffness: FloatArray,
    damping: FloatArray,
) -> FloatArray:
    r"""The admittance controller's PD position loop, eq. (4), in error coordinates:
    :math:`F = K_p (e_d - e) - K_v \dot e` (:math:`= K_p (x_d - x) - K_v \dot x` for
    :math:`\dot x_0 = 0`)."""
    size = error.size
    _vectors("position_loop_force: expected (d,) vectors", size, error, error_rate,
             desired_error)  # fmt: skip
    _square("position_loop_force: expected (d, d) gains", size, stiffness, damping, damping)
    force = np.empty(size)
    for i in range(size):
        elastic = 0.0
        damped = 0.0
        for k in range(size):
            elastic += stiffness[i, k] * (desired_error[k] - error[k])
            damped += damping[i, k] * error_rate[k]
        force[i] = elastic - damped
    return force


@_compile
def reset_admittance_state(
    error: FloatArray,
    error_rate: FloatArray,
    force: FloatArray,
    force_rate: FloatArray,
    error_accel: FloatArray,
    stiffness_inverse: FloatArray,
    damping: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    r"""The reset map :math:`S_{ai}` of eq. (11) in task space: the admittance filter's
    state for which the position loop (4) continues ``force`` and ``force_rate``,

    .. math::
        e_d = e + K_p^{-1} (F + K_v \dot e), \qquad
        \dot e_d = \dot e + K_p^{-1} (\dot F + K_v \ddot e)

    with :math:`\ddot e` of :func:`error_acceleration`. Returns :math:`(e_d, \dot e_d)`."""
    size = error.size
    message = "reset_admittance_state: expected (d,) vectors and (d, d) matrices"
    _vectors(message, size, error, error_rate, force)
    _vectors(message, size, force_rate, error_accel, error)
    _square(message, size, stiffness_inverse, damping, damping)
    offset = np.empty(size)  # F + K_v de
    offset_rate = np.empty(size)  # dF + K_v dde
    for i in range(size):
        damped = 0.0
        damped_rate = 0.0
        for k in range(size):
            damped += damping[i, k] * error_rate[k]
            damped_rate += damping[i, k] * error_accel[k]
        offset[i] = force[i] + damped
        offset_rate[i] = force_rate[i] + damped_rate
    desired = np.empty(size)
    desired_rate = np.empty(size)
    for i in range(size):
        total = 0.0
        total_rate = 0.0
        for k in range(size):
            total += stiffness_inverse[i, k] * offset[k]
            total_rate += stiffness_inverse[i, k] * offset_rate[k]
        desired[i] = error[i] + total
        desired_rate[i] = error_rate[i] + total_rate
    return desired, desired_rate


@_compile
def _scaled(matrix: FloatArray, factor: float) -> FloatArray:
    r"""``factor * matrix`` (the inertia-shaped gains: :math:`K_p = \omega^2 \Lambda`, ...)."""
    out = np.empty(matrix.shape)
    for i in range(matrix.shape[0]):
        for j in range(matrix.shape[1]):
            out[i, j] = factor * matrix[i, j]
    return out


@_compile
def trapezoid_step(
    inertia: FloatArray,
    trapezoid: FloatArray,
    stiffness: FloatArray,
    error: FloatArray,
    error_rate: FloatArray,
    wrench: FloatArray,
    dt: float,
) -> tuple[FloatArray, FloatArray]:
    r"""One trapezoidal step of the admittance filter (6) with :math:`M_d = M` held over the
    sample, ``trapezoid`` :math:`T = \frac{\Delta t}{2} D_d + \frac{\Delta t^2}{4} K_d`:

    .. math::
        (M + T)\, \dot e^+ = (M - T)\, \dot e + \Delta t\, (F_{ext} - K_d e), \qquad
        e^+ = e + \tfrac{\Delta t}{2} (\dot e + \dot e^+)

    with :math:`M` and :math:`T` symmetric (the lower triangle of :math:`M + T` is read),
    solved by Cholesky when :math:`M + T \succ 0`, else by LU; a non-finite input gives nan.
    Returns :math:`(e^+, \dot e^+)`."""
    size = error.size
    matrix = (size, size)
    if (
        error.shape != (size,)
        or inertia.shape != matrix
        or trapezoid.shape != matrix
        or stiffness.shape != matrix
        or error_rate.shape != (size,)
        or wrench.shape != (size,)
    ):
        raise ValueError("trapezoid_step: expected (d, d) matrices and (d,) vectors")
    left = inertia + trapezoid
    rhs = np.empty(size)
    for i in range(size):
        total = 0.0
        elastic = 0.0
        for k in range(size):
            total += (inertia[i, k] - trapezoid[i, k]) * error_rate[k]
            elastic += stiffness[i, k] * error[k]
        rhs[i] = total + dt * (wrench[i] - elastic)
    factor = np.zeros((size, size))
    rate = np.empty(size)
    if not np.isfinite(left).all() or not np.isfinite(rhs).all():
        rate[:] = math.nan  # a diverged input (LAPACK's LU would refuse it)
    elif _cholesky(left, factor):  # forward, then backward substitution
        for i in range(size):
            total = rhs[i]
            for k in range(i):
                total -= factor[i, k] * rate[k]
            rate[i] = total / factor[i, i]
        for i in range(size - 1, -1, -1):
            total = rate[i]
            for k in range(i + 1, size):
                total -= factor[k, i] * rate[k]
            rate[i] = total / factor[i, i]
    else:
        rate[:] = np.linalg.solve(left, rhs)
    new_error = np.empty(size)
    half = 0.5 * dt
    for i in range(size):
        new_error[i] = error[i] + half * (error_rate[i] + rate[i])
    return new_error, rate


@_compile
def _log3_product(first: FloatArray, second: FloatArray) -> tuple[float, float, float]:
    r"""The rotation vector :math:`\log(R_1 R_2^T)` of the rotation blocks (first three
    columns) of two poses ``[R | p]``, as three floats."""
    r = np.empty((3, 3))  # R_1 R_2^T
    for i in range(3):
        for j in range(3):
            r[i, j] = (
                first[i, 0] * second[j, 0]
                + first[i, 1] * second[j, 1]
                + (first[i, 2] * second[j, 2])
            )
    x, y, z = r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]  # 2 sin(theta) n
    cosine = 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)
    double_sine = math.sqrt(x * x + y * y + z * z)
    angle = math.atan2(0.5 * double_sine, cosine)  # accurate at small angles, unlike acos
    if math.isnan(angle):  # nan (or inf) in a rotation: nan fails every comparison below
        return math.nan, math.nan, math.nan
    if angle < 1e-4:  # theta / (2 sin theta) by its series (error below 1e-17)
        scale = 0.5 + angle * angle / 12.0
        return scale * x, scale * y, scale * z
    if angle < 0.5 * math.pi:  # here sin(theta) > theta / 1.6: the skew part is accurate
        scale = angle / double_sine
        return scale * x, scale * y, scale * z
    # toward pi sin(theta) vanishes: the axis from the symmetric part,
    # (R + R^T)/2 - c I = (1 - c) n n^T, through its largest diagonal entry k (n_k^2 >= 1/3),
    # and the sign of n from the skew part (at pi itself n and -n give the same rotation)
    k = 0
    if r[1, 1] > r[k, k]:
        k = 1
    if r[2, 2] > r[k, k]:
        k = 2
    spread = 1.0 - cosine
    largest = math.sqrt(max((r[k, k] - cosine) / spread, 1.0 / 3.0))
    axis = np.empty(3)
    for j in range(3):
        axis[j] = largest if j == k else (r[k, j] + r[j, k]) / (2.0 * spread * largest)
    skew = (x, y, z)
    scale = -angle if skew[k] < 0.0 else angle
    return scale * axis[0], scale * axis[1], scale * axis[2]


@_compile
def pose_difference(position: FloatArray, reference: FloatArray) -> FloatArray:
    r"""The pose error :math:`(p - p_0,\; \log(R R_0^T))` of two poses ``[R | p]`` (3 x 4)."""
    if position.shape != (3, 4) or reference.shape != (3, 4):
        raise ValueError("pose_difference: expected two (3, 4) poses [R | p]")
    error = np.empty(6)
    for i in range(3):
        error[i] = position[i, 3] - reference[i, 3]
    error[3], error[4], error[5] = _log3_product(position, reference)
    return error


@_compile
def pose_retract(reference: FloatArray, error: FloatArray) -> FloatArray:
    r"""The pose :math:`[\exp(e_r) R_0 \;|\; p_0 + e_p]` for the error :math:`(e_p, e_r)`,
    the inverse of :func:`pose_difference`; :math:`\exp` by Rodrigues' formula."""
    if reference.shape != (3, 4) or error.shape != (6,):
        raise ValueError("pose_retract: expected a (3, 4) pose [R | p] and a (6,) error")
    x, y, z = error[3], error[4], error[5]
    squared = x * x + y * y + z * z
    angle = math.sqrt(squared)
    if angle < 1e-4:  # sin(t)/t and (1 - cos t)/t^2 by their series
        first = 1.0 - squared / 6.0
        second = 0.5 - squared / 24.0
    else:
        half_sine = math.sin(0.5 * angle)
        first = math.sin(angle) / angle
        second = 2.0 * half_sine * half_sine / squared  # (1 - cos t) / t^2 without cancelling
    rotation = np.empty((3, 3))  # I + a [w]x + b [w]x^2, [w]x^2 = w w^T - |w|^2 I
    rotation[0, 0] = 1.0 + second * (x * x - squared)
    rotation[1, 1] = 1.0 + second * (y * y - squared)
    rotation[2, 2] = 1.0 + second * (z * z - squared)
    rotation[0, 1] = second * x * y - first * z
    rotation[1, 0] = second * x * y + first * z
    rotation[0, 2] = second * x * z + first * y
    rotation[2, 0] = second * x * z - first * y
    rotation[1, 2] = second * y * z - first * x
    rotation[2, 1] = second * y * z + first * x
    pose = np.empty((3, 4))
    for i in range(3):
        for j in range(3):
            pose[i, j] = (
                rotation[i, 0] * reference[0, j]
                + rotation[i, 1] * reference[1, j]
                + (rotation[i, 2] * reference[2, j])
            )
        pose[i, 3] = reference[i, 3] + error[i]
    return pose


@_compile
def admittance_pose_step(
    task_inertia: FloatArray,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    error: FloatArray,
    error_rate: FloatArray,
    wrench: FloatArray,
    trapezoid: FloatArray,
    stiffness: FloatArray,
    offset_gain: float,
    rate_gain: float,
    dt: float,
) -> FloatArray:
    r"""One sample of admittance control on the pose space with inertia-shaped gains and
    :math:`M_d = \Lambda`: the steps of
    :meth:`~unified_ic.controllers.AdmittanceController.step_from_errors` in one call, from the
    same kernels.

    1. the filter's error :math:`e_d = x_d \ominus x_0`, :math:`\dot e_d = \dot x_d -
       \dot x_0` (:func:`pose_difference`);
    2. the position loop (4), :math:`F = \Lambda (\omega^2 (e_d - e) - 2\zeta\omega \dot e)`
       (:func:`position_loop_force` with :math:`K_p = \omega^2 \Lambda`,
       :math:`K_v = 2\zeta\omega\Lambda`);
    3. the filter's trapezoidal step (:func:`trapezoid_step`), then :math:`x_d` placed again
       relative to where :math:`x_0` will be after the sample,
       :math:`x_0 \oplus (\dot x_0 \Delta t + \ddot x_0 \Delta t^2/2)`, with
       :math:`\dot x_d = \dot x_0 + \ddot x_0 \Delta t + \dot e_d^+`
       (:meth:`~unified_ic.controllers.admittance_filter.AdmittanceFilter.advance`).

    Returns :math:`F`, the force of this sample; the filter's next state is written into
    ``filter_position`` and ``filter_velocity`` (read first: they are the present state).
    """
    size = error.size
    if (
        filter_velocity.shape != (size,)
        or reference_velocity.shape != (size,)
        or reference_acceleration.shape != (size,)
    ):
        raise ValueError("admittance_pose_step: expected (6,) velocities and accelerations")
    desired = pose_difference(filter_position, reference_position)
    desired_rate = filter_velocity - reference_velocity
    force = position_loop_force(
        error, error_rate, desired, _scaled(task_inertia, offset_gain),
        _scaled(task_inertia, rate_gain),
    )  # fmt: skip
    new_error, new_rate = trapezoid_step(
        task_inertia, trapezoid, stiffness, desired, desired_rate, wrench, dt
    )
    moving = False
    for i in range(size):
        if reference_velocity[i] != 0.0 or reference_acceleration[i] != 0.0:
            moving = True
    if not moving:  # x_0 at rest: no drift, and dx_d = de_d
        filter_position[:] = pose_retract(reference_position, new_error)
        filter_velocity[:] = new_rate
        return force
    drift = reference_velocity * dt + (0.5 * dt * dt) * reference_acceleration
    anchor = pose_retract(reference_position, drift)
    filter_position[:] = pose_retract(anchor, new_error)
    filter_velocity[:] = reference_velocity + reference_acceleration * dt + new_rate
    return force


@_compile
def admittance_pose_sample_into(
    task_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench: FloatArray,
    trapezoid: FloatArray,
    stiffness: FloatArray,
    offset_gain: float,
    rate_gain: float,
    dt: float,
    force: FloatArray,
) -> None:
    """:func:`admittance_pose_sample` with the force written into the caller's array
    ``force`` (6,)."""
    if velocity.shape != reference_velocity.shape or force.shape != velocity.shape:
        raise ValueError("admittance_pose_sample: expected (6,) velocities and force")
    force[:] = admittance_pose_step(
        task_inertia,
        filter_position,
        filter_velocity,
        reference_position,
        reference_velocity,
        reference_acceleration,
        pose_difference(position, reference_position),
        velocity - reference_velocity,
        wrench,
        trapezoid,
        stiffness,
        offset_gain,
        rate_gain,
        dt,
    )


@_compile
def admittance_pose_sample(
    task_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench: FloatArray,
    trapezoid: FloatArray,
    stiffness: FloatArray,
    offset_gain: float,
    rate_gain: float,
    dt: float,
) -> FloatArray:
    r""":func:`admittance_pose_step` from the measured pose ``[R | p]`` and twist: the errors
    :math:`e = x \ominus x_0` (:func:`pose_difference`), :math:`\dot e = \dot x - \dot x_0`
    formed first, in the same call."""
    force = np.empty(velocity.size)
    admittance_pose_sample_into(
        task_inertia, position, velocity, filter_position, filter_velocity, reference_position,
        reference_velocity, reference_acceleration, wrench, trapezoid, stiffness, offset_gain,
        rate_gain, dt, force,
    )  # fmt: skip
    return force


@_compile
def hybrid_pose_switch_into(
    task_inertia: FloatArray,
    inverse_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    wrench: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
    trapezoid: FloatArray,
    offset_gain: float,
    rate_gain: float,
    dt: float,
    filter_position: FloatArray,
    filter_velocity: FloatArray,
    force: FloatArray,
) -> None:
    r"""The hybrid controller's switch to admittance on the pose space, with
    :math:`M_d = \Lambda` and inertia-shaped gains, in one call: the steps of
    :meth:`~unified_ic.controllers.HybridController.step` at a switch, from the same kernels.

    1. the errors :math:`e = x \ominus x_0`, :math:`\dot e = \dot x - \dot x_0` and the
       impedance force (3), :math:`F = \Lambda \ddot x_0 - D_d \dot e - K_d e`
       (:func:`impedance_force`);
    2. its rate along the motion, :math:`\dot F = -D_d \ddot e - K_d \dot e` with
       :math:`\ddot e = \Lambda^{-1}(F + F_{ext}) - \ddot x_0` (with :math:`M_d = \Lambda`
       the measured force's rate drops out of :math:`\dot F`;
       :func:`~unified_ic.controllers.laws.impedance_force_rate`);
    3. the reset map :math:`S_{ai}` (11) with :math:`K_p^{-1} = \Lambda^{-1}/\omega^2`,
       :math:`K_v = 2\zeta\omega\Lambda`: :math:`e_d = e + K_p^{-1}(F + K_v \dot e)`,
       :math:`\dot e_d = \dot e + K_p^{-1}(\dot F + K_v \ddot e)`
       (:func:`~unified_ic.controllers.laws.reset_admittance_state`), and the filter state
       :math:`x_d = x_0 \oplus e_d`, :math:`\dot x_d = \dot x_0 + \dot e_d`;
    4. the admittance sample from there (:func:`admittance_pose_step`).

    ``inverse_inertia`` is :math:`\Lambda^{-1}` (the model's). The force of the sample is
    written into ``force`` (6,), the filter's state after it into ``filter_position``
    (3 x 4) and ``filter_velocity`` (6,).
    """
    size = velocity.size
    if (
        inverse_inertia.shape != (size, size)
        or wrench.shape != (size,)
        or reference_velocity.shape != (size,)
        or filter_position.shape != (3, 4)
        or filter_velocity.shape != (size,)
        or force.shape != (size,)
    ):
        raise ValueError(
            "hybrid_pose_switch: expected a (6, 6) inverse inertia, (6,) wrench, velocities "
            "and force, and a (3, 4) filter pose"
        )
    error = pose_difference(position, reference_position)
    error_rate = velocity - reference_velocity
    impedance = impedance_force(
        error, error_rate, wrench, None, task_inertia, reference_acceleration, damping, stiffness
    )
    error_accel = error_acceleration(impedance, wrench, inverse_inertia, reference_acceleration)
    impedance_rate = impedance_force_rate(error_rate, error_accel, wrench, None, damping, stiffness)
    desired, desired_rate = reset_admittance_state(
        error, error_rate, impedance, impedance_rate, error_accel,
        _scaled(inverse_inertia, 1.0 / offset_gain), _scaled(task_inertia, rate_gain),
    )  # fmt: skip
    filter_position[:, :] = pose_retract(reference_position, desired)
    filter_velocity[:] = reference_velocity + desired_rate
    force[:] = admittance_pose_step(
        task_inertia,
        filter_position,
        filter_velocity,
        reference_position,
        reference_velocity,
        reference_acceleration,
        error,
        error_rate,
        wrench,
        trapezoid,
        stiffness,
        offset_gain,
        rate_gain,
        dt,
    )


@_compile
def impedance_pose_force_into(
    task_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
    force: FloatArray,
) -> None:
    """:func:`impedance_pose_force` written into the caller's array ``force`` (6,)."""
    if velocity.shape != reference_velocity.shape or force.shape != velocity.shape:
        raise ValueError("impedance_pose_force: expected (6,) velocities and force")
    force[:] = impedance_force(
        pose_difference(position, reference_position),
        velocity - reference_velocity,
        velocity,  # not read: M_d = Lambda
        None,
        task_inertia,
        reference_acceleration,
        damping,
        stiffness,
    )


@_compile
def impedance_pose_force(
    task_inertia: FloatArray,
    position: FloatArray,
    velocity: FloatArray,
    reference_position: FloatArray,
    reference_velocity: FloatArray,
    reference_acceleration: FloatArray,
    damping: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r""":func:`impedance_force` with :math:`M_d = \Lambda` on the pose space from the measured pose
    ``[R | p]`` and twist: the errors :math:`e = x \ominus x_0` (:func:`pose_difference`),
    :math:`\dot e = \dot x - \dot x_0` formed first, in the same call."""
    force = np.empty(velocity.size)
    impedance_pose_force_into(
        task_inertia, position, velocity, reference_position, reference_velocity,
        reference_acceleration, damping, stiffness, force,
    )  # fmt: skip
    return force
