"""The ringing's envelope rate (:mod:`unified_ic.scenarios.ringing`) on signals of known trend.

- *Ring-downs of known rate*: 500 sinusoids of random frequency (2.5 to 40 Hz), phase and
  envelope rate (-3 to +1/s over table_press's 1.5 s window, -0.8 to +0.8/s over the held
  protocol's 6 s one) on 10 N with a random drift (up to 3 N/s), with white noise at a signal
  to noise ratio (the ringing's smallest amplitude in the window over the noise's standard
  deviation) of infinity, 100, 30 and 10: the error of the rate (median, 99th percentile,
  largest), the median uncertainty, and how many trends are wrong for a rate beyond 0.1/s.
- *Stationary random ringing*: 300 windows each of white noise, and of noise through a
  lightly damped 5.6 Hz (damping ratio 0.05) or 25 Hz (0.02) mode, on 10 N: how many read a
  trend (``decays``, ``grows``) although the ringing neither decays nor grows.

Run:

    python benchmarks/measure_ringing.py
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from unified_ic.scenarios.ringing import RATE_RESOLUTION_PER_S, ringing, ringing_trend

DT = 1e-3
WINDOWS = {"plain, 1.5 s": ((5.0, 6.5), (-3.0, 1.0)), "held, 6 s": ((13.5, 19.5), (-0.8, 0.8))}


def ring_downs(random: np.random.Generator, count: int = 500) -> None:
    """The rate's error on ring-downs of known rate (see the module's docstring)."""
    for label, (window, rates) in WINDOWS.items():
        t = np.arange(0.0, window[1] + 1.0, DT)
        for snr in (np.inf, 100.0, 30.0, 10.0):
            errors, uncertainties, wrong = [], [], 0
            for _ in range(count):
                frequency, rate = random.uniform(2.5, 40.0), random.uniform(*rates)
                phase, drift = random.uniform(0.0, 2 * np.pi), random.uniform(-3.0, 3.0)
                since = t - window[0]
                ring = np.exp(rate * since) * np.sin(2 * np.pi * frequency * since + phase)
                smallest = np.exp(min(0.0, rate) * (window[1] - window[0]))
                noise = smallest / snr * random.standard_normal(len(t))
                measured = ringing(t, 10.0 + drift * since + ring + noise, window, DT)
                errors.append(abs(measured.rate - rate))
                uncertainties.append(measured.rate_error)
                expected = "decays" if rate < 0 else "grows"
                trend = ringing_trend(measured.rate, measured.rate_error)
                wrong += abs(rate) > 0.1 and trend != expected
            print(
                f"{label}, SNR {snr:g}: rate error median {np.median(errors):.2g}/s, 99th "
                f"percentile {np.percentile(errors, 99):.2g}/s, largest {max(errors):.2g}/s; "
                f"uncertainty median {np.median(uncertainties):.2g}/s; trend not the rate's "
                f"sign beyond 0.1/s: {wrong} of {count} (resolution {RATE_RESOLUTION_PER_S}/s)"
            )


def stationary(random: np.random.Generator, count: int = 300) -> None:
    """How often a stationary random ringing reads a trend (see the module's docstring)."""
    modes = {"white noise": None, "5.6 Hz mode": (5.6, 0.05), "25 Hz mode": (25.0, 0.02)}
    for label, (window, _) in WINDOWS.items():
        t = np.arange(0.0, window[1] + 0.5, DT)
        for name, mode in modes.items():
            trends = {"decays": 0, "holds": 0, "grows": 0, None: 0}
            for _ in range(count):
                noise = random.standard_normal(len(t) + 5000)
                if mode is not None:  # a second-order resonance, discretized
                    w = 2 * np.pi * mode[0]
                    b, a, *_ = signal.cont2discrete(([w * w], [1, 2 * mode[1] * w, w * w]), DT)
                    noise = signal.lfilter(np.ravel(b), a, noise)
                measured = ringing(t, 10.0 + 0.01 * noise[5000:], window, DT)
                trends[ringing_trend(measured.rate, measured.rate_error)] += 1
            read = trends["decays"] + trends["grows"]
            print(
                f"{label}, {name}: a trend in {read} of {count} windows ({trends['grows']} grows)"
            )


def main() -> None:
    random = np.random.default_rng(1)
    ring_downs(random)
    stationary(random)


if __name__ == "__main__":
    main()
