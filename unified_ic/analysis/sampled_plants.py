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
- :class:`SoftContactPlant`: the same task dynamics as MuJoCo steps them: semi-implicit
  Euler with the contact's forces computed from the state at the step's start (MuJoCo's
  soft constraint: a spring, a damper and an added mass along the normal; sticking friction
  as a damper with an added mass on the contact point's tangential velocity), see
  :mod:`unified_ic.plants.mujoco_contact`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.linalg

from unified_ic.validation import FloatArray

__all__ = ["ImplicitContactPlant", "SampledPlant", "SoftContactPlant", "SpringPlant"]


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


@dataclass(frozen=True, eq=False)
class SoftContactPlant:
    r""":math:`\Lambda \ddot e = F + w` stepped as MuJoCo does, in contact.

    MuJoCo computes the constraint forces of a step from the state at its start, jointly
    with the acceleration they produce (its soft constraint :math:`R f = a_{ref} - a`), and
    then integrates by semi-implicit Euler. With the table realised as
    :class:`~unified_ic.plants.mujoco_contact.ContactRealisation` does, the normal row is a
    spring :math:`k`, a damper :math:`c` and an added mass :math:`m_a`; the friction rows of
    a sticking contact have no spring, an added mass :math:`m_t` and a damper :math:`c_t`
    on the contact point's tangential velocities :math:`G \dot e`. Over one sample, with
    :math:`\ddot e` the step's acceleration:

    .. math::
        \Lambda \ddot e = F + w, \qquad
        w = -K_c e - C_c \dot e - m_a n n^T \ddot e - G^T (m_t G \ddot e + c_t G \dot e),

        \dot e^+ = \dot e + \Delta t\, \ddot e, \qquad e^+ = e + \Delta t\, \dot e^+,

    :math:`K_c = k\, n n^T`, :math:`C_c = c\, n n^T`. The wrench after the sample is this
    :math:`w`: MuJoCo's contact force (and the wrist sensor) of the step, of the state at its
    start. (PyBullet's contact, :class:`ImplicitContactPlant`, is of the state at the end.)

    Attributes:
        inertia: :math:`\Lambda` (d x d) [kg, kg m^2].
        stiffness: :math:`k` [N/m].
        damping: :math:`c` [N s/m].
        normal: The normal direction in task coordinates, shape (d,).
        added_mass: :math:`m_a` [kg].
        constraint: :math:`G`, shape (m, d), or ``None`` (frictionless).
        friction_mass: :math:`m_t` [kg].
        friction_damping: :math:`c_t` [N s/m] (a sticking contact creeps at the tangential
            force over it).
    """

    inertia: FloatArray
    stiffness: float
    damping: float
    normal: FloatArray
    added_mass: float = 0.0
    constraint: FloatArray | None = None
    friction_mass: float = 0.0
    friction_damping: float = 0.0

    @property
    def dimension(self) -> int:
        return int(self.inertia.shape[0])

    def step_matrices(self, dt: float) -> tuple[FloatArray, FloatArray]:
        d = self.dimension
        outer = np.outer(self.normal, self.normal)
        g = np.zeros((0, d)) if self.constraint is None else np.asarray(self.constraint)
        tangential = g.T @ g
        inertia = self.inertia + self.added_mass * outer + self.friction_mass * tangential
        # the acceleration from (e, de) and from F: Lambda_eff dde = F - K_c e - (C_c + c_t G'G) de
        generator = np.hstack(
            [-self.stiffness * outer, -(self.damping * outer + self.friction_damping * tangential)]
        )
        solved = np.linalg.solve(inertia, np.hstack([generator, np.eye(d)]))
        acceleration_state, acceleration_force = solved[:, : 2 * d], solved[:, 2 * d :]
        rate_state = np.hstack([np.zeros((d, d)), np.eye(d)]) + dt * acceleration_state
        rate_force = dt * acceleration_force
        position_state = np.hstack([np.eye(d), np.zeros((d, d))]) + dt * rate_state
        position_force = dt * rate_force
        wrench_state = self.inertia @ acceleration_state  # w = Lambda dde - F
        wrench_force = self.inertia @ acceleration_force - np.eye(d)
        a = np.vstack([position_state, rate_state, wrench_state])
        b = np.vstack([position_force, rate_force, wrench_force])
        return a, b
