r"""Closed-form motion of the damped linear oscillator :math:`m \ddot x + c \dot x + k x = F`
over an interval, and the first instant its velocity vanishes: the exact pieces the 1-DoF
plant (:mod:`unified_ic.plants.mass_spring`) is integrated with."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

__all__ = ["first_velocity_zero", "propagate_linear"]


def _propagate_expm(
    position: float,
    velocity: float,
    duration: float,
    mass: float,
    damping: float,
    stiffness: float,
    force: float,
) -> tuple[float, float]:
    generator = np.array(
        [[0.0, 1.0, 0.0], [-stiffness / mass, -damping / mass, force / mass], [0.0, 0.0, 0.0]]
    )
    transition = scipy.linalg.expm(generator * duration)
    state = transition @ np.array([position, velocity, 1.0])
    return float(state[0]), float(state[1])  # fmt: skip


def propagate_linear(
    position: float,
    velocity: float,
    duration: float,
    mass: float,
    damping: float,
    stiffness: float,
    force: float,
) -> tuple[float, float]:
    r"""Exact solution of :math:`m \ddot x + c \dot x + k x = f` after ``duration`` [s].

    Closed forms for every damping regime; for a stiffness so small that
    :math:`k \tau^2 / m < 10^{-6}` (where the closed form would cancel digits) the augmented
    matrix exponential is used instead.

    Args:
        position: :math:`x(0)` [m].
        velocity: :math:`\dot x(0)` [m/s].
        duration: Time :math:`\tau \ge 0` [s].
        mass: :math:`m > 0` [kg].
        damping: :math:`c \ge 0` [N s/m].
        stiffness: :math:`k \ge 0` [N/m].
        force: Constant :math:`f` [N].

    Returns:
        :math:`(x(\tau), \dot x(\tau))`.
    """  # fmt: skip
    tau = duration
    if stiffness > 0.0:
        if stiffness * tau * tau < 1e-6 * mass:
            return _propagate_expm(position, velocity, tau, mass, damping, stiffness, force)
        rest = force / stiffness
        offset = position - rest
        half = -0.5 * damping / mass
        natural_sq = stiffness / mass
        disc = half * half - natural_sq
        z = disc * tau * tau
        if abs(z) < 1e-6:
            decay = math.exp(half * tau)
            e_cosh = decay * (1.0 + z / 2.0 + z * z / 24.0)
            e_sinh = decay * tau * (1.0 + z / 6.0 + z * z / 120.0)
        elif disc > 0.0:
            root = math.sqrt(disc)
            fast = math.exp((half - root) * tau)
            slow = math.exp((half + root) * tau)
            e_cosh = 0.5 * (slow + fast)
            e_sinh = 0.5 * (slow - fast) / root
        else:
            omega = math.sqrt(-disc)
            decay = math.exp(half * tau)
            e_cosh = decay * math.cos(omega * tau)
            e_sinh = decay * math.sin(omega * tau) / omega
        # expm(A tau) = e^{half tau} [(cosh - half sinh/q) I + (sinh/q) A],
        # with A = [[0, 1], [-k/m, -c/m]]
        new_offset = (e_cosh - half * e_sinh) * offset + e_sinh * velocity
        new_velocity = -natural_sq * e_sinh * offset + (e_cosh + half * e_sinh) * velocity
        return rest + new_offset, new_velocity
    if damping > 0.0:
        rate = damping / mass
        terminal = force / damping
        decay = math.exp(-rate * tau)
        new_velocity = terminal + (velocity - terminal) * decay
        new_position = position + terminal * tau + (velocity - terminal) * (1.0 - decay) / rate
        return new_position, new_velocity
    acceleration = force / mass
    return position + velocity * tau + 0.5 * acceleration * tau * tau, velocity + acceleration * tau


def first_velocity_zero(
    position: float, velocity: float, mass: float, damping: float, stiffness: float, force: float
) -> float:
    r"""First time :math:`\tau > 0` [s] at which the velocity of
    :math:`m \ddot x + c \dot x + k x = f` vanishes, or ``inf`` if it never does.

    In closed form: the velocity is :math:`e^{\sigma\tau}(a \cos\omega\tau + b \sin\omega\tau)`
    (underdamped), :math:`\alpha e^{r_1\tau} + \beta e^{r_2\tau}` (overdamped, at most one
    zero), :math:`(a + b\tau) e^{\sigma\tau}` (critical), or the k = 0 forms. A start at rest
    (``velocity == 0``) does not count as a zero.
    """  # fmt: skip
    accel = (force - damping * velocity - stiffness * position) / mass  # v'(0)
    if stiffness > 0.0:
        half = -0.5 * damping / mass
        natural_sq = stiffness / mass
        disc = half * half - natural_sq
        if disc < -1e-12 * natural_sq:
            omega = math.sqrt(-disc)
            a, b = velocity, (accel - half * velocity) / omega
            phase = math.atan2(b, a) + 0.5 * math.pi  # a cos t + b sin t = R cos(t - atan2(b, a))
            theta = phase % math.pi
            if theta <= 1e-12:
                theta = math.pi
            return theta / omega
        if disc > 1e-12 * natural_sq:
            root = math.sqrt(disc)
            fast_root = half - root
            slow_root = natural_sq / fast_root  # product of the roots, without cancellation
            alpha = (accel - fast_root * velocity) / (slow_root - fast_root)
            beta = velocity - alpha
            if alpha == 0.0 or -beta / alpha <= 1.0:
                return math.inf
            return math.log(-beta / alpha) / (slow_root - fast_root)
        slope = accel - half * velocity
        return -velocity / slope if slope != 0.0 and -velocity / slope > 0.0 else math.inf
    if damping > 0.0:
        terminal = force / damping
        if velocity == terminal:
            return math.inf
        ratio = terminal / (terminal - velocity)  # e^{-c tau / m} at the zero
        return -(mass / damping) * math.log(ratio) if 0.0 < ratio < 1.0 else math.inf
    if accel == 0.0:
        return math.inf
    time = -velocity / accel
    return time if time > 0.0 else math.inf
