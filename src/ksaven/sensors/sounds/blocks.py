"""Building blocks of signatures: modes and resonances, envelopes, event timing, and the material.

A signature makes its events with these: an excitation burst (:class:`_Material`'s ``event`` or, for many
events at once, :func:`_cut` and :func:`_lay`) rung through damped modes (:func:`_modes`, :func:`_ring`) or
peak filters (:func:`_resonate`), placed at onsets drawn by :func:`_poisson_onsets` or :func:`_beat_onsets`.
So that a clip loops, rhythmic categories snap their beat to a divisor of the clip length (the rhythm runs
on across the seam), and events may start up to :data:`LEAD` before the synthesis does, so rings already
under way at the head carry on into it. :class:`_Material` is where a family's traits meet a category's
nominal frequencies and decay times.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import signal

from ksaven.sensors.sounds.excitations import Excitation, _unit_rms
from ksaven.sensors.sounds.loops import SAMPLE_RATE

LEAD = SAMPLE_RATE  # samples: events may start this long before the synthesis does, so rings run on into it


def _seconds(s: float) -> int:
    return max(1, int(round(s * SAMPLE_RATE)))


def _modes(freqs, decays, gains=None, glide: float = 0.0) -> np.ndarray:
    """float64 [4 * max(decays) s]: the impulse response, of unit energy, of damped modes at ``freqs`` Hz
    (relative amplitudes ``gains``) decaying by 1/e in ``decays`` s, each rising in pitch by ``glide`` of
    its frequency per decay time (falling if < 0). A burst rung through it keeps its energy."""
    freqs, decays = np.atleast_1d(freqs)[:, None], np.atleast_1d(decays)[:, None]
    gains = np.ones(len(freqs)) if gains is None else np.asarray(gains)
    t = np.arange(_seconds(4 * float(decays.max()))) / SAMPLE_RATE
    phase = 2 * np.pi * freqs * (t + 0.5 * glide * t * t / decays)
    return _unit_rms((gains[:, None] * np.exp(-t / decays) * np.sin(phase)).sum(axis=0)) / math.sqrt(len(t))


def _ring(burst: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """A burst ringing through modes (a :func:`_modes` kernel): float64 [len(burst) + len(kernel) - 1]."""
    return np.convolve(burst, kernel) if len(burst) < 256 else signal.oaconvolve(burst, kernel)


def _peak(freq: float, q: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of a unit-peak-gain resonance at ``freq`` Hz with quality factor ``q``: scipy's ``iirpeak``
    in closed form (it is called per event), its bandwidth kept under 0.95 Nyquist so it stays stable."""
    w0 = 2 * math.pi * min(freq, 0.45 * SAMPLE_RATE) / SAMPLE_RATE
    beta = math.tan(0.5 * min(w0 / q, 0.95 * math.pi))
    gain = 1.0 / (1.0 + beta)
    return np.array([1.0 - gain, 0.0, gain - 1.0]), np.array([1.0, -2.0 * gain * math.cos(w0), 2.0 * gain - 1.0])


def _resonate(x: np.ndarray, freqs, qs, gains=None, dry: float = 0.0) -> np.ndarray:
    """``x`` through parallel peak filters at ``freqs`` Hz with quality factors ``qs``, plus ``dry`` of it.

    Each filter is scaled to pass white noise at unit power (its noise bandwidth is about pi f / 2Q), so
    ``gains`` and ``dry`` are amplitude ratios whatever the bandwidth: a narrow peak stands far above the
    floor, and a resonance keeps its level when a material moves it."""
    gains = np.ones(len(freqs)) if gains is None else gains
    out = dry * x
    for f, q, g in zip(freqs, qs, gains, strict=True):
        f = min(float(f), 0.45 * SAMPLE_RATE)
        out = out + g * math.sqrt(SAMPLE_RATE * q / (math.pi * f)) * signal.lfilter(*_peak(f, q), x)
    return out


def _envelope(m: int, shape: str = "decay", attack: float = 0.0) -> np.ndarray:
    """float64 [m]. ``decay``: a sine-squared attack over ``attack`` s (none by default, so an impulse at
    the onset stays whole), then an exponential fall to -40 dB at the end. ``swell``: a sine-squared rise
    and fall (a Hann window)."""
    if shape == "swell":
        return np.sin(np.pi * (np.arange(m) + 0.5) / m) ** 2
    env = np.exp(-4.6 * np.arange(m) / m)
    a = min(m, int(round(attack * SAMPLE_RATE)))
    if a:
        env[:a] *= np.sin(0.5 * np.pi * (np.arange(a) + 0.5) / a) ** 2
    return env


def _place(out: np.ndarray, start: int, sound: np.ndarray) -> None:
    """Add ``sound`` into ``out`` from sample ``start`` on, dropping what falls outside."""
    if start >= len(out) or start + len(sound) <= 0:
        return
    lo = max(0, -start)
    hi = min(len(sound), len(out) - start)
    out[start + lo : start + hi] += sound[lo:hi]


