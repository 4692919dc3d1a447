"""The case-study parameters of Section IV-A, validated."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from unified_ic.exceptions import InvalidParameterError
from unified_ic.validation import check_nonnegative, check_positive, samples_in

__all__ = ["NOMINAL", "SETTLE_TOLERANCE", "CaseStudyParameters"]

#: A run counts as settled when its normalized deviation varies by at most this much
#: (peak to peak) over the last 0.5 s.
SETTLE_TOLERANCE = 0.05


@dataclass(frozen=True)
class CaseStudyParameters:
    """Everything that defines the 1-DoF case study (SI units).

    Defaults are the values of Section IV-A. Gains left ``None`` are derived as in the paper:
    ``k_d = 2 * 0.7 * sqrt(k_p * m)``, ``M_d = m_hat``, ``D_d = 2 * 0.7 * sqrt(K_d * M_d)``.

    Attributes:
        m: Plant mass [kg].
        m_hat: The controllers' estimate of the mass [kg].
        c_v: Viscous friction [N s/m].
        F_c: Coulomb friction [N].
        k_p: Position-loop stiffness [N/m].
        k_d: Position-loop damping [N s/m].
        M_d: Desired inertia [kg].
        K_d: Desired stiffness [N/m].
        D_d: Desired damping [N s/m].
        dt: Controller sampling period [s].
        delay: Delay of the force measurement [s].
        noise_power: Noise power of the force measurement [N^2 s].
        damping_ratio: Ratio used for the derived dampings.
        handover_time: The hybrid's handover at the switches back to impedance [s] (0: the
            paper's law, a force jump; see :class:`~unified_ic.controllers.HybridController`).
    """

    m: float = 1.0
    m_hat: float = 0.8
    c_v: float = 1.0
    F_c: float = 3.0
    k_p: float = 1e6
    k_d: float | None = None
    M_d: float | None = None
    K_d: float = 100.0
    D_d: float | None = None
    dt: float = 1e-3
    delay: float = 2e-3
    noise_power: float = 1e-3
    damping_ratio: float = 0.7
    handover_time: float = 0.0

    def __post_init__(self) -> None:
        for name in ("m", "m_hat", "k_p", "dt", "damping_ratio"):
            check_positive(name, getattr(self, name))
        for name in ("c_v", "F_c", "K_d", "delay", "noise_power", "handover_time"):
            check_nonnegative(name, getattr(self, name))
        if self.M_d is not None:
            check_positive("M_d", self.M_d)
        for name in ("k_d", "D_d"):
            if getattr(self, name) is not None:
                check_nonnegative(name, getattr(self, name))
        if self.delay > 0.0:
            samples_in("delay", self.delay, self.dt)

    # derived gains ---------------------------------------------------------------
    @property
    def position_damping(self) -> float:
        """k_d [N s/m]."""
        return (
            self.k_d
            if self.k_d is not None
            else 2 * self.damping_ratio * math.sqrt(self.k_p * self.m)
        )

    @property
    def desired_inertia(self) -> float:
        """M_d [kg]."""
        return self.M_d if self.M_d is not None else self.m_hat

    @property
    def desired_damping(self) -> float:
        """D_d [N s/m]."""
        if self.D_d is not None:
            return self.D_d
        return 2 * self.damping_ratio * math.sqrt(self.K_d * self.desired_inertia)

    def nominal(self) -> CaseStudyParameters:
        """The ideal model of the stability analysis (Section IV-B): no friction, noise,
        delay or model uncertainty, so ``m_hat = m`` and ``M_d = m_hat`` unless given."""
        return replace(self, m_hat=self.m, c_v=0.0, F_c=0.0, delay=0.0, noise_power=0.0)

    def with_overrides(self, **overrides: float | None) -> CaseStudyParameters:
        """A copy with some fields replaced (``None`` values are ignored)."""
        known = {f.name for f in fields(self)}
        for name in overrides:
            if name not in known:
                raise InvalidParameterError("parameter", name, f"one of {sorted(known)}")
        return replace(self, **{k: v for k, v in overrides.items() if v is not None})


#: Section IV-A as printed.
NOMINAL = CaseStudyParameters()
