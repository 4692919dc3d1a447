r"""The ringing of a contact force: its oscillatory part, its peak to peak and the trend of its
envelope (the summary's ``contact_ringing_*``, ``contact_decay_rate_*`` and
``contact_ringing_trend``).

The oscillatory part is the force minus its centred moving average over
:data:`RINGING_TREND_WINDOW` (0.5 s: long against the arm's contact modes, short against a
wipe's slow changes), both within the contact window. Its envelope is read where that
average lies inside the window (from a quarter second after the window's start to a quarter
second before its end: the average's padding at the window's ends distorts the part there
by up to half the ringing's amplitude): the largest peak of the part's magnitude in each
piece of :data:`ENVELOPE_PIECE`, at the time it occurs, fitted by a line in log scale,

.. math::
    \ln \max_{\text{piece } i} |r(t)| \approx a + \sigma\, t_i ,

whose slope :math:`\sigma` [1/s] is the envelope's rate (negative when the ringing dies
out) and whose uncertainty :math:`u_\sigma` (the half-width of its 99 % confidence
interval, Student's t of the fit on the pieces that the lag-1 correlation of its residuals
leaves independent) says how well the pieces follow one exponential. A piece
of 0.2 s holds a peak of every ringing above 2.5 Hz, so a damped or growing sinusoid gives
its rate to 0.01/s. :func:`ringing_trend` reads the rate against its resolution
:math:`\max(` :data:`RATE_RESOLUTION_PER_S`, :math:`u_\sigma)`: ``decays`` below minus it,
``grows`` above it, else ``holds``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = [
    "CONFIDENCE",
    "ENVELOPE_PIECE",
    "RATE_RESOLUTION_PER_S",
    "RINGING_END",
    "RINGING_TREND_WINDOW",
    "TRENDS",
    "Ringing",
    "envelope_rate",
    "moving_average",
    "ringing",
    "ringing_trend",
    "within",
]

#: The contact force's oscillatory part is the force minus its moving average over this [s].
RINGING_TREND_WINDOW = 0.5
#: A run still rings when that part's peak to peak over the last this [s] of the contact
#: window exceeds the metrics' OSCILLATION_FRACTION of the mean force (and 0.5 N).
RINGING_END = 0.5
#: The envelope of the ringing: maxima of |oscillatory part| over pieces of this [s] (half
#: the period of 2.5 Hz: every piece holds a peak of a ringing above it).
ENVELOPE_PIECE = 0.2
#: The smallest envelope rate [1/s] read as a trend: slower, the ringing holds (its
#: amplitude changes by less than 5 % a second). The estimate's own error on ring-downs of
#: known rate without noise is under a fifth of it (see docs/arm.md, "The metrics").
RATE_RESOLUTION_PER_S = 0.05
#: ... and a rate within its uncertainty of 0 holds too: the half-width of its confidence
#: interval of this level (Student's t of the pieces' fit: an envelope that does not follow
#: one exponential, as a noise floor, beating modes or a limit cycle, is no trend).
CONFIDENCE = 0.99
#: The trends :func:`ringing_trend` gives.
TRENDS = ("decays", "holds", "grows")


class Ringing(NamedTuple):
    """The ringing of a contact force over a window (see the module's docstring).

    Attributes:
        end_ptp: Peak to peak of the oscillatory part over the window's last
            :data:`RINGING_END` [N].
        ptp: Its peak to peak over the whole window [N].
        rate: The envelope's rate [1/s], negative when it dies out (``nan``: fewer than 3
            pieces in the window's interior, or no ringing at all).
        rate_error: The rate's uncertainty [1/s]: the half-width of its :data:`CONFIDENCE`
            interval (``nan`` with the rate).
    """

    end_ptp: float
    ptp: float
    rate: float
    rate_error: float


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


def envelope_rate(times: np.ndarray, part: np.ndarray, dt: float) -> tuple[float, float]:
    """The rate [1/s] of the envelope of ``part`` sampled at ``times`` [s] every ``dt`` [s],
    and its uncertainty [1/s] (the half-width of its :data:`CONFIDENCE` interval): the
    largest peak of ``|part|`` in each of the consecutive pieces of :data:`ENVELOPE_PIECE`,
    at its time, fitted by a line in log scale (``nan, nan`` with fewer than 3 pieces or a
    piece without a peak)."""
    piece = max(1, round(ENVELOPE_PIECE / dt))
    count = len(part) // piece
    if count < 3:
        return math.nan, math.nan
    magnitude = np.abs(part)
    # the peaks of |part| (a piece's edge is no peak: a fast decay puts it above the next)
    peaks = np.zeros(len(part))
    top = (magnitude[1:-1] >= magnitude[:-2]) & (magnitude[1:-1] > magnitude[2:])
    peaks[1:-1] = np.where(top, magnitude[1:-1], 0.0)
    pieces = peaks[: count * piece].reshape(count, piece)
    at = pieces.argmax(axis=1)
    envelope = pieces[np.arange(count), at]
    if not np.all(envelope > 0.0):
        return math.nan, math.nan
    when = times[: count * piece].reshape(count, piece)[np.arange(count), at]
    spread = when - when.mean()
    scale = float(spread @ spread)
    if scale <= 0.0:
        return math.nan, math.nan
    from scipy.special import stdtrit  # Student's t quantile (imported when first needed)

    logs = np.log(envelope)
    rate = float(spread @ (logs - logs.mean()) / scale)
    residual = logs - logs.mean() - rate * spread
    squares = float(residual @ residual)
    error = math.sqrt(squares / (count - 2) / scale)
    # residuals that follow each other (an envelope wandering slower than the pieces, as a
    # noise floor's) hold fewer independent pieces: n (1 - r) / (1 + r), r their lag-1
    # correlation
    lag = float(residual[1:] @ residual[:-1]) / squares if squares > 0.0 else 0.0
    lag = min(max(lag, 0.0), 0.9)
    independent = max(3.0, count * (1.0 - lag) / (1.0 + lag))
    error *= math.sqrt((count - 2) / (independent - 2)) if independent > 2.0 else math.inf
    return rate, float(stdtrit(independent - 2, 0.5 + 0.5 * CONFIDENCE)) * error


def ringing(t: np.ndarray, force: np.ndarray, window: tuple[float, float], dt: float) -> Ringing:
    """The :class:`Ringing` of ``force`` [N] sampled at ``t`` [s] every ``dt`` [s] in
    ``window`` [s] (see the module's docstring)."""
    inside = within(t, window)
    if not inside.any():
        return Ringing(math.nan, math.nan, math.nan, math.nan)
    inner = force[inside]  # the window alone: the phases before and after do not leak in
    half = round(0.5 * RINGING_TREND_WINDOW / dt)  # an odd width: a linear trend is exact
    part = inner - moving_average(inner, 2 * half + 1)
    times = t[inside]
    if len(part) - 2 * half >= round(RINGING_END / dt):
        # where the centred average is the window's own (the padding distorts it at the ends)
        part, times = part[half : len(part) - half], times[half : len(times) - half]
    end = times >= times[-1] - RINGING_END + 1e-9
    rate, error = envelope_rate(times, part, dt)
    return Ringing(float(np.ptp(part[end])), float(np.ptp(part)), rate, error)


def ringing_trend(rate: float | None, error: float | None) -> str | None:
    """``"decays"``, ``"holds"`` or ``"grows"``: the envelope ``rate`` [1/s] against its
    resolution, the larger of :data:`RATE_RESOLUTION_PER_S` and its uncertainty ``error``
    [1/s]; ``None`` when there is no rate to read."""
    if rate is None or not math.isfinite(rate):
        return None
    resolution = max(RATE_RESOLUTION_PER_S, error if error is not None else 0.0)
    if not math.isfinite(resolution):
        return "holds"
    if rate < -resolution:
        return "decays"
    return "grows" if rate > resolution else "holds"
