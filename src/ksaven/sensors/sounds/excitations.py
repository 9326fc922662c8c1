"""Excitations: the seven kinds of raw sound that drive a family's events, and the noise they are made of.

An excitation is ``(rng, n, pitch) -> float64 [n]`` of unit RMS. ``pitch`` (Hz, a scalar or [n]) is the
category's; only the pitched kinds (``stick_slip``, ``voiced``) use it. Every kind starts with an onset at
sample 0, so a short event is a single burst, click or pulse. A family names its kind
(``FamilyTraits.excitation``, a key of :data:`_EXCITATIONS`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy import signal

from ksaven.sensors.sounds.loops import SAMPLE_RATE, _rms

Excitation = Callable[[np.random.Generator, int, "float | np.ndarray"], np.ndarray]


def _unit_rms(x: np.ndarray) -> np.ndarray:
    rms = _rms(x)
    return x / rms if rms > 0 else x


def _white(rng: np.random.Generator, n: int) -> np.ndarray:
    """float64 [n]: zero-mean, unit-variance white noise (uniform: a third of the cost of Gaussian; any
    filter downstream makes it Gaussian enough)."""
    return (rng.random(n) - 0.5) * math.sqrt(12.0)


def _slow_noise(rng: np.random.Generator, n: int, rate_hz: float, shape=None) -> np.ndarray:
    """float64 [n]: unit-variance random values ``rate_hz`` times a second (passed through ``shape`` if
    given, a function of an array), linearly interpolated."""
    knots = int(n / SAMPLE_RATE * rate_hz) + 2
    values = rng.standard_normal(knots)
    values = values if shape is None else shape(values)
    return np.interp(np.arange(n, dtype=np.float64), np.linspace(0, n, knots), values)


def _sparse(rng: np.random.Generator, n: int, rate_hz: float) -> tuple[np.ndarray, int]:
    """(int64 positions [k], k) of a Poisson process of ``rate_hz`` over n samples."""
    count = int(rng.poisson(n / SAMPLE_RATE * rate_hz))
    return rng.integers(0, n, count), count


def _pulse_times(rng: np.random.Generator, n: int, rate_hz, wobble: float, vibrato: float = 0.0) -> np.ndarray:
    """int64 [k]: the samples of pulses at ``rate_hz`` (a scalar or [n]), the first at 0, the rate wandering
    by ``wobble`` (log scale, 40 Hz random) and swinging by ``vibrato`` (a fraction, at 5 Hz).

    The rate is taken every 5 ms (it is smooth on that scale) and the pulses are where its running phase
    crosses a whole cycle, interpolated between those knots: no per-sample work."""
    knots = np.arange(0, n + 80, 80, dtype=np.float64)
    count = int(n / SAMPLE_RATE * 40.0) + 2
    log_swing = wobble * np.interp(knots, np.linspace(0, n, count), rng.standard_normal(count))
    if vibrato:
        log_swing += np.log1p(vibrato * np.sin(2 * np.pi * 5.0 * knots / SAMPLE_RATE + rng.uniform(0, 2 * np.pi)))
    rate = np.asarray(rate_hz, dtype=np.float64)
    if rate.ndim:
        rate = rate[np.minimum(knots.astype(np.int64), n - 1)]
    cycles = np.concatenate([[0.0], np.cumsum(rate * np.exp(log_swing))[:-1] * (80.0 / SAMPLE_RATE)])
    crossings = np.interp(np.arange(1.0, np.floor(cycles[-1]) + 1.0), cycles, knots).astype(np.int64)
    return np.concatenate([[0], crossings[crossings < n]])


def _bubbly(rng: np.random.Generator, n: int, pitch) -> np.ndarray:
    """Water: white noise, a splash at 0, and bubbles (decaying sines rising ~20% in 8 ms) at 50 a second."""
    out = 0.4 * _white(rng, n)
    out[: min(n, 16)] += 1.5 * rng.standard_normal(min(n, 16))
    where, count = _sparse(rng, n, 50.0)
    if count:
        k = np.arange(128) / SAMPLE_RATE
        f0 = np.exp(rng.uniform(np.log(600.0), np.log(3500.0), count))[:, None]
        tau = rng.uniform(0.0015, 0.004, count)[:, None]
        chirp = np.sin(2 * np.pi * f0 * (k + 12.0 * k * k))  # a bubble's pitch rises as it shrinks
        grains = rng.uniform(0.3, 1.5, count)[:, None] * np.exp(-k / tau) * chirp
        index = where[:, None] + np.arange(len(k))
        out += np.bincount(index.ravel(), weights=grains.ravel(), minlength=n + len(k))[:n]
    return _unit_rms(out)


def _stick_slip(rng: np.random.Generator, n: int, pitch) -> np.ndarray:
    """Wood: friction pulses at ``pitch`` with uneven spacing and strength (a creak), a little noise."""
    out = 0.03 * _white(rng, n)
    pulses = _pulse_times(rng, n, pitch, wobble=0.15)
    out[pulses] += rng.lognormal(0.0, 0.4, len(pulses))
    return _unit_rms(out)


def _fibre(rng: np.random.Generator, n: int, pitch) -> np.ndarray:
    """Fabric: noise gated by dense random micro-grains (~1 ms), softened by a gentle low-pass."""
    u = rng.random(n)
    u *= u
    grains = signal.lfilter([0.2], [1.0, -0.94], u * u * u)  # u**6: mostly small, now and then a grain
    noise = _white(rng, n + 1)
    return _unit_rms((noise[1:] + noise[:-1]) * (0.1 + grains))  # a two-point average softens the top


def _clicks(rng: np.random.Generator, n: int, pitch) -> np.ndarray:
    """Hard: a sharp click at 0 and sparse followers (30 a second) of random strength."""
    out = 0.005 * _white(rng, n)
    where, count = _sparse(rng, n, 30.0)
    out[where] += rng.uniform(0.2, 0.8, count)
    out[0] += 1.0
    return _unit_rms(out)


def _padded(rng: np.random.Generator, n: int, pitch) -> np.ndarray:
    """Upholstery: dull, mostly low noise (brown below ~150 Hz, a little mid) with a soft 10 ms attack."""
    white = _white(rng, n)
    out = signal.lfilter([0.1], [1.0, -0.94], white) + 0.15 * signal.lfilter([0.5], [1.0, -0.7], white)
    attack = min(n, SAMPLE_RATE // 100)
    out[:attack] *= np.linspace(0.3, 1.0, attack)
    return _unit_rms(out)


def _crackle(rng: np.random.Generator, n: int, pitch) -> np.ndarray:
    """Dry: dense micro-impulses (600 a second) with heavy-tailed (Pareto) strengths, one at 0."""
    out = 0.02 * _white(rng, n)
    where, count = _sparse(rng, n, 600.0)
    out[where] += np.minimum(rng.pareto(1.6, count), 8.0)
    out[0] += 4.0
    return _unit_rms(out)


def _voiced(rng: np.random.Generator, n: int, pitch) -> np.ndarray:
    """Voice: glottal pulses at ``pitch`` with 2% vibrato at 5 Hz, rolled off 6 dB/octave, plus breath noise."""
    pulses = np.zeros(n)
    pulses[_pulse_times(rng, n, pitch, wobble=0.01, vibrato=0.02)] = 1.0
    glottal = signal.lfilter([1.0], [1.0, -0.95], pulses)
    return _unit_rms(_unit_rms(glottal - glottal.mean()) + 0.12 * _white(rng, n))


_EXCITATIONS: dict[str, Excitation] = {
    "bubbly": _bubbly,
    "stick_slip": _stick_slip,
    "fibre": _fibre,
    "clicks": _clicks,
    "padded": _padded,
    "crackle": _crackle,
    "voiced": _voiced,
}
