"""The ringing of a contact force: its oscillatory part, its peak to peak and the decay of its
envelope (the summary's ``contact_ringing_*`` and ``contact_decay_rate_per_s``)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["moving_average", "ringing", "within"]

#: The contact force's ringing: its oscillatory part is the true normal force minus its
#: moving average over this window [s] (long against the arm's 5-6 Hz contact modes, short
#: against a wipe's slow changes) ...
_RINGING_TREND_WINDOW = 0.5
#: ... and a run still rings when that part's peak to peak over the last this [s] of the
#: contact window exceeds the metrics' OSCILLATION_FRACTION of the mean force (and 0.5 N).
_RINGING_END = 0.5
#: The envelope of the ringing: maxima of |oscillatory part| over pieces of this [s].
_ENVELOPE_PIECE = 0.2


def within(t: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    """Which samples of ``t`` [s] lie in ``window`` [s] (its ends included, to 1e-9 s)."""
    return (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)


def moving_average(values: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average over ``width`` samples, the ends padded with the end values
    (so that a run's last samples are not pulled toward zero)."""
    width = max(1, min(width, len(values)))
    if len(values) == 0:
        return values
    left = width // 2
    padded = np.pad(values, (left, width - 1 - left), mode="edge")
    return np.convolve(padded, np.ones(width) / width, mode="valid")


def ringing(
    t: np.ndarray, force: np.ndarray, window: tuple[float, float], dt: float
) -> tuple[float, float, float]:
    """The ringing of ``force`` [N] in ``window`` [s]: (peak to peak of its oscillatory part
    over the last :data:`_RINGING_END` s of the window [N], over the whole window [N], and
    the decay rate of its envelope [1/s], negative when it dies out).

    The oscillatory part is ``force`` minus its centred moving average over
    :data:`_RINGING_TREND_WINDOW`, both within the window; the envelope is the maxima of
    its magnitude over pieces of :data:`_ENVELOPE_PIECE`, fitted by a line in log scale
    (``nan`` with fewer than 3 pieces or no ringing at all)."""
    inside = within(t, window)
    if not inside.any():
        return math.nan, math.nan, math.nan
    inner = force[inside]  # the window alone: the phases before and after do not leak in
    part = inner - moving_average(inner, round(_RINGING_TREND_WINDOW / dt))
    times = t[inside]
    end = times >= times[-1] - _RINGING_END + 1e-9
    ptp_end, ptp_all = float(np.ptp(part[end])), float(np.ptp(part))
    piece = max(1, round(_ENVELOPE_PIECE / dt))
    count = len(part) // piece
    if count < 3:
        return ptp_end, ptp_all, math.nan
    envelope = np.abs(part[: count * piece]).reshape(count, piece).max(axis=1)
    if not np.all(envelope > 0.0):
        return ptp_end, ptp_all, math.nan
    centres = times[: count * piece].reshape(count, piece).mean(axis=1)
    return ptp_end, ptp_all, float(np.polyfit(centres, np.log(envelope), 1)[0])
