r"""The gains of the laws as named records, and their packed form.

A law's gains are one named record in the kernels (:class:`ImpedanceGains`,
:class:`LoopGains`, :class:`FilterGains`), so a recipe reads ``gains.damping``, never the
eleventh of seventeen positional arrays. The controllers keep each record *packed*: one
contiguous float array made once at construction (:func:`pack_impedance`,
:func:`pack_loop`, :func:`pack_filter`), which a kernel views as the record again
(:func:`impedance_gains`, :func:`loop_gains`, :func:`filter_gains`) at no cost. (Numba
unboxes a tuple passed from Python by a slow path, about 1.5 us a call; one array costs what
any argument costs.)

Every pair is ordered (damping, stiffness), as in the laws.

Layout of a packed record: ``[d, flag, a, b, matrices...]``: the task dimension, the
record's switch (1.0 or 0.0), two scalars and the matrices row by row.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from unified_ic.kernels._compile import compiled as _compile
from unified_ic.validation import FloatArray

__all__ = [
    "FilterGains",
    "ImpedanceGains",
    "LoopGains",
    "filter_gains",
    "impedance_gains",
    "loop_gains",
    "pack_filter",
    "pack_impedance",
    "pack_loop",
]

_HEADER = 4


class ImpedanceGains(NamedTuple):
    r"""The target impedance (2) as the impedance law (3) reads it.

    Attributes:
        damping: :math:`D_d` (d x d) [N s/m].
        stiffness: :math:`K_d` (d x d) [N/m].
        desired_inertia_inverse: :math:`M_d^{-1}` (d x d) [1/kg]; not read with
            ``model_inertia``.
        model_inertia: :math:`M_d = \Lambda`, the model's task inertia: the law reads no
            measured force.
    """

    damping: FloatArray
    stiffness: FloatArray
    desired_inertia_inverse: FloatArray
    model_inertia: bool


class LoopGains(NamedTuple):
    r"""The admittance controller's position loop (4).

    Attributes:
        damping: :math:`K_v` (d x d) [N s/m] of fixed gains.
        stiffness: :math:`K_p` (d x d) [N/m] of fixed gains.
        stiffness_inverse: :math:`K_p^{-1}` of fixed gains (the reset (11) reads it).
        rate_gain: :math:`2\zeta\omega` [1/s] of inertia-shaped gains.
        offset_gain: :math:`\omega^2` [1/s^2] of inertia-shaped gains.
        shaped: :math:`K_p = \omega^2 \Lambda`, :math:`K_v = 2\zeta\omega\Lambda` at the
            sample's task inertia (else the fixed matrices).
    """

    damping: FloatArray
    stiffness: FloatArray
    stiffness_inverse: FloatArray
    rate_gain: float
    offset_gain: float
    shaped: bool


class FilterGains(NamedTuple):
    r"""The admittance filter (6) over one sample.

    Attributes:
        transition: :math:`\Phi` (2d x 2d), the exact zero-order-hold step of a fixed
            :math:`M_d`.
        input: :math:`\Gamma` (2d x d), its input matrix.
        trapezoid: :math:`T = \frac{\Delta t}{2} D_d + \frac{\Delta t^2}{4} K_d` (d x d), the
            trapezoidal step of :math:`M_d = \Lambda`.
        stiffness: :math:`K_d` (d x d) [N/m].
        exact: The exact step (a fixed :math:`M_d`), else the trapezoidal one.
    """

    transition: FloatArray
    input: FloatArray
    trapezoid: FloatArray
    stiffness: FloatArray
    exact: bool


def _pack(size: int, flag: bool, scalars: tuple[float, float], *matrices: FloatArray) -> FloatArray:
    parts = [np.array([float(size), 1.0 if flag else 0.0, *scalars])]
    parts.extend(np.ascontiguousarray(m, dtype=float).reshape(-1) for m in matrices)
    packed = np.concatenate(parts)
    packed.setflags(write=False)
    return packed


def pack_impedance(
    damping: FloatArray, stiffness: FloatArray, desired_inertia: FloatArray | None
) -> FloatArray:
    r"""The packed :class:`ImpedanceGains` of :math:`D_d`, :math:`K_d` and :math:`M_d`
    (``None``: :math:`M_d = \Lambda`)."""
    size = int(np.shape(stiffness)[0])
    inverse = np.eye(size) if desired_inertia is None else np.linalg.inv(desired_inertia)
    return _pack(size, desired_inertia is None, (0.0, 0.0), damping, stiffness, inverse)


def pack_loop(
    damping: FloatArray | None,
    stiffness: FloatArray | None,
    *,
    rate_gain: float = 0.0,
    offset_gain: float = 0.0,
    size: int | None = None,
) -> FloatArray:
    r"""The packed :class:`LoopGains`: fixed :math:`K_v, K_p` (both given), or inertia-shaped
    ones of ``rate_gain`` :math:`2\zeta\omega` and ``offset_gain`` :math:`\omega^2` (both
    ``None``, with the task dimension ``size``)."""
    if stiffness is None or damping is None:
        if size is None:
            raise ValueError("pack_loop: the task dimension of inertia-shaped gains")
        zero = np.zeros((size, size))
        return _pack(size, True, (rate_gain, offset_gain), zero, zero, zero)
    inverse = np.linalg.inv(stiffness)
    return _pack(int(np.shape(stiffness)[0]), False, (0.0, 0.0), damping, stiffness, inverse)


def pack_filter(
    transition: FloatArray | None,
    input_matrix: FloatArray | None,
    trapezoid: FloatArray,
    stiffness: FloatArray,
) -> FloatArray:
    r"""The packed :class:`FilterGains`: the exact step :math:`(\Phi, \Gamma)` of a fixed
    :math:`M_d`, or (both ``None``) the trapezoidal step with ``trapezoid`` :math:`T`."""
    size = int(np.shape(stiffness)[0])
    exact = transition is not None and input_matrix is not None
    if not exact:
        transition, input_matrix = np.zeros((2 * size, 2 * size)), np.zeros((2 * size, size))
    assert transition is not None and input_matrix is not None
    return _pack(size, exact, (0.0, 0.0), transition, input_matrix, trapezoid, stiffness)


@_compile
def impedance_gains(record: FloatArray) -> ImpedanceGains:
    """The :class:`ImpedanceGains` that ``record`` packs (views of it)."""
    size = int(record[0])
    if record.shape != (_HEADER + 3 * size * size,):
        raise ValueError("impedance_gains: not a packed impedance record")
    square, start = size * size, _HEADER
    damping = record[start : start + square].reshape((size, size))
    stiffness = record[start + square : start + 2 * square].reshape((size, size))
    inverse = record[start + 2 * square : start + 3 * square].reshape((size, size))
    return ImpedanceGains(damping, stiffness, inverse, record[1] != 0.0)


@_compile
def loop_gains(record: FloatArray) -> LoopGains:
    """The :class:`LoopGains` that ``record`` packs (views of it)."""
    size = int(record[0])
    if record.shape != (_HEADER + 3 * size * size,):
        raise ValueError("loop_gains: not a packed position-loop record")
    square, start = size * size, _HEADER
    damping = record[start : start + square].reshape((size, size))
    stiffness = record[start + square : start + 2 * square].reshape((size, size))
    inverse = record[start + 2 * square : start + 3 * square].reshape((size, size))
    return LoopGains(damping, stiffness, inverse, record[2], record[3], record[1] != 0.0)


@_compile
def filter_gains(record: FloatArray) -> FilterGains:
    """The :class:`FilterGains` that ``record`` packs (views of it)."""
    size = int(record[0])
    square = size * size
    if record.shape != (_HEADER + 8 * square,):
        raise ValueError("filter_gains: not a packed filter record")
    start = _HEADER
    transition = record[start : start + 4 * square].reshape((2 * size, 2 * size))
    start += 4 * square
    input_matrix = record[start : start + 2 * square].reshape((2 * size, size))
    start += 2 * square
    trapezoid = record[start : start + square].reshape((size, size))
    stiffness = record[start + square : start + 2 * square].reshape((size, size))
    return FilterGains(transition, input_matrix, trapezoid, stiffness, record[1] != 0.0)
