"""Gains of the interaction controllers, as immutable validated objects.

All matrices are task-space matrices of size ``dimension`` x ``dimension``; a scalar means
that scalar times the identity and a vector means a diagonal matrix. Units are those of the
task coordinates: [kg], [N s/m], [N/m] for a translational task.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import numpy.typing as npt
import scipy.linalg

from unified_ic.exceptions import InvalidParameterError
from unified_ic.kernels.records import pack_filter, pack_impedance, pack_loop
from unified_ic.validation import FloatArray, as_gain_matrix, check_positive

__all__ = [
    "InertiaShapedGains",
    "PositionLoopGains",
    "TargetImpedance",
    "damping_for_ratio",
    "discrete_filter",
]

_dot = np.dot  # the same BLAS products as ``@``, with less overhead per call


def _sqrt_spd(matrix: FloatArray) -> FloatArray:
    eigenvalues, vectors = np.linalg.eigh(matrix)
    return (vectors * np.sqrt(np.clip(eigenvalues, 0.0, None))) @ vectors.T


def damping_for_ratio(inertia: FloatArray, stiffness: FloatArray, ratio: float) -> FloatArray:
    r"""Damping matrix giving the damping ratio ``ratio`` on every mode of (inertia, stiffness).

    .. math::  D = 2 \zeta\, M^{1/2} \left(M^{-1/2} K M^{-1/2}\right)^{1/2} M^{1/2}

    which is :math:`2 \zeta \sqrt{K M}` in one dimension.
    """
    ratio = check_positive("damping_ratio", ratio)
    root_inertia = _sqrt_spd(inertia)
    inverse_root = np.linalg.inv(root_inertia)
    return (
        2.0
        * ratio
        * root_inertia
        @ _sqrt_spd(inverse_root @ stiffness @ inverse_root)
        @ root_inertia
    )


def discrete_filter(
    inertia: FloatArray, damping: FloatArray, stiffness: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray]:
    r"""The admittance filter (6) sampled exactly with a zero-order hold of the force:
    :math:`(e, \dot e)_{k+1} = \Phi\, (e, \dot e)_k + \Gamma F_k` for
    :math:`M \ddot e + D \dot e + K e = F`. Returns :math:`(\Phi, \Gamma)`, shapes
    (2d, 2d) and (2d, d), from one matrix exponential."""
    d = inertia.shape[0]
    inverse_inertia = np.linalg.inv(inertia)
    generator = np.zeros((3 * d, 3 * d))
    generator[:d, d : 2 * d] = np.eye(d)
    generator[d : 2 * d, :d] = -inverse_inertia @ stiffness
    generator[d : 2 * d, d : 2 * d] = -inverse_inertia @ damping
    generator[d : 2 * d, 2 * d :] = inverse_inertia
    discrete = scipy.linalg.expm(generator * dt)
    return discrete[: 2 * d, : 2 * d].copy(), discrete[: 2 * d, 2 * d :].copy()


def _frozen(matrix: FloatArray) -> FloatArray:
    """A read-only copy: gains are validated once and must not change behind the check."""
    copy = np.array(matrix, dtype=float)
    copy.setflags(write=False)
    return copy


def _dimension(values: tuple[npt.ArrayLike | None, ...], dimension: int | None) -> int:
    if dimension is not None:
        if int(dimension) != dimension or dimension < 1:
            raise InvalidParameterError("dimension", dimension, "an integer >= 1")
        return int(dimension)
    for value in values:
        if value is not None and np.ndim(value) > 0:
            return int(np.shape(value)[0])
    return 1


@dataclass(frozen=True, eq=False, init=False)
class TargetImpedance:
    r"""The desired impedance of eq. (2): :math:`M_d \ddot e + D_d \dot e + K_d e = F_{ext}`.

    Attributes:
        inertia: Desired inertia :math:`M_d` [kg], or ``None`` to use the controller model's
            own task inertia :math:`\Lambda` (then impedance control needs no force feedback).
        damping: Desired damping :math:`D_d` [N s/m], positive semi-definite.
        stiffness: Desired stiffness :math:`K_d` [N/m], positive semi-definite.
        dimension: Size of the task space.
    """

    inertia: FloatArray | None
    damping: FloatArray
    stiffness: FloatArray
    dimension: int

    def __init__(
        self,
        inertia: npt.ArrayLike | None,
        damping: npt.ArrayLike,
        stiffness: npt.ArrayLike,
        *,
        dimension: int | None = None,
    ) -> None:
        d = _dimension((inertia, damping, stiffness), dimension)
        object.__setattr__(self, "dimension", d)
        object.__setattr__(
            self, "inertia", None if inertia is None else _frozen(as_gain_matrix("M_d", inertia, d))
        )
        object.__setattr__(
            self, "damping", _frozen(as_gain_matrix("D_d", damping, d, strict=False))
        )
        object.__setattr__(
            self, "stiffness", _frozen(as_gain_matrix("K_d", stiffness, d, strict=False))
        )

    @classmethod
    def with_damping_ratio(
        cls,
        inertia: npt.ArrayLike,
        stiffness: npt.ArrayLike,
        damping_ratio: float = 0.7,
        *,
        dimension: int | None = None,
    ) -> TargetImpedance:
        """Target impedance with :math:`D_d = 2 \\zeta \\sqrt{K_d M_d}` (the paper's 0.7)."""
        d = _dimension((inertia, stiffness), dimension)
        inertia_matrix = as_gain_matrix("M_d", inertia, d)
        stiffness_matrix = as_gain_matrix("K_d", stiffness, d, strict=False)
        damping = damping_for_ratio(inertia_matrix, stiffness_matrix, damping_ratio)
        return cls(inertia_matrix, damping, stiffness_matrix, dimension=d)

    def inertia_or(self, model_inertia: FloatArray) -> FloatArray:
        """:math:`M_d`, or the model's task inertia when the target uses the robot's own."""
        return model_inertia if self.inertia is None else self.inertia

    @cached_property
    def impedance_record(self) -> FloatArray:
        """The impedance law's gains, packed for the kernels
        (:class:`~unified_ic.kernels.records.ImpedanceGains`)."""
        return pack_impedance(self.damping, self.stiffness, self.inertia)

    def filter_record(self, dt: float) -> FloatArray:
        r"""The admittance filter (6) over a sample of ``dt`` [s], packed for the kernels
        (:class:`~unified_ic.kernels.records.FilterGains`): the exact zero-order-hold step
        of a fixed :math:`M_d`, or the trapezoidal step of :math:`M_d = \Lambda`."""
        dt = check_positive("dt", dt)
        trapezoid = 0.5 * dt * self.damping + 0.25 * dt * dt * self.stiffness
        if self.inertia is None:
            return pack_filter(None, None, trapezoid, self.stiffness)
        transition, input_matrix = discrete_filter(self.inertia, self.damping, self.stiffness, dt)
        return pack_filter(transition, input_matrix, trapezoid, self.stiffness)


@dataclass(frozen=True, eq=False, init=False)
class PositionLoopGains:
    r"""Gains of the admittance controller's inner position loop, eq. (4).

    .. math::  F = K_p (x_d - x) - K_v \dot e

    Attributes:
        stiffness: :math:`K_p` [N/m], positive definite (its inverse enters the reset map).
        damping: :math:`K_v` [N s/m], positive semi-definite.
        dimension: Size of the task space.
    """

    stiffness: FloatArray
    damping: FloatArray
    dimension: int
    _stiffness_inverse: FloatArray = field(repr=False, compare=False)

    def __init__(
        self, stiffness: npt.ArrayLike, damping: npt.ArrayLike, *, dimension: int | None = None
    ) -> None:
        d = _dimension((stiffness, damping), dimension)
        object.__setattr__(self, "dimension", d)
        object.__setattr__(self, "stiffness", _frozen(as_gain_matrix("K_p", stiffness, d)))
        object.__setattr__(
            self, "damping", _frozen(as_gain_matrix("K_v", damping, d, strict=False))
        )
        object.__setattr__(self, "_stiffness_inverse", _frozen(np.linalg.inv(self.stiffness)))

    def matrices(self, task_inertia: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:math:`(K_p, K_v)` for the model's current task inertia (fixed gains ignore it)."""
        return self.stiffness, self.damping

    def stiffness_inverse(
        self, task_inertia: FloatArray, inverse_inertia: FloatArray | None = None
    ) -> FloatArray:
        """:math:`K_p^{-1}` (computed once; the task inertia is ignored)."""
        return self._stiffness_inverse

    @cached_property
    def loop_record(self) -> FloatArray:
        """The gains packed for the kernels (:class:`~unified_ic.kernels.records.LoopGains`)."""
        return pack_loop(self.damping, self.stiffness)

    @classmethod
    def with_damping_ratio(
        cls,
        stiffness: npt.ArrayLike,
        inertia: npt.ArrayLike,
        damping_ratio: float = 0.7,
        *,
        dimension: int | None = None,
    ) -> PositionLoopGains:
        """Gains with :math:`K_v = 2 \\zeta \\sqrt{K_p m}` (the paper's 0.7) for inertia m."""
        d = _dimension((stiffness, inertia), dimension)
        stiffness_matrix = as_gain_matrix("K_p", stiffness, d)
        inertia_matrix = as_gain_matrix("inertia", inertia, d)
        damping = damping_for_ratio(inertia_matrix, stiffness_matrix, damping_ratio)
        return cls(stiffness_matrix, damping, dimension=d)


@dataclass(frozen=True)
class InertiaShapedGains:
    r"""Position-loop gains proportional to the model's task inertia.

    .. math::  K_p = \omega^2 \Lambda(q), \qquad K_v = 2 \zeta \omega \Lambda(q)

    so that every task direction, in every posture, is a second-order loop of bandwidth
    :math:`\omega` and damping ratio :math:`\zeta`; the sampled loop is stable for
    :math:`\omega \Delta t` below about 1 (the paper's 1-DoF loop has
    :math:`\sqrt{k_p/m}\,\Delta t = 1` at 1 kHz).

    Attributes:
        bandwidth: :math:`\omega` [rad/s].
        damping_ratio: :math:`\zeta`.
        dimension: Size of the task space.
    """

    bandwidth: float
    damping_ratio: float = 0.7
    dimension: int = 6
    _offset_gain: float = field(init=False, repr=False, compare=False)
    _rate_gain: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_positive("bandwidth", self.bandwidth)
        check_positive("damping_ratio", self.damping_ratio)
        if int(self.dimension) != self.dimension or self.dimension < 1:
            raise InvalidParameterError("dimension", self.dimension, "an integer >= 1")
        omega = self.bandwidth
        object.__setattr__(self, "_offset_gain", float(omega * omega))
        object.__setattr__(self, "_rate_gain", float(2.0 * self.damping_ratio * omega))

    @property
    def offset_gain(self) -> float:
        r""":math:`\omega^2` [1/s^2]."""
        return self._offset_gain

    @property
    def rate_gain(self) -> float:
        r""":math:`2 \zeta \omega` [1/s]."""
        return self._rate_gain

    @cached_property
    def loop_record(self) -> FloatArray:
        """The gains packed for the kernels (:class:`~unified_ic.kernels.records.LoopGains`)."""
        return pack_loop(
            None, None, rate_gain=self._rate_gain, offset_gain=self._offset_gain,
            size=self.dimension,
        )  # fmt: skip

    def matrices(self, task_inertia: FloatArray) -> tuple[FloatArray, FloatArray]:
        r""":math:`(K_p, K_v)` for the task inertia :math:`\Lambda` (d x d)."""
        omega = self.bandwidth
        return omega * omega * task_inertia, 2.0 * self.damping_ratio * omega * task_inertia

    def stiffness_inverse(
        self, task_inertia: FloatArray, inverse_inertia: FloatArray | None = None
    ) -> FloatArray:
        r""":math:`K_p^{-1} = \Lambda^{-1} / \omega^2`, from ``inverse_inertia``
        :math:`\Lambda^{-1}` if the model has it at hand (else inverted here)."""
        if inverse_inertia is None:
            inverse_inertia = np.linalg.inv(task_inertia)
        return inverse_inertia / self._offset_gain
