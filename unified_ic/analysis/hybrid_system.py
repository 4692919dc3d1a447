r"""The nominal switched linear system of Section III and its discrete equivalent.

With the environment a spring :math:`F_{ext} = -K_e e` (8) and a fixed virtual equilibrium
(9), impedance phases evolve :math:`X_i = (e, \dot e)` by :math:`A_i`, admittance phases evolve
:math:`X_a = (e, \dot e, e_d, \dot e_d)` by :math:`A_a` (10), and the switches map the states by
:math:`S_{ai}` (12) and :math:`S_{ia} = [I\; 0]` (14). Over one period

.. math::
    X_i(t_0 + (k+1)\delta) = \Phi\, X_i(t_0 + k\delta), \qquad
    \Phi = S_{ia} e^{A_a n \delta} S_{ai} e^{A_i (1-n)\delta}                    \quad (16)

and the discrete equivalent subsystem (18) is :math:`A_{eq} = \delta^{-1} \ln \Phi`.

**Stability test.** The eigenvalues of any logarithm of :math:`\Phi` are
:math:`\ln|\mu| + i(\arg\mu + 2\pi k)` for the eigenvalues :math:`\mu` of :math:`\Phi`; whatever
the branch, :math:`\mathrm{Re}\,\lambda(A_{eq}) = \ln|\mu| / \delta`. Hence :math:`A_{eq}` is
Hurwitz (Theorem 1) exactly when the spectral radius :math:`\rho(\Phi) < 1`. This module
decides stability that way; the matrix logarithm is offered for inspection only, since it
has branch ambiguities and has no real value when :math:`\Phi` has eigenvalues on the
negative real axis.

Everything is written for a task space of any dimension ``d`` with matrix gains. The plant
inertia :math:`m` and the controller's model :math:`\Lambda` (the paper's :math:`\hat m`) may
differ; the paper's nominal analysis has them equal, and then :math:`A_i`, :math:`A_a` and
:math:`S_{ai}` reduce to the printed ones. :math:`A_i`, :math:`A_a` and :math:`S_{ai}` are
computed by applying the controllers' own laws (:mod:`unified_ic.kernels.laws`: the
impedance law, the position loop, the filter's ODE and the reset map) to a basis of the state,
never transcribed. The plant may have a viscous damping :math:`C` (the case study's
:math:`c_v`; zero in the paper's analysis).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
import scipy.linalg

from unified_ic.exceptions import InvalidParameterError
from unified_ic.gains import PositionLoopGains, TargetImpedance
from unified_ic.kernels import (
    ImpedanceGains,
    error_acceleration,
    impedance_force,
    impedance_force_rate,
    impedance_gains,
    position_loop_force,
    reset_admittance_state,
    target_acceleration,
)
from unified_ic.validation import FloatArray, as_gain_matrix, check_fraction, check_positive

__all__ = ["LinearHybridSystem"]


@dataclass(frozen=True, eq=False)
class LinearHybridSystem:
    """The switched system (10), (12), (14) for one environment stiffness.

    Attributes:
        plant_inertia: True inertia :math:`m` (d x d) [kg].
        model_inertia: The controller's :math:`\\Lambda` (d x d) [kg].
        target: Desired impedance :math:`M_d, D_d, K_d` (``inertia=None`` means
            :math:`M_d = \\Lambda`).
        position_gains: :math:`K_p, K_v`.
        environment_stiffness: :math:`K_e` (d x d) [N/m].
        plant_damping: The plant's viscous friction :math:`C` (d x d) [N s/m]; zero in the
            paper, the case study's :math:`c_v` when the analysis models the simulated plant.
    """

    plant_inertia: FloatArray
    model_inertia: FloatArray
    target: TargetImpedance
    position_gains: PositionLoopGains
    environment_stiffness: FloatArray
    plant_damping: FloatArray

    @classmethod
    def create(
        cls,
        *,
        plant_inertia: npt.ArrayLike,
        target: TargetImpedance,
        position_gains: PositionLoopGains,
        environment_stiffness: npt.ArrayLike,
        model_inertia: npt.ArrayLike | None = None,
        plant_damping: npt.ArrayLike | None = None,
    ) -> LinearHybridSystem:
        """Validate and build; ``model_inertia`` defaults to the plant's (no uncertainty),
        ``plant_damping`` to zero."""
        d = target.dimension
        plant = as_gain_matrix("m", plant_inertia, d)
        model = plant if model_inertia is None else as_gain_matrix("m_hat", model_inertia, d)
        stiffness = as_gain_matrix("k_e", environment_stiffness, d, strict=False)
        damping = (
            np.zeros((d, d))
            if plant_damping is None
            else as_gain_matrix("c_v", plant_damping, d, strict=False)
        )
        return cls(plant, model, target, position_gains, stiffness, damping)

    @property
    def dimension(self) -> int:
        return self.target.dimension

    @cached_property
    def desired_inertia(self) -> FloatArray:
        return self.target.inertia_or(self.model_inertia)

    @cached_property
    def inertia_ratio(self) -> FloatArray:
        r""":math:`\Lambda M_d^{-1}`."""
        return self.model_inertia @ np.linalg.inv(self.desired_inertia)

    @cached_property
    def _impedance(self) -> ImpedanceGains:
        """The impedance law's gains, as the controllers pack them."""
        return impedance_gains(self.target.impedance_record)

    # -- the matrices of (10), (12), (14) ----------------------------------------------
    def plant_acceleration(
        self, error_rate: FloatArray, force: FloatArray, wrench: FloatArray
    ) -> FloatArray:
        r"""The plant: :math:`m \ddot e = F + F_{ext} - C \dot e` (fixed :math:`x_0`;
        :math:`C` the plant's viscous damping, zero in the paper's analysis)."""
        return np.linalg.solve(self.plant_inertia, force + wrench - self.plant_damping @ error_rate)

    def _columns(self, size: int, derivative: Callable[[FloatArray], FloatArray]) -> FloatArray:
        """The matrix of the linear map ``derivative`` on states of ``size``, column by
        column from the basis (the laws are linear in the state)."""
        return np.column_stack([derivative(basis) for basis in np.eye(size)])

    @cached_property
    def A_i(self) -> FloatArray:
        """Impedance-phase system matrix, 2d x 2d: the plant under the impedance law (3),
        from :func:`~unified_ic.kernels.impedance_force`."""
        d, zero = self.dimension, np.zeros(self.dimension)

        def derivative(state: FloatArray) -> FloatArray:
            error, error_rate = state[:d].copy(), state[d:].copy()
            wrench = -self.environment_stiffness @ error
            force = impedance_force(
                error, error_rate, wrench, self.model_inertia, zero, self._impedance
            )
            return np.concatenate([error_rate, self.plant_acceleration(error_rate, force, wrench)])

        return self._columns(2 * d, derivative)

    @cached_property
    def A_a(self) -> FloatArray:
        """Admittance-phase system matrix, 4d x 4d (state e, de, e_d, de_d): the plant under
        the position loop (4) and the filter's ODE (6), from
        :func:`~unified_ic.kernels.position_loop_force` and
        :func:`~unified_ic.kernels.target_acceleration`."""
        d, target, gains = self.dimension, self.target, self.position_gains
        inverse_desired = np.linalg.inv(self.desired_inertia)

        def derivative(state: FloatArray) -> FloatArray:
            error, error_rate = state[:d].copy(), state[d : 2 * d].copy()
            desired, desired_rate = state[2 * d : 3 * d].copy(), state[3 * d :].copy()
            wrench = -self.environment_stiffness @ error
            force = position_loop_force(error, error_rate, desired, gains.damping, gains.stiffness)
            filter_acceleration = target_acceleration(
                desired, desired_rate, wrench, inverse_desired, target.damping, target.stiffness
            )
            return np.concatenate([
                error_rate, self.plant_acceleration(error_rate, force, wrench), desired_rate,
                filter_acceleration,
            ])  # fmt: skip

        return self._columns(4 * d, derivative)

    @cached_property
    def S_ai(self) -> FloatArray:
        """Impedance -> admittance reset map (12), 4d x 2d, from the controllers' laws."""
        d = self.dimension
        columns = []
        zero = np.zeros(d)
        inverse = np.linalg.inv(self.model_inertia)
        gains = self.position_gains
        for j in range(2 * d):
            basis = np.zeros(2 * d)
            basis[j] = 1.0
            error, error_rate = basis[:d].copy(), basis[d:].copy()
            wrench = -self.environment_stiffness @ error
            wrench_rate = -self.environment_stiffness @ error_rate
            force = impedance_force(
                error, error_rate, wrench, self.model_inertia, zero, self._impedance
            )
            accel = error_acceleration(force, wrench, inverse, zero)
            force_rate = impedance_force_rate(
                error_rate, accel, wrench_rate, self.model_inertia, self._impedance
            )
            desired, desired_rate = reset_admittance_state(
                error, error_rate, force, force_rate, accel, gains.damping,
                gains.stiffness_inverse(self.model_inertia),
            )  # fmt: skip
            columns.append(np.concatenate([error, error_rate, desired, desired_rate]))
        return np.column_stack(columns)

    @cached_property
    def S_ia(self) -> FloatArray:
        """Admittance -> impedance map (14), 2d x 4d: keep (e, de), drop the filter."""
        d = self.dimension
        return np.hstack([np.eye(2 * d), np.zeros((2 * d, 2 * d))])

    # -- one period --------------------------------------------------------------------
    def monodromy(self, n: float, delta: float) -> FloatArray:
        """:math:`\\Phi` of (16) for duty cycle ``n`` and period ``delta`` [s]."""
        n = check_fraction("n", n)
        delta = check_positive("delta", delta)
        impedance = scipy.linalg.expm(self.A_i * (1.0 - n) * delta)
        admittance = scipy.linalg.expm(self.A_a * n * delta)
        return self.S_ia @ admittance @ self.S_ai @ impedance

    def spectral_radius(self, n: float, delta: float) -> float:
        """:math:`\\rho(\\Phi)`; the switched system is exponentially stable iff it is < 1."""
        return float(np.max(np.abs(np.linalg.eigvals(self.monodromy(n, delta)))))

    def is_stable(self, n: float, delta: float) -> bool:
        """Theorem 1's test, decided by :math:`\\rho(\\Phi) < 1`."""
        return self.spectral_radius(n, delta) < 1.0

    def discrete_equivalent(self, n: float, delta: float) -> FloatArray:
        """:math:`A_{eq} = \\delta^{-1} \\ln \\Phi` (18), principal real logarithm.

        Raises:
            InvalidParameterError: :math:`\\Phi` has an eigenvalue on the closed negative
                real axis, so it has no real principal logarithm.
        """
        monodromy = self.monodromy(n, delta)
        eigenvalues = np.linalg.eigvals(monodromy)
        bad = (np.abs(eigenvalues.imag) < 1e-12 * np.abs(eigenvalues).max()) & (
            eigenvalues.real <= 0
        )
        if np.any(bad):
            raise InvalidParameterError(
                "(n, delta)",
                (n, delta),
                "a period whose monodromy has no eigenvalue <= 0 "
                "(no real logarithm exists; use spectral_radius)",
            )
        return np.real(scipy.linalg.logm(monodromy)) / delta

    def impedance_is_stable(self) -> bool:
        """Plain impedance control: :math:`A_i` Hurwitz."""
        return bool(np.max(np.linalg.eigvals(self.A_i).real) < 0.0)

    def admittance_is_stable(self) -> bool:
        """Plain (never reset) admittance control: :math:`A_a` Hurwitz."""
        return self.admittance_margin() < 0.0

    def admittance_margin(self) -> float:
        r""":math:`\max \mathrm{Re}\,\lambda(A_a)` [1/s]: plain admittance control's growth
        rate, negative when it is stable."""
        return float(np.max(np.linalg.eigvals(self.A_a).real))
