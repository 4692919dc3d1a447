r"""Plants of the sampled analysis: one sample of the plant as a linear map.

A plant advances the task error :math:`z = (e, \dot e)` over one sample with the force
:math:`F` held, and says what the environment's wrench :math:`w` on it is after the sample
(what a force sensor there measures):

.. math::
    (e_{k+1}, \dot e_{k+1}, w_{k+1}) = A\, (e_k, \dot e_k) + B\, F_k .

- :class:`SpringPlant`: the case study's mass on a spring environment, :math:`m \ddot e =
  F - K_e e - C \dot e`, integrated exactly (as :class:`~unified_ic.plants.MassSpringPlant`
  does); :math:`w = -K_e e`.
- :class:`ImplicitContactPlant`: the arm's task dynamics :math:`\Lambda \ddot e = F + w`
  as PyBullet steps them: semi-implicit Euler, the contact's normal spring-damper evaluated
  at the end of the step (PyBullet's soft contact acts as an implicit spring-damper, see
  ../shared/notes/measured-facts.md), and sticking friction as a constraint on the contact
  point's tangential velocity.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.linalg

from unified_ic.validation import FloatArray

__all__ = ["ImplicitContactPlant", "SampledPlant", "SpringPlant"]


class SampledPlant(Protocol):
    """One sample of a plant as a linear map (see the module's docstring)."""

    @property
    def dimension(self) -> int: ...

    def step_matrices(self, dt: float) -> tuple[FloatArray, FloatArray]:
        """``(A, B)`` of shapes (3d, 2d) and (3d, d)."""
        ...


@dataclass(frozen=True, eq=False)
class SpringPlant:
    """:math:`m \\ddot e = F - K_e e - C \\dot e`, exactly over a sample; :math:`w = -K_e e`.

    Attributes:
        inertia: :math:`m` (d x d) [kg].
        stiffness: :math:`K_e` (d x d) [N/m].
        damping: :math:`C` (d x d) [N s/m], the plant's own viscous friction (not measured).
    """

    inertia: FloatArray
    stiffness: FloatArray
    damping: FloatArray

    @property
    def dimension(self) -> int:
        return int(self.inertia.shape[0])

    def step_matrices(self, dt: float) -> tuple[FloatArray, FloatArray]:
        d = self.dimension
        generator = np.zeros((3 * d, 3 * d))
        generator[:d, d : 2 * d] = np.eye(d)
        inverse_mass = np.linalg.inv(self.inertia)
        generator[d : 2 * d, :d] = -inverse_mass @ self.stiffness
        generator[d : 2 * d, d : 2 * d] = -inverse_mass @ self.damping
        generator[d : 2 * d, 2 * d :] = inverse_mass
        discrete = scipy.linalg.expm(generator * dt)
        state, force = discrete[: 2 * d, : 2 * d], discrete[: 2 * d, 2 * d :]
        wrench = -self.stiffness @ np.hstack([np.eye(d), np.zeros((d, d))])
        return np.vstack([state, wrench @ state]), np.vstack([force, wrench @ force])


@dataclass(frozen=True, eq=False)
class ImplicitContactPlant:
    r""":math:`\Lambda \ddot e = F + w` stepped as PyBullet does, in contact.

    Over one sample: :math:`\Lambda (\dot e^+ - \dot e) = \Delta t\,(F + w^+)`,
    :math:`e^+ = e + \Delta t\,\dot e^+`, with the contact's wrench at the end of the step

    .. math::
        w^+ = -K_c e^+ - C_c \dot e^+ + G^T \lambda, \qquad G \dot e^+ = 0,

    :math:`K_c = k\, n n^T`, :math:`C_c = c\, n n^T` the normal spring-damper along the
    unit 6-vector ``normal``, and :math:`\lambda` the friction force that keeps the contact
    point from sliding (its tangential velocities ``constraint`` :math:`G \dot e`, rows of
    shape (m, d); none for frictionless contact).

    Attributes:
        inertia: :math:`\Lambda` (d x d) [kg, kg m^2].
        stiffness: :math:`k` [N/m].
        damping: :math:`c` [N s/m].
        normal: The normal direction in task coordinates, shape (d,).
        constraint: :math:`G`, shape (m, d), or ``None``.
    """

    inertia: FloatArray
    stiffness: float
    damping: float
    normal: FloatArray
    constraint: FloatArray | None = None

    @property
    def dimension(self) -> int:
        return int(self.inertia.shape[0])

    def step_matrices(self, dt: float) -> tuple[FloatArray, FloatArray]:
        d = self.dimension
        outer = np.outer(self.normal, self.normal)
        spring, damper = self.stiffness * outer, self.damping * outer
        g = np.zeros((0, d)) if self.constraint is None else np.asarray(self.constraint)
        m = g.shape[0]
        # (Lambda / dt + dt K_c + C_c) de+ - G^T lambda = Lambda de / dt + F - K_c e,  G de+ = 0
        kkt = np.zeros((d + m, d + m))
        kkt[:d, :d] = self.inertia / dt + dt * spring + damper
        kkt[:d, d:] = -g.T
        kkt[d:, :d] = g
        rhs_state = np.zeros((d + m, 2 * d))
        rhs_state[:d, :d] = -spring
        rhs_state[:d, d:] = self.inertia / dt
        rhs_force = np.zeros((d + m, d))
        rhs_force[:d] = np.eye(d)
        solution_state = np.linalg.solve(kkt, rhs_state)
        solution_force = np.linalg.solve(kkt, rhs_force)
        rate_state, rate_force = solution_state[:d], solution_force[:d]
        friction_state, friction_force = solution_state[d:], solution_force[d:]
        position_state = np.hstack([np.eye(d), np.zeros((d, d))]) + dt * rate_state
        position_force = dt * rate_force
        wrench_state = -spring @ position_state - damper @ rate_state + g.T @ friction_state
        wrench_force = -spring @ position_force - damper @ rate_force + g.T @ friction_force
        a = np.vstack([position_state, rate_state, wrench_state])
        b = np.vstack([position_force, rate_force, wrench_force])
        return a, b
