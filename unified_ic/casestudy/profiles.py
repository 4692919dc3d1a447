"""Stiffness and equilibrium profiles of the case study (Figs. 7-15)."""

from __future__ import annotations

import math

__all__ = [
    "ENVIRONMENTS",
    "VARYING_DURATION",
    "varying_stiffness",
]

#: The soft, intermediate and stiff environments of Section IV-C [N/m].
ENVIRONMENTS = {"soft": 10.0, "intermediate": 300.0, "stiff": 3200.0}

#: Length of the varying-stiffness run of Figs. 12-15 [s].
VARYING_DURATION = 5.0

_STIFF, _SOFT = 2500.0, 10.0
_RAMP_START, _RAMP_END = 1.5, 3.5


def varying_stiffness(t: float) -> float:
    """The stiffness profile of Fig. 12 [N/m] at time ``t`` [s].

    The paper gives it only as a plot: a step response in stiff contact (2500 N/m), and from
    t = 1.5 s a continuous change of the stiffness. We take a half-cosine from 2500 N/m down
    to the soft environment's 10 N/m between 1.5 s and 3.5 s, then constant.
    """
    if t <= _RAMP_START:
        return _STIFF
    if t >= _RAMP_END:
        return _SOFT
    phase = (t - _RAMP_START) / (_RAMP_END - _RAMP_START)
    return _SOFT + (_STIFF - _SOFT) * 0.5 * (1.0 + math.cos(math.pi * phase))