def _cut(mat: _Material, rng: np.random.Generator, lengths, pitch=150.0, gains=None, shape: str = "swell"):
    """Events cut from one excitation stream as long as all of them together (one excitation call, not
    one per event), each under its own :func:`_envelope` times ``gains``. ``pitch``: Hz, a scalar or
    [sum(lengths)]. Returns (float64 [sum(lengths)] the events end to end, int64 [k + 1] their edges);
    filter the stream as a whole (an event's ring is a few ms at most) and :func:`_lay` the events out."""
    lengths = np.asarray(lengths, dtype=np.int64)
    edges = np.concatenate([[0], np.cumsum(lengths)])
    if not len(lengths):
        return np.zeros(0), edges
    gains = np.ones(len(lengths)) if gains is None else gains
    envelope = np.concatenate([g * _envelope(int(m), shape) for m, g in zip(lengths, gains, strict=True)])
    return mat.burst(rng, int(edges[-1]), pitch) * envelope, edges


def _lay(n: int, starts, stream: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """float64 [n]: event ``k`` of a :func:`_cut` stream added from sample ``starts[k]`` on."""
    out = np.zeros(n)
    for k, start in enumerate(starts):
        _place(out, int(start), stream[edges[k] : edges[k + 1]])
    return out


def _lengths(rng: np.random.Generator, count: int, low: float, high: float) -> np.ndarray:
    """int64 [count]: event lengths in samples, uniform in [low, high) seconds."""
    return (rng.uniform(low, high, count) * SAMPLE_RATE).astype(np.int64) + 1


def _poisson_onsets(rng: np.random.Generator, n: int, rate_hz: float, min_gap: float = 0.0) -> np.ndarray:
    """int64 [k]: onset samples of a Poisson process of ``rate_hz`` over [-LEAD, n), at least ``min_gap`` s
    apart (events already under way when the synthesis starts ring on into it)."""
    gaps = min_gap + rng.exponential(1.0 / rate_hz - min_gap, int((n + LEAD) / SAMPLE_RATE * rate_hz * 3) + 4)
    times = (np.cumsum(gaps) - gaps[0] * rng.random()) * SAMPLE_RATE - LEAD
    return times[times < n].astype(np.int64)


def _beat_onsets(
    rng: np.random.Generator, n: int, loop: int, period: float, jitter: float
) -> tuple[np.ndarray, np.ndarray]:
    """A beat that repeats every ``loop`` samples: the period (near ``period`` s) snapped so a whole number
    of beats fills the loop, each beat jittered by ``jitter`` of a period, and the same jitter in every
    loop. Returns (int64 onsets [k], int64 beat number within the loop [k]) over [-LEAD, n)."""
    beats = max(1, round(loop / (period * SAMPLE_RATE)))
    step = loop / beats
    offsets = rng.uniform(-jitter, jitter, beats) * step + rng.uniform(0, step)
    k = np.arange(-int(np.ceil(LEAD / step)) - 1, int(np.ceil(n / step)) + 1)
    onsets = np.floor(k * step + offsets[k % beats]).astype(np.int64)
    keep = (onsets >= -LEAD) & (onsets < n)
    return onsets[keep], (k % beats)[keep]


@dataclasses.dataclass(frozen=True)
class _Material:
    """The family traits as a category's signature meets them: the excitation that drives its events, and
    how far its nominal frequencies (resonances and pitches) and decay times move. Under the category's
    own family both scales are exactly 1; under another family's traits (``shuffled``) its resonances
    move by the ratio of the two families' ``hz`` and its rings by the ratio of their ``ring``.

    Args:
        excite: the family's excitation, ``(rng, n, pitch) -> float64 [n]``.
        hz: multiplies every nominal frequency (resonances kept in 40-7200 Hz).
        ring: multiplies every mode's decay time.
    """

    excite: Excitation
    hz: float = 1.0
    ring: float = 1.0

    def f(self, freqs) -> np.ndarray:
        """Nominal frequencies (Hz) as this material sounds them."""
        return np.clip(np.asarray(freqs, dtype=np.float64) * self.hz, 40.0, 7200.0)

    def burst(self, rng: np.random.Generator, m: int, pitch) -> np.ndarray:
        """float64 [m] of the excitation at the (nominal) ``pitch``."""
        return self.excite(rng, m, np.clip(np.asarray(pitch, dtype=np.float64) * self.hz, 5.0, 4000.0))

    def event(self, rng: np.random.Generator, seconds: float, pitch, shape: str = "decay", attack: float = 0.0):
        """One event: ``seconds`` of the excitation under an :func:`_envelope`."""
        m = _seconds(seconds)
        return self.burst(rng, m, pitch) * _envelope(m, shape, attack)

    def modes(self, freqs, decays, gains=None, glide: float = 0.0) -> np.ndarray:
        """A :func:`_modes` kernel at these nominal frequencies and decay times."""
        return _modes(self.f(freqs), np.asarray(decays, dtype=np.float64) * self.ring, gains, glide)

    def resonate(self, x: np.ndarray, freqs, qs, gains=None, dry: float = 0.0) -> np.ndarray:
        """:func:`_resonate` at these nominal frequencies."""
        return _resonate(x, self.f(freqs), qs, gains, dry)
