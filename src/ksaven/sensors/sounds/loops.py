"""Loops and levels: what every clip is, whichever source made it.

A clip is mono at :data:`SAMPLE_RATE` (a folder source may ask for another rate) and lasts whole seconds
that loop: the source makes it up to :data:`CROSSFADE_SECONDS` longer and :func:`_loop` crossfades that
tail (equal power) into its head. :func:`_level` then RMS-normalises it to :data:`TARGET_RMS`; the peaks
that would pass :data:`PEAK_LIMIT` are soft-limited, so samples stay in [-1, 1].
"""

from __future__ import annotations

import math

import numpy as np

SAMPLE_RATE = 16_000
TARGET_RMS = 0.05  # -26 dBFS: room for the crest of drips, clicks and pops (up to ~26 dB) without limiting
PEAK_LIMIT = 0.99  # peaks above this are soft-limited, so no sample leaves [-1, 1]
CROSSFADE_SECONDS = 0.25  # the tail crossfaded into the head to close the loop


def _rms(x: np.ndarray) -> float:
    """The root mean square of ``x`` (float64)."""
    return float(np.sqrt(np.mean(x * x)))


def _loop(x: np.ndarray, loop: int) -> np.ndarray:
    """float64 [loop]: the first ``loop`` samples of ``x`` with the rest of ``x`` (at most a crossfade)
    faded out over its head, equal power, so sample ``loop - 1`` runs smoothly on into sample 0."""
    fade = len(x) - loop
    if fade <= 0:
        return x[:loop].copy()
    out = x[:loop].copy()
    w = np.sin(0.5 * np.pi * (np.arange(fade) + 0.5) / fade)
    out[:fade] = x[:fade] * w + x[loop:] * np.sqrt(1.0 - w * w)
    return out


def _soft_limit(x: np.ndarray) -> np.ndarray:
    """``x`` unchanged up to half of :data:`PEAK_LIMIT`, bent above by a tanh that never reaches it."""
    knee = room = 0.5 * PEAK_LIMIT
    out = x.copy()
    over = np.flatnonzero(np.abs(x) > knee)
    out[over] = np.sign(x[over]) * (knee + room * np.tanh((np.abs(x[over]) - knee) / room))
    return out


def _level(x: np.ndarray) -> np.ndarray:
    """float32: ``x`` scaled to RMS :data:`TARGET_RMS`; if its peaks would pass :data:`PEAK_LIMIT` they are
    soft-limited, the gain found (secant steps on log gain vs log RMS) so the limited clip has the target."""
    gain = TARGET_RMS / _rms(x)
    if gain * float(np.abs(x).max()) <= PEAK_LIMIT:
        return (gain * x).astype(np.float32)
    log_target = math.log(TARGET_RMS)
    points: list[tuple[float, float]] = []  # (log gain, log RMS) pairs tried
    for _ in range(20):
        y = _soft_limit(gain * x)
        log_rms = 0.5 * math.log(float(np.mean(y * y)))
        if abs(log_rms - log_target) < 1e-5:
            break
        points.append((math.log(gain), log_rms))
        if len(points) == 1:
            gain *= TARGET_RMS / math.exp(log_rms)
        else:
            (g0, r0), (g1, r1) = points[-2:]
            slope = (r1 - r0) / (g1 - g0) if g1 != g0 else 1.0
            gain = math.exp(g1 + (log_target - r1) / max(slope, 0.05))
    return y.astype(np.float32)
