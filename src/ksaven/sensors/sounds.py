"""The sounds the goal objects make: a procedural library of 21 categories x 24 looping clips at 16 kHz,
and a loader for a folder of the user's own WAV clips. Both are :class:`SoundSource` s.

Every clip is synthesised (numpy and scipy.signal only, nothing downloaded) from two parts:

* its **family** (the categories of one material or use) supplies the *traits* (:class:`FamilyTraits`):
  the excitation kind that drives every event; the spectral envelope (a band-pass and the material's
  broad body resonances, over the whole clip); the register and ringing of the material (how high its
  resonances sit, how long its modes ring); and the texture statistics (a random amplitude flutter, and
  the continuous floor of the excitation heard between events);
* its **category** supplies the *signature*: the event pattern and rhythm (when events happen, how long,
  how loud), the resonances the events ring through, and the pitch a pitched excitation plays at.

Families (default traits) and their categories' signatures:

* ``water`` -- bubbly excitation (noise plus rising-pitch bubble chirps), band 200 Hz up, a bright body
  peak at 2.2 kHz, a trickle floor (-12 dB), liquid flutter at 12 Hz.
  sink: discrete drips on a steady beat, each a short burst ringing through an upward-gliding 1-1.6 kHz
  mode. shower: continuous broadband hiss with a slow swell and a 3-7 kHz spray emphasis. toilet: once
  per clip a loud broadband rush, then a gurgle (12-18 Hz bumps through a ~400 Hz resonance), then a
  quiet refill hiss. bathtub: a steady low burble (150-450 Hz resonances, 8-14 Hz bumps).
* ``wood`` -- stick-slip friction pulses (a creak is a pulse train), 120-2500 Hz, warm body peaks at 260
  and 750 Hz, almost silent between events. chair: high gliding squeaks (500-800 Hz pulse rate, 1.3 and
  2.6 kHz modes). stool: brief low creaks (70-130 Hz pulses, 60-140 ms). table: knock-knock groups on
  low modes from 150-220 Hz. cabinet: a door creak gliding up (opening) or down (closing) in pitch, then
  a bright latch click (~3 kHz). chest_of_drawers: a rough drawer slide, then a low thump.
* ``fabric`` -- fibre noise (noise gated by dense micro-grains), 500-6500 Hz, damped, a faint rustle
  floor, grainy flutter at 35 Hz. cushion: soft puffs (~500 Hz) about once a second. bed: long
  overlapping sheet swells around 2 kHz. towel: brisk back-and-forth strokes at 3-5 Hz around 3.5 kHz.
  clothes: short swishes around 1.3 kHz and now and then a zip (a fast grain train).
* ``hard`` -- sharp clicks with sparse followers, 500 Hz up, a body peak at 4.2 kHz, long ringing, a few
  stray ticks between events. counter: clusters of ceramic clinks (inharmonic 2-3.2 kHz modes).
  picture: a frame rattling on the wall (bursts of taps at 14-22 Hz, dull 700-1000 Hz modes).
  gym_equipment: a steady metal clank (free-bar modes from 220-320 Hz) with a softer lift clack between.
* ``upholstery`` -- padded low noise, 40-1200 Hz, a body peak at 120 Hz, damped, a faint floor, slow
  flutter at 3 Hz.
  sofa: padded shifts, each with a coil-spring boing (150-230 Hz, gliding down). seating: a soft thud
  (70-100 Hz), then a shuffle of two or three swishes (~800 Hz).
* ``crackle`` -- dry organic matter: heavy-tailed micro-impulses, 60 Hz up, a crackling floor (-12 dB).
  fireplace: a low rumble, a faint hiss and random isolated pops. plant: gusts of leaf rustle around 2.5
  and 4-5.5 kHz.
* ``electronic`` -- a voice through a small speaker: glottal pulses with vibrato and breath, 250-3500 Hz,
  speaker body peaks at 600 Hz and 1.6 kHz, a faint mains-hum floor. tv_monitor: speech-like talk --
  phrases of 4-5 syllables a second, each a vowel (F1-F3 from a vowel table through three formant
  resonances) on a falling intonation contour, with pauses between phrases.

Each of a category's 24 clips draws its own parameters (resonance frequencies, rates, durations, pitch)
and event times, so no two are alike.

``families="shuffled"`` is the control experiment: the seven families' traits are reassigned across the
21 categories by a permutation of the family labels drawn from ``SeedSequence([seed, 0x5F])`` (the family
sizes stay, and no category keeps its own family; :func:`family_assignment` gives the mapping).
What moves: the whole family part -- excitation, band and body, flutter, floor, and the register and
ringing, so a category's resonances and pitch are transposed by the ratio of the two families' registers
(``hz``) and its rings stretched by the ratio of their ``ring``. What stays: each
category's signature -- its event pattern and rhythm, the relative layout of its resonances, and its
random draws (the same seed gives the same event times). So the categories that now share traits sound
alike, whatever their material, and each category is still recognisable by its signature. (Some
likeness by material stays in the event patterns themselves -- wooden things make short sparse events,
water mostly runs on -- as those belong to the signature.)

Clips last 4, 5 or 6 whole seconds (drawn per clip) and loop: a clip is synthesised 0.25 s longer and its
tail crossfaded (equal power) into its head; rhythmic categories snap their beat to a divisor of the
clip length so the rhythm runs on across the seam, and events may start before the synthesis does, so
rings already under way at the head carry on into it. Every clip is RMS-normalised to :data:`TARGET_RMS`;
the peaks that would pass :data:`PEAK_LIMIT` are soft-limited, so samples stay in [-1, 1]. The same
``(families, seed, category, index)`` gives the same samples bit for bit: a clip draws only from
``np.random.SeedSequence([seed, category index, clip index])``.

:func:`load_clip_folder` reads a user's clips instead: ``root/<category>/*.wav`` for every category of
``ontology.OBJECTS``, clip index = sorted file order. A file is read on its first use (or all at load with
``eager=True``) with ``scipy.io.wavfile``, mixed to mono, resampled with torchaudio when its rate differs,
trimmed to whole seconds with the same loop crossfade, and RMS-normalised like the synthetic clips.

What is left out: no recorded sound anywhere. These are sketches of each object's signature, enough to
make sound -> object -> region reasoning learnable and testable, and not a substitute for SoundSpaces'
freesound clips (load those with :func:`load_clip_folder`). No room acoustics (the audio sensor convolves
the dry clip with a room impulse response), no loudness differences between categories (every clip has
the same RMS), mono only.

Examples:
    >>> from ksaven.sensors.sounds import FAMILIES, SoundLibrary
    >>> FAMILIES["water"]
    ('sink', 'toilet', 'shower', 'bathtub')
    >>> library = SoundLibrary()
    >>> library.clip("sink", 0).shape, library.clip_seconds("sink", 0)
    ((64000,), 4)
    >>> library.second("sink", 0, 61).shape   # second 61 of a 4 s loop is its second 1
    (16000,)
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from scipy import signal
from scipy.io import wavfile

from ksaven import ontology

SAMPLE_RATE = 16_000
TARGET_RMS = 0.05  # -26 dBFS: room for the crest of drips, clicks and pops (up to ~26 dB) without limiting
PEAK_LIMIT = 0.99  # peaks above this are soft-limited, so no sample leaves [-1, 1]
CLIP_SECONDS = (4, 5, 6)  # a clip's length is one of these, drawn per clip
CROSSFADE_SECONDS = 0.25  # the tail crossfaded into the head to close the loop
PREROLL_SECONDS = 0.1  # synthesised and dropped, so filters have settled when the clip starts
LEAD = SAMPLE_RATE  # samples: events may start this long before the synthesis does, so rings run on into it
CACHE_CLIPS = 384  # clips kept per library: every train and val clip (at most 384 x 6 s x 64 kB/s = 147 MB)
FAMILY_MODES = ("default", "shuffled")
BAND_ORDER = 2  # of the family band-pass: 12 dB per octave outside the band
_SHUFFLE_STREAM = 0x5F  # a SeedSequence word that keeps the shuffle's draws apart from any clip's

#: Which categories share acoustic traits (family -> categories, in ``ontology.OBJECTS`` order), by material
#: or use. Every category of ``ontology.OBJECTS`` is in exactly one family.
FAMILIES: dict[str, tuple[str, ...]] = {
    "water": ("sink", "toilet", "shower", "bathtub"),
    "wood": ("chair", "table", "cabinet", "chest_of_drawers", "stool"),
    "fabric": ("cushion", "bed", "towel", "clothes"),
    "hard": ("picture", "counter", "gym_equipment"),
    "upholstery": ("sofa", "seating"),
    "crackle": ("plant", "fireplace"),
    "electronic": ("tv_monitor",),
}
#: The family of each category, in ``ontology.OBJECTS`` order.
DEFAULT_FAMILY: dict[str, str] = {c: f for c in ontology.OBJECTS for f, members in FAMILIES.items() if c in members}


@dataclasses.dataclass(frozen=True)
class FamilyTraits:
    """What the categories of one family share.

    Args:
        excitation: the excitation kind, a key of ``_EXCITATIONS``: what drives every event.
        band_hz: ``(low, high)`` edges of the band-pass (second order each side) over the whole clip.
        flutter_hz: rate of the random amplitude flutter (texture): the gain wanders in
            ``1 +- flutter_depth`` (a tanh of smooth noise of this rate).
        flutter_depth: its depth in [0, 1); 0 for none.
        body: the material's own broad resonances over the whole clip, ``(Hz, Q, gain)`` each: a peak
            filter added to the band-passed sound, ``1 + gain`` times louder at its frequency.
        hz: the material's register (stiffness): a category's resonances and pitches, nominal under its
            own family, are multiplied by ``hz / own family's hz`` under another's.
        ring: the material's ringing (inverse damping): mode decay times are multiplied likewise.
        bed: the level (relative to the events' RMS) of a continuous floor of the excitation under the
            events, at ``bed_pitch`` Hz for the pitched kinds: what the gaps between events sound like.
        bed_pitch: see ``bed``.

    Examples:
        >>> FAMILY_TRAITS["wood"].excitation, FAMILY_TRAITS["wood"].band_hz
        ('stick_slip', (120.0, 2500.0))
    """

    excitation: str
    band_hz: tuple[float, float]
    flutter_hz: float = 0.0
    flutter_depth: float = 0.0
    body: tuple[tuple[float, float, float], ...] = ()
    hz: float = 1000.0
    ring: float = 1.0
    bed: float = 0.0
    bed_pitch: float = 100.0


FAMILY_TRAITS: dict[str, FamilyTraits] = {
    "water": FamilyTraits(
        "bubbly",
        band_hz=(200.0, 8000.0),
        body=((2200.0, 1.0, 2.0),),
        hz=1300.0,
        ring=1.0,
        flutter_hz=12.0,
        flutter_depth=0.35,
        bed=0.25,
    ),
    "wood": FamilyTraits(
        "stick_slip",
        band_hz=(120.0, 2500.0),
        body=((260.0, 2.0, 2.0), (750.0, 2.0, 1.5)),
        hz=600.0,
        ring=1.0,
        bed=0.02,
        bed_pitch=30.0,
    ),
    "fabric": FamilyTraits(
        "fibre",
        band_hz=(500.0, 6500.0),
        hz=1600.0,
        ring=0.5,
        flutter_hz=35.0,
        flutter_depth=0.5,
        bed=0.08,
    ),
    "hard": FamilyTraits(
        "clicks",
        band_hz=(500.0, 8000.0),
        body=((4200.0, 2.0, 2.0),),
        hz=2000.0,
        ring=2.0,
        bed=0.02,
    ),
    "upholstery": FamilyTraits(
        "padded",
        band_hz=(40.0, 1200.0),
        body=((120.0, 1.5, 2.0),),
        hz=400.0,
        ring=0.5,
        flutter_hz=3.0,
        flutter_depth=0.2,
        bed=0.05,
    ),
    "crackle": FamilyTraits("crackle", band_hz=(60.0, 8000.0), hz=1000.0, ring=0.7, bed=0.25),
    "electronic": FamilyTraits(
        "voiced",
        band_hz=(250.0, 3500.0),
        body=((600.0, 1.5, 1.0), (1600.0, 1.5, 1.0)),
        hz=800.0,
        ring=1.0,
        bed=0.05,
        bed_pitch=50.0,
    ),
}

# --------------------------------------------------------------------------------------------------
# Excitations: (rng, n, pitch) -> float64 [n] of unit RMS. ``pitch`` (Hz, a scalar or [n]) is the
# category's; only the pitched kinds (stick_slip, voiced) use it. Every kind starts with an onset at
# sample 0, so a short event is a single burst, click or pulse.
# --------------------------------------------------------------------------------------------------

Excitation = Callable[[np.random.Generator, int, "float | np.ndarray"], np.ndarray]


def _unit_rms(x: np.ndarray) -> np.ndarray:
    rms = float(np.sqrt(np.mean(x * x)))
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

# --------------------------------------------------------------------------------------------------
# Building blocks of signatures
# --------------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------------
# Signatures: (rng, n, loop, material) -> float64 [n]; ``loop`` is the clip length in samples. Frequencies
# and decay times are nominal (the category's own family's); the material moves them under another's.
# --------------------------------------------------------------------------------------------------


def _sink(rng, n, loop, mat):
    out = np.zeros(n)
    f0, decay = rng.uniform(1000.0, 1600.0), rng.uniform(0.018, 0.03)
    onsets, beat = _beat_onsets(rng, n, loop, period=rng.uniform(0.35, 0.6), jitter=0.1)
    per_beat = rng.uniform(0.9, 1.1, beat.max() + 1), rng.uniform(0.5, 1.0, beat.max() + 1)
    kernels = [mat.modes([f0 * f, 0.5 * f0], [decay, 0.01], [1.0, 0.3], glide=0.25) for f in per_beat[0]]
    for start, b in zip(onsets, beat, strict=True):
        _place(out, start, per_beat[1][b] * _ring(mat.event(rng, 0.003, 300.0), kernels[b]))
    return out


def _shower(rng, n, loop, mat):
    x = mat.burst(rng, n, rng.uniform(150.0, 250.0))
    spray = mat.resonate(x, [rng.uniform(3000.0, 4500.0), rng.uniform(5500.0, 7000.0)], [0.9, 1.2], dry=0.6)
    t = np.arange(n) / SAMPLE_RATE
    swell = 0.65 + 0.35 * np.sin(2 * np.pi * t / rng.uniform(2.0, 4.0) + rng.uniform(0, 2 * np.pi))
    return spray * swell * (1.0 + 0.15 * _slow_noise(rng, n, 6.0))


def _toilet(rng, n, loop, mat):
    out = np.zeros(n)
    start = _seconds(rng.uniform(0.1, 0.6))
    rush, gurgle = rng.uniform(1.2, 2.0), rng.uniform(1.0, 1.6)
    whoosh = mat.event(rng, rush, 200.0, attack=0.15)
    _place(out, start, 1.5 * mat.resonate(whoosh, [rng.uniform(800.0, 1100.0), 2500.0], [0.7, 0.9], dry=0.5))
    m = _seconds(gurgle)
    bumps = np.clip(_slow_noise(rng, m, rng.uniform(12.0, 18.0)), 0.0, 2.0) ** 2
    g = mat.resonate(mat.burst(rng, m, 120.0) * bumps, [rng.uniform(350.0, 480.0), 900.0], [4.0, 3.0], [1.0, 0.4])
    _place(out, start + _seconds(rush * 0.85), 1.5 * g * np.linspace(1.0, 0.3, m))
    refill = mat.resonate(mat.burst(rng, n, 200.0), [rng.uniform(2500.0, 3500.0)], [2.0])
    return out + 0.12 * refill


def _bathtub(rng, n, loop, mat):
    x = mat.burst(rng, n, 100.0)
    bumps = 0.3 + np.clip(_slow_noise(rng, n, rng.uniform(8.0, 14.0)), 0.0, 1.5) ** 2
    low = [rng.uniform(150.0, 220.0), rng.uniform(280.0, 450.0)]
    return mat.resonate(x * bumps, low, [3.0, 4.0], [1.0, 0.8]) + 0.08 * x


def _chair(rng, n, loop, mat):
    modes = [rng.uniform(1150.0, 1450.0), rng.uniform(2400.0, 2800.0)]
    starts = _poisson_onsets(rng, n, rng.uniform(1.2, 2.0), min_gap=0.3)
    lengths = _lengths(rng, len(starts), 0.15, 0.35)
    glides = [rng.uniform(500.0, 800.0) * np.exp(np.linspace(0, rng.uniform(-0.3, 0.3), m)) for m in lengths]
    squeaks, edges = _cut(mat, rng, lengths, np.concatenate(glides or [np.zeros(0)]))
    return _lay(n, starts, mat.resonate(squeaks, modes, [8.0, 8.0], [1.0, 0.6], dry=0.1), edges)


def _stool(rng, n, loop, mat):
    modes = [rng.uniform(400.0, 500.0), rng.uniform(900.0, 1100.0)]
    starts = _poisson_onsets(rng, n, rng.uniform(1.5, 2.5), min_gap=0.2)
    lengths = _lengths(rng, len(starts), 0.06, 0.14)
    creaks, edges = _cut(mat, rng, lengths, np.repeat(rng.uniform(70.0, 130.0, len(starts)), lengths))
    return _lay(n, starts, mat.resonate(creaks, modes, [5.0, 5.0], [1.0, 0.7], dry=0.05), edges)


def _table(rng, n, loop, mat):
    out = np.zeros(n)
    f0 = rng.uniform(150.0, 220.0)
    kernel = mat.modes([f0, 2.4 * f0, 4.1 * f0], [0.07, 0.04, 0.02], [1.0, 0.5, 0.25])
    onsets, _ = _beat_onsets(rng, n, loop, period=rng.uniform(1.0, 1.6), jitter=0.1)
    for group in onsets:
        gap = _seconds(rng.uniform(0.15, 0.25))
        for k in range(rng.integers(2, 4)):
            knock = _ring(mat.event(rng, 0.003, 400.0), kernel)
            _place(out, group + k * gap, rng.uniform(0.7, 1.0) * knock)
    return out


def _cabinet(rng, n, loop, mat):
    modes = [rng.uniform(600.0, 700.0), rng.uniform(1400.0, 1700.0)]
    latch = mat.modes([rng.uniform(2800.0, 3500.0), 5200.0], [0.008, 0.004], [1.0, 0.5])
    starts, beat = _beat_onsets(rng, n, loop, period=rng.uniform(1.0, 1.4), jitter=0.05)
    lengths = _lengths(rng, len(starts), 0.45, 0.7)
    # The door opens with a rising creak and closes with a falling one; the latch clicks after each.
    glides = [
        np.geomspace(180.0, 400.0, m) if b % 2 == 0 else np.geomspace(400.0, 200.0, m)
        for m, b in zip(lengths, beat, strict=True)
    ]
    creaks, edges = _cut(mat, rng, lengths, np.concatenate(glides or [np.zeros(0)]))
    out = _lay(n, starts, mat.resonate(creaks, modes, [6.0, 6.0], [1.0, 0.6], dry=0.05), edges)
    for start, m in zip(starts, lengths, strict=True):
        _place(out, start + m, 6.0 * _ring(mat.event(rng, 0.001, 1000.0), latch))
    return out


def _chest_of_drawers(rng, n, loop, mat):
    thump_f = rng.uniform(80.0, 120.0)
    kernel = mat.modes([thump_f, 2.6 * thump_f], [0.08, 0.04], [1.0, 0.4])
    starts, _ = _beat_onsets(rng, n, loop, period=rng.uniform(1.1, 1.5), jitter=0.08)
    lengths = _lengths(rng, len(starts), 0.35, 0.6)
    jerks = (1.0 + 0.3 * rng.standard_normal(lengths.sum())).clip(0.3)
    jerky = np.repeat(rng.uniform(400.0, 700.0, len(starts)), lengths) * jerks
    slides, edges = _cut(mat, rng, lengths, jerky)
    out = _lay(n, starts, mat.resonate(slides, [rng.uniform(330.0, 380.0), 800.0], [2.0, 2.0], [1.0, 0.6]), edges)
    for start, m in zip(starts, lengths, strict=True):  # the drawer slides, then thumps home
        _place(out, start + m, 5.0 * _ring(mat.event(rng, 0.01, 200.0), kernel))
    return out


def _cushion(rng, n, loop, mat):
    peak = rng.uniform(400.0, 600.0)
    starts, _ = _beat_onsets(rng, n, loop, period=rng.uniform(0.8, 1.1), jitter=0.1)
    puffs, edges = _cut(mat, rng, _lengths(rng, len(starts), 0.3, 0.5))
    return _lay(n, starts, mat.resonate(puffs, [peak, 2.2 * peak], [1.5, 1.5], [1.0, 0.4], dry=0.1), edges)


def _bed(rng, n, loop, mat):
    peak = rng.uniform(1800.0, 2600.0)
    starts = _poisson_onsets(rng, n, rng.uniform(0.9, 1.3))
    swells, edges = _cut(mat, rng, _lengths(rng, len(starts), 1.0, 1.8))
    return _lay(n, starts, mat.resonate(swells, [peak, 0.5 * peak], [1.2, 1.2], [1.0, 0.5], dry=0.15), edges)


def _towel(rng, n, loop, mat):
    peak = rng.uniform(3200.0, 4200.0)
    starts, beat = _beat_onsets(rng, n, loop, period=1.0 / rng.uniform(3.0, 5.0), jitter=0.06)
    back_and_forth = np.where(beat % 2 == 0, 1.0, 0.7)
    strokes, edges = _cut(mat, rng, _lengths(rng, len(starts), 0.12, 0.18), gains=back_and_forth)
    return _lay(n, starts, mat.resonate(strokes, [peak], [1.5], dry=0.1), edges)


def _clothes(rng, n, loop, mat):
    peak = rng.uniform(1100.0, 1500.0)
    starts = _poisson_onsets(rng, n, rng.uniform(3.0, 5.0), min_gap=0.1)
    swishes, edges = _cut(mat, rng, _lengths(rng, len(starts), 0.06, 0.14), gains=rng.uniform(0.5, 1.0, len(starts)))
    out = _lay(n, starts, mat.resonate(swishes, [peak], [2.0], dry=0.1), edges)
    zip_rate = rng.uniform(50.0, 80.0)
    teeth = [
        start + np.arange(0, rng.uniform(0.25, 0.4) * SAMPLE_RATE, SAMPLE_RATE / zip_rate).astype(np.int64)
        for start in _poisson_onsets(rng, n, 0.5, min_gap=1.0)  # now and then a zip: a fast train of grains
    ]
    teeth = np.concatenate(teeth or [np.zeros(0, dtype=np.int64)])
    grains, edges = _cut(mat, rng, np.full(len(teeth), 32))
    return out + 1.2 * _lay(n, teeth, mat.resonate(grains, [2.6 * peak], [3.0], dry=0.2), edges)


def _counter(rng, n, loop, mat):
    out = np.zeros(n)
    f0 = rng.uniform(2000.0, 3200.0)
    decay = rng.uniform(0.12, 0.25)
    dishes = f0 * rng.uniform(0.97, 1.03, 3)
    kernels = [mat.modes([f, 1.58 * f, 2.31 * f], [decay, 0.08, 0.05], [1.0, 0.6, 0.4]) for f in dishes]
    for group in _poisson_onsets(rng, n, rng.uniform(1.5, 2.5), min_gap=0.3):
        at = group
        for _ in range(rng.integers(2, 5)):
            clink = _ring(mat.event(rng, 0.001, 1000.0), kernels[rng.integers(len(kernels))])  # a few dishes
            _place(out, at, rng.uniform(0.4, 1.0) * clink)
            at += _seconds(rng.uniform(0.04, 0.12))
    return out


def _picture(rng, n, loop, mat):
    out = np.zeros(n)
    kernel = mat.modes([rng.uniform(700.0, 1000.0), rng.uniform(1800.0, 2100.0)], [0.015, 0.008], [1.0, 0.5])
    rate = rng.uniform(14.0, 22.0)
    onsets, _ = _beat_onsets(rng, n, loop, period=rng.uniform(0.8, 1.2), jitter=0.1)
    for burst in onsets:
        taps = int(rng.uniform(0.2, 0.4) * rate)
        for k in range(taps):
            tap = _ring(mat.event(rng, 0.001, 1000.0), kernel)
            _place(out, burst + _seconds(k / rate * rng.uniform(0.9, 1.1)), (1.0 - 0.6 * k / taps) * tap)
    return out


def _gym_equipment(rng, n, loop, mat):
    out = np.zeros(n)
    f0 = rng.uniform(220.0, 320.0)
    onsets, _ = _beat_onsets(rng, n, loop, period=rng.uniform(0.9, 1.3), jitter=0.02)
    bar = mat.modes([f0, 2.76 * f0, 5.40 * f0, 8.93 * f0], [0.5, 0.3, 0.2, 0.1], [1.0, 0.7, 0.5, 0.3])  # a free bar
    clank = _ring(mat.event(rng, 0.002, 500.0), bar)
    clack = _ring(mat.event(rng, 0.002, 500.0), mat.modes([1.5 * f0, 4.2 * f0], [0.08, 0.05], [1.0, 0.5]))
    lift = _seconds(rng.uniform(0.35, 0.5))
    for start in onsets:
        _place(out, start, clank)
        _place(out, start + lift, 0.4 * clack)
    return out


def _sofa(rng, n, loop, mat):
    spring = rng.uniform(150.0, 230.0)
    coil = mat.modes([spring, 2.7 * spring], [0.25, 0.12], [1.0, 0.4], glide=-0.15)
    starts = _poisson_onsets(rng, n, rng.uniform(1.0, 1.5), min_gap=0.4)
    shifts, edges = _cut(mat, rng, _lengths(rng, len(starts), 0.15, 0.25), pitch=120.0)
    out = _lay(n, starts, mat.resonate(shifts, [300.0], [1.0], dry=0.5), edges)
    for start, edge in zip(starts, edges[:-1], strict=True):  # the first 30 ms of a shift sets the spring going
        _place(out, start, 3.0 * _ring(shifts[edge : edge + _seconds(0.03)], coil))
    return out


def _seating(rng, n, loop, mat):
    thud_f, shuffle_f = rng.uniform(70.0, 100.0), rng.uniform(700.0, 900.0)
    body = mat.modes([thud_f, 2.1 * thud_f], [0.07, 0.04], [1.0, 0.3])
    starts, _ = _beat_onsets(rng, n, loop, period=rng.uniform(1.0, 1.5), jitter=0.1)
    out, swish_starts = np.zeros(n), []
    for start in starts:  # sit down, then shuffle two or three times
        _place(out, start, 2.0 * _ring(mat.event(rng, 0.02, 100.0, attack=0.005), body))
        at = start + _seconds(rng.uniform(0.15, 0.25))
        for _ in range(rng.integers(2, 4)):
            swish_starts.append(at)
            at += _seconds(rng.uniform(0.1, 0.15))
    swishes, edges = _cut(mat, rng, np.full(len(swish_starts), _seconds(0.08)))
    return out + 0.6 * _lay(n, swish_starts, mat.resonate(swishes, [shuffle_f], [1.5], dry=0.1), edges)


def _fireplace(rng, n, loop, mat):
    x = mat.burst(rng, n, 80.0)
    rumble = mat.resonate(x, [rng.uniform(90.0, 140.0), 250.0], [1.0, 1.0], [1.0, 0.5])
    out = 0.8 * rumble + 0.05 * mat.resonate(x, [2500.0], [0.7])
    pop_f = rng.uniform(1200.0, 2500.0)
    embers = [mat.modes([pop_f * f, 3.1 * pop_f * f], [0.004, 0.002]) for f in (0.8, 1.0, 1.25)]
    for start in _poisson_onsets(rng, n, rng.uniform(3.0, 6.0), min_gap=0.05):
        pop = _ring(mat.event(rng, 0.002, 500.0), embers[rng.integers(len(embers))])
        _place(out, start, min(rng.pareto(2.0) + 0.5, 3.0) * pop)
    return out


def _plant(rng, n, loop, mat):
    peaks = [rng.uniform(4000.0, 5500.0), rng.uniform(2300.0, 2800.0)]
    starts = _poisson_onsets(rng, n, rng.uniform(1.0, 1.5), min_gap=0.3)
    gusts, edges = _cut(mat, rng, _lengths(rng, len(starts), 0.6, 1.2))
    return _lay(n, starts, mat.resonate(gusts, peaks, [1.2, 1.5], [1.0, 0.4], dry=0.05), edges)


# F1, F2, F3 (Hz) of ten English vowels (Peterson & Barney's adult means, rounded).
_VOWELS = np.array(
    [
        [270, 2290, 3010],
        [390, 1990, 2550],
        [530, 1840, 2480],
        [660, 1720, 2410],
        [730, 1090, 2440],
        [570, 840, 2410],
        [440, 1020, 2240],
        [300, 870, 2240],
        [640, 1190, 2390],
        [490, 1350, 1690],
    ],
    dtype=np.float64,
)


def _tv_monitor(rng, n, loop, mat):
    f0 = rng.uniform(105.0, 135.0) if rng.random() < 0.5 else rng.uniform(190.0, 230.0)
    pitch = np.full(n, f0)  # the intonation contour, for the whole clip
    syllables = []  # (start, samples, formants, gain)
    start = 0
    while start < n:
        phrase = _seconds(rng.uniform(1.2, 2.5))
        syllable_rate = rng.uniform(4.0, 5.0)
        at = start
        while at < start + phrase:
            m = min(_seconds(rng.uniform(0.6, 0.9) / syllable_rate), n - at) if at < n else 0
            if m > 0:
                declination = 1.15 - 0.3 * (at - start) / phrase  # a phrase falls in pitch
                pitch[at : at + m] = f0 * declination * np.exp(np.linspace(0, rng.uniform(-0.1, 0.1), m))
                vowel = _VOWELS[rng.integers(len(_VOWELS))] * rng.uniform(0.95, 1.1)
                syllables.append((at, m, vowel, rng.uniform(0.6, 1.0)))
            at += _seconds(1.0 / syllable_rate)
        start = at + _seconds(rng.uniform(0.2, 0.45))
    source = mat.burst(rng, n, pitch)  # one voice, cut into syllables
    out = np.zeros(n)
    for at, m, formants, gain in syllables:
        voiced = source[at : at + m] * _envelope(m, "swell") ** 0.5
        _place(out, at, gain * mat.resonate(voiced, formants, [5.0, 8.0, 10.0], [1.0, 0.6, 0.3]))
    return out


_SIGNATURES: dict[str, Callable[[np.random.Generator, int, int, _Material], np.ndarray]] = {
    "chair": _chair,
    "table": _table,
    "picture": _picture,
    "cabinet": _cabinet,
    "cushion": _cushion,
    "sofa": _sofa,
    "bed": _bed,
    "chest_of_drawers": _chest_of_drawers,
    "plant": _plant,
    "sink": _sink,
    "toilet": _toilet,
    "stool": _stool,
    "towel": _towel,
    "tv_monitor": _tv_monitor,
    "shower": _shower,
    "bathtub": _bathtub,
    "counter": _counter,
    "fireplace": _fireplace,
    "gym_equipment": _gym_equipment,
    "seating": _seating,
    "clothes": _clothes,
}

# --------------------------------------------------------------------------------------------------
# Family assignment, loops and levels
# --------------------------------------------------------------------------------------------------


def family_assignment(families: str = "default", seed: int = 0) -> dict[str, str]:
    """Which family's traits each category gets.

    Args:
        families: ``"default"`` (by material or use, :data:`FAMILIES`) or ``"shuffled"`` (a seeded random
            permutation of the 21 family labels, drawn again until no category keeps its own family).
        seed: seeds the shuffle (unused for ``default``).

    Returns ``{category: family}`` over ``ontology.OBJECTS``, in its order.

    Examples:
        >>> family_assignment()["sink"]
        'water'
        >>> shuffled = family_assignment("shuffled", seed=0)
        >>> sum(shuffled[c] == family_assignment()[c] for c in shuffled)
        0
        >>> sorted(shuffled.values()) == sorted(family_assignment().values())   # same family sizes
        True
    """
    if families not in FAMILY_MODES:
        raise ValueError(f"unknown families {families!r}; expected one of {FAMILY_MODES}")
    if families == "default":
        return dict(DEFAULT_FAMILY)
    return dict(zip(ontology.OBJECTS, _shuffled_labels(int(seed)), strict=True))


@functools.cache
def _shuffled_labels(seed: int) -> tuple[str, ...]:
    """The default family labels in ``ontology.OBJECTS`` order, permuted until none stays in place."""
    labels = tuple(DEFAULT_FAMILY[c] for c in ontology.OBJECTS)
    rng = np.random.default_rng(np.random.SeedSequence([seed, _SHUFFLE_STREAM]))
    while True:  # about one permutation in 50 moves every category: a millisecond or two
        shuffled = tuple(labels[i] for i in rng.permutation(len(labels)))
        if all(a != b for a, b in zip(labels, shuffled, strict=True)):
            return shuffled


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
    rms = float(np.sqrt(np.mean(x * x)))
    gain = TARGET_RMS / rms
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


def _check_index(index, count: int, what: str) -> int:
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < count:
        raise ValueError(f"bad {what} {index!r}; expected an integer in 0..{count - 1}")
    return int(index)


def _check_second(t) -> int:
    if isinstance(t, bool) or not isinstance(t, (int, np.integer)):
        raise ValueError(f"bad second {t!r}; expected a whole number of seconds (an int)")
    return int(t)


# --------------------------------------------------------------------------------------------------
# Sources
# --------------------------------------------------------------------------------------------------


@runtime_checkable
class SoundSource(Protocol):
    """What the audio sensor needs of a sound library: mono clips that loop in whole seconds.

    Attributes:
        sample_rate: samples per second of every clip.

    ``clip(category, index)`` is float32 [clip_seconds * sample_rate]; ``second(category, clip, t)`` is
    float32 [sample_rate], second ``t mod clip_seconds`` of it; ``clip_seconds(category, index)`` its
    length in seconds. :class:`SoundLibrary` and :class:`FolderSoundLibrary` are both sound sources.

    Examples:
        >>> isinstance(SoundLibrary(), SoundSource)
        True
    """

    sample_rate: int

    def clip(self, category: str, index: int) -> np.ndarray: ...

    def second(self, category: str, clip: int, t: int) -> np.ndarray: ...

    def clip_seconds(self, category: str, index: int) -> int: ...


class _ClipCache:
    """The clips a source has made, least recently used dropped beyond ``size``; not pickled."""

    def __init__(self, make: Callable[[str, int], np.ndarray], size: int | None = None):
        self.make, self.size = make, CACHE_CLIPS if size is None else size
        self.clips: OrderedDict[tuple[str, int], np.ndarray] = OrderedDict()

    def get(self, category: str, index: int) -> np.ndarray:
        key = (category, index)
        if key in self.clips:
            self.clips.move_to_end(key)
            return self.clips[key]
        clip = self.make(category, index)
        clip.flags.writeable = False
        self.clips[key] = clip
        if len(self.clips) > self.size:
            self.clips.popitem(last=False)
        return clip


class _LoopingSource:
    """What both sources share: the clip cache, ``clip`` and ``second``. Subclasses define ``_check``
    (validate a category and clip index), ``_make`` (one clip, float32 [whole seconds]) and
    ``clip_seconds``."""

    sample_rate: int

    def __init__(self):
        self._cache = _ClipCache(self._make)

    def __getstate__(self) -> dict:  # a pickled source (a ParallelEnv worker's copy) starts with an empty cache
        return {k: v for k, v in self.__dict__.items() if k != "_cache"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._cache = _ClipCache(self._make)

    def _make(self, category: str, index: int) -> np.ndarray:
        raise NotImplementedError

    def _check(self, category: str, index) -> tuple[str, int]:
        raise NotImplementedError

    def clip(self, category: str, index: int) -> np.ndarray:
        """Clip ``index`` of ``category``: float32 [clip_seconds * sample_rate], mono, RMS :data:`TARGET_RMS`,
        read-only (the cached array; copy it to change it).

        Args:
            category: one of ``ontology.OBJECTS`` (that this source has clips of).
            index: a clip index in ``0..num_clips(category) - 1``.
        """
        return self._cache.get(*self._check(category, index))

    def second(self, category: str, clip: int, t: int) -> np.ndarray:
        """Second ``t`` of the looping clip: float32 [sample_rate], the samples from ``(t mod clip_seconds)
        * sample_rate`` on, read-only (a view of the cached clip).

        Args:
            category: one of ``ontology.OBJECTS`` (that this source has clips of).
            clip: a clip index in ``0..num_clips(category) - 1``.
            t: any whole second (an episode's offset plus its step; negative counts from the end).
        """
        samples = self.clip(category, clip)
        s = _check_second(t) % (len(samples) // self.sample_rate)
        return samples[s * self.sample_rate : (s + 1) * self.sample_rate]


class SoundLibrary(_LoopingSource):
    """The procedural sound library: 21 categories x ``ontology.CLIPS_PER_CATEGORY`` looping clips, 16 kHz.

    See the module docstring for the synthesis. A clip is made on its first use (several milliseconds)
    and the last :data:`CACHE_CLIPS` used are kept in memory (at most ~147 MB); the arrays returned are
    read-only (views of the cached clip). A pickled library (a worker's copy) arrives with an empty cache.

    Args:
        families: ``"default"`` (family traits follow material or use, :data:`FAMILIES`) or
            ``"shuffled"`` (the control: the family traits -- excitation, spectral envelope, register,
            ringing, flutter, floor -- are reassigned across categories by a seeded permutation, each
            category keeping its own signature -- event pattern, rhythm, resonance layout).
        seed: seeds every clip (``SeedSequence([seed, category index, clip index])``) and the shuffle.

    Attributes:
        sample_rate: 16000.
        family: ``{category: family}``, the family whose traits each category gets.

    Examples:
        >>> library = SoundLibrary()
        >>> x = library.clip("tv_monitor", 20)        # a test clip
        >>> x.dtype, x.shape == (library.clip_seconds("tv_monitor", 20) * 16000,)
        (dtype('float32'), True)
        >>> round(float((x.astype("float64") ** 2).mean()) ** 0.5, 4)    # TARGET_RMS
        0.05
        >>> library.second("tv_monitor", 20, 59).shape
        (16000,)
        >>> SoundLibrary(families="shuffled").family["sink"] != "water"
        True
    """

    sample_rate = SAMPLE_RATE

    def __init__(self, families: str = "default", seed: int = 0):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"bad seed {seed!r}; expected a non-negative integer")
        self.families, self.seed = families, int(seed)
        self.family = family_assignment(families, self.seed)
        super().__init__()

    def __repr__(self) -> str:
        return f"SoundLibrary(families={self.families!r}, seed={self.seed})"

    @property
    def families_table(self) -> dict[str, tuple[str, ...]]:
        """family -> the categories that get its traits (:data:`FAMILIES` under ``default``).

        Examples:
            >>> SoundLibrary().families_table == FAMILIES
            True
        """
        return {f: tuple(c for c in ontology.OBJECTS if self.family[c] == f) for f in FAMILIES}

    def num_clips(self, category: str) -> int:
        """How many clips ``category`` has: ``ontology.CLIPS_PER_CATEGORY``.

        Examples:
            >>> SoundLibrary().num_clips("bed")
            24
        """
        ontology.check_object(category)
        return ontology.CLIPS_PER_CATEGORY

    def _check(self, category: str, index) -> tuple[str, int]:
        ontology.check_object(category)
        return category, _check_index(index, ontology.CLIPS_PER_CATEGORY, f"clip index of {category!r}")

    def _rng(self, category: str, index: int) -> np.random.Generator:
        seq = np.random.SeedSequence([self.seed, ontology.OBJECT_INDEX[category], index])
        return np.random.default_rng(seq)

    def clip_seconds(self, category: str, index: int) -> int:
        """The length of clip ``index`` of ``category`` in whole seconds (4, 5 or 6).

        Args:
            category: one of ``ontology.OBJECTS``.
            index: a clip index in 0..23.

        Examples:
            >>> SoundLibrary().clip_seconds("chair", 3) in (4, 5, 6)
            True
        """
        category, index = self._check(category, index)
        return int(self._rng(category, index).choice(CLIP_SECONDS))

    def clip(self, category: str, index: int) -> np.ndarray:
        """Clip ``index`` of ``category``: float32 [clip_seconds * 16000], mono, RMS :data:`TARGET_RMS`.

        Args:
            category: one of ``ontology.OBJECTS``.
            index: a clip index in 0..23 (``ontology.CLIP_SPLITS`` says which are train, val and test).

        Returns a read-only array (the cached one).

        Examples:
            >>> SoundLibrary().clip("fireplace", 0).shape
            (64000,)
        """
        return super().clip(category, index)

    def second(self, category: str, clip: int, t: int) -> np.ndarray:
        """Second ``t`` of the looping clip: float32 [16000], samples ``(t mod clip_seconds) * 16000`` on.

        Args:
            category: one of ``ontology.OBJECTS``.
            clip: a clip index in 0..23.
            t: any whole second (an episode's offset plus its step; negative counts from the end).

        Examples:
            >>> library = SoundLibrary()
            >>> n = library.clip_seconds("sofa", 1)
            >>> bool((library.second("sofa", 1, 2) == library.second("sofa", 1, 2 + n)).all())
            True
        """
        return super().second(category, clip, t)

    def _make(self, category: str, index: int) -> np.ndarray:
        rng = self._rng(category, index)
        loop = int(rng.choice(CLIP_SECONDS)) * SAMPLE_RATE  # the draw clip_seconds repeats
        preroll, fade = _seconds(PREROLL_SECONDS), _seconds(CROSSFADE_SECONDS)
        traits, own = FAMILY_TRAITS[self.family[category]], FAMILY_TRAITS[DEFAULT_FAMILY[category]]
        material = _Material(_EXCITATIONS[traits.excitation], hz=traits.hz / own.hz, ring=traits.ring / own.ring)
        x = _SIGNATURES[category](rng, preroll + loop + fade, loop, material)
        if traits.bed:
            x = x + traits.bed * float(np.sqrt(np.mean(x * x))) * material.excite(rng, len(x), traits.bed_pitch)
        x = signal.sosfilt(_family_sos(traits.band_hz, traits.body), x)
        if traits.flutter_depth:
            x = x * (1.0 + traits.flutter_depth * _slow_noise(rng, len(x), traits.flutter_hz, np.tanh))
        return _level(_loop(x[preroll:], loop))


@functools.cache
def _family_sos(band_hz: tuple[float, float], body: tuple[tuple[float, float, float], ...]) -> np.ndarray:
    """Second-order sections of a family's spectral envelope: the band-pass, then each body peak as the
    biquad ``1 + gain * peak`` (numerator ``a + gain * b`` over the peak filter's ``a``)."""
    low, high = band_hz
    if high >= 0.95 * SAMPLE_RATE / 2:
        sections = [signal.butter(BAND_ORDER, low, btype="highpass", fs=SAMPLE_RATE, output="sos")]
    else:
        sections = [signal.butter(BAND_ORDER, [low, high], btype="bandpass", fs=SAMPLE_RATE, output="sos")]
    for freq, q, gain in body:
        b, a = _peak(freq, q)
        sections.append(np.concatenate([a + gain * b, a])[None, :] / a[0])
    return np.concatenate(sections)


# --------------------------------------------------------------------------------------------------
# The user's clips
# --------------------------------------------------------------------------------------------------


def read_wav(path: str | Path, sample_rate: int = SAMPLE_RATE) -> np.ndarray:
    """One WAV file as mono float at ``sample_rate``, before looping and levelling.

    Integer PCM is scaled to [-1, 1] (8-bit is unsigned, centred on 128); channels are averaged; a file
    at another rate is resampled with ``torchaudio.functional.resample``.

    Args:
        path: the file.
        sample_rate: the rate to return.

    Returns float64 [samples]. Raises ValueError naming the file if it cannot be read, holds no samples,
    holds non-finite samples or is silent (all zeros).

    Examples:
        >>> import tempfile, numpy as np
        >>> from scipy.io import wavfile
        >>> path = tempfile.mkdtemp() + "/a.wav"
        >>> wavfile.write(path, 8000, (np.ones((8000, 2)) * 1000).astype(np.int16))   # 1 s, stereo, 8 kHz
        >>> read_wav(path).shape
        (16000,)
    """
    path = Path(path)
    try:
        rate, data = wavfile.read(path)
    except Exception as err:  # scipy raises ValueError, EOFError, OSError or struct.error on bad files
        raise ValueError(f"cannot read WAV file {path}: {err}; expected a PCM or IEEE-float WAV file") from err
    data = np.asarray(data)
    if data.size == 0:
        raise ValueError(f"WAV file {path} holds no samples; expected a clip of a second or more")
    if data.dtype == np.uint8:
        x = (data.astype(np.float64) - 128.0) / 128.0
    elif np.issubdtype(data.dtype, np.integer):
        x = data.astype(np.float64) / float(-np.iinfo(data.dtype).min)
    else:
        x = data.astype(np.float64)
    if not np.isfinite(x).all():
        raise ValueError(f"WAV file {path} holds non-finite samples (NaN or inf); expected finite audio")
    if x.ndim == 2:
        x = x.mean(axis=1)
    if not np.any(x):
        raise ValueError(f"WAV file {path} is silent (all samples are zero); expected a sounding clip")
    if rate != sample_rate:
        import torch
        import torchaudio.functional

        x = torchaudio.functional.resample(torch.from_numpy(x), int(rate), int(sample_rate)).numpy()
    return x


class FolderSoundLibrary(_LoopingSource):
    """A user's clips, :class:`SoundLibrary`'s interface: ``files[category][index]`` is a WAV file.

    A clip is read on its first use (the last :data:`CACHE_CLIPS` used are kept), mixed to mono,
    resampled, trimmed to whole seconds (at least one: a shorter file is repeated), its leftover tail (up
    to :data:`CROSSFADE_SECONDS`) crossfaded into its head so it loops smoothly, and RMS-normalised to
    :data:`TARGET_RMS` with the same peak limit. Build one with :func:`load_clip_folder`.

    Args:
        files: ``{category: [path, ...]}``; clip ``i`` of a category is its ``i``-th path.
        sample_rate: the rate clips are returned at.

    Examples:
        >>> import tempfile, numpy as np
        >>> from scipy.io import wavfile
        >>> path = tempfile.mkdtemp() + "/sink.wav"
        >>> wavfile.write(path, 16000, np.sin(np.arange(40000) / 5.0).astype(np.float32))   # 2.5 s
        >>> library = FolderSoundLibrary({"sink": [path]})
        >>> library.clip("sink", 0).shape, library.clip_seconds("sink", 0), library.second("sink", 0, 7).shape
        ((32000,), 2, (16000,))
    """

    def __init__(self, files: Mapping[str, Sequence[str | Path]], sample_rate: int = SAMPLE_RATE):
        if isinstance(sample_rate, bool) or not isinstance(sample_rate, (int, np.integer)) or sample_rate <= 0:
            raise ValueError(f"bad sample_rate {sample_rate!r}; expected a positive integer (16000 by default)")
        self.files = {ontology.check_object(c): tuple(Path(p) for p in paths) for c, paths in files.items()}
        self.sample_rate = int(sample_rate)
        super().__init__()

    def __repr__(self) -> str:
        return f"FolderSoundLibrary({len(self.files)} categories, sample_rate={self.sample_rate})"

    def num_clips(self, category: str) -> int:
        """How many clips (files) ``category`` has.

        Examples:
            >>> FolderSoundLibrary({"bed": ["a.wav", "b.wav"]}).num_clips("bed")
            2
        """
        if ontology.check_object(category) not in self.files:
            raise ValueError(f"no clips for {category!r}; this library has {tuple(self.files)}")
        return len(self.files[category])

    def _check(self, category: str, index) -> tuple[str, int]:
        count = self.num_clips(category)
        return category, _check_index(index, count, f"clip index of {category!r} ({count} files)")

    def clip_seconds(self, category: str, index: int) -> int:
        """The length of the looped clip in whole seconds (reads the file on first use).

        Args:
            category: a category of this library.
            index: a clip index in ``0..num_clips(category) - 1``.

        Examples:
            >>> import tempfile, numpy as np
            >>> from scipy.io import wavfile
            >>> path = tempfile.mkdtemp() + "/x.wav"
            >>> wavfile.write(path, 16000, np.ones(8000, dtype=np.float32))   # half a second
            >>> FolderSoundLibrary({"bed": [path]}).clip_seconds("bed", 0)
            1
        """
        return len(self.clip(category, index)) // self.sample_rate

    def _make(self, category: str, index: int) -> np.ndarray:
        x = read_wav(self.files[category][index], self.sample_rate)
        seconds = max(1, len(x) // self.sample_rate)
        loop = seconds * self.sample_rate
        if len(x) < loop:
            x = np.tile(x, -(-loop // len(x)))
        x = _loop(x[: loop + round(CROSSFADE_SECONDS * self.sample_rate)], loop)
        if not np.any(x):
            raise ValueError(
                f"WAV file {self.files[category][index]} is silent in its first {seconds} s (what loops); "
                "expected a sounding clip"
            )
        return _level(x)


def load_clip_folder(root: str | Path, sample_rate: int = SAMPLE_RATE, eager: bool = False) -> FolderSoundLibrary:
    """A :class:`FolderSoundLibrary` of ``root/<category>/*.wav`` for every category of ``ontology.OBJECTS``.

    Clip ``i`` of a category is its ``i``-th WAV file in sorted name order (``.wav`` in any case); other
    files and folders are ignored.

    Args:
        root: the folder holding one folder per category.
        sample_rate: the rate clips are returned at (files at another rate are resampled).
        eager: read and check every file now, rather than each on its first use.

    Raises ValueError naming the folder if ``root`` or a category's folder is missing or holds no WAV
    file, and (with ``eager``, or else on first use) naming the file if it is unreadable, empty or silent.

    Examples:
        >>> import tempfile, numpy as np
        >>> from pathlib import Path
        >>> from scipy.io import wavfile
        >>> from ksaven import ontology
        >>> root = Path(tempfile.mkdtemp())
        >>> for c in ontology.OBJECTS:
        ...     (root / c).mkdir()
        ...     wavfile.write(root / c / "0.wav", 16000, np.sin(np.arange(24000) / 3.0).astype(np.float32))
        >>> library = load_clip_folder(root)
        >>> library.num_clips("sink"), library.clip("sink", 0).shape
        (1, (16000,))
    """
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"clip folder {root} does not exist; expected a folder with one folder per category")
    files = {}
    for category in ontology.OBJECTS:
        folder = root / category
        if not folder.is_dir():
            raise ValueError(
                f"missing category folder {folder}; expected a folder of WAV files for every category of "
                "ontology.OBJECTS"
            )
        paths = sorted(p for p in folder.iterdir() if p.suffix.lower() == ".wav" and p.is_file())
        if not paths:
            raise ValueError(f"category folder {folder} holds no .wav file; expected at least one clip")
        files[category] = paths
    library = FolderSoundLibrary(files, sample_rate)
    if eager:
        for category, paths in files.items():
            for index in range(len(paths)):
                library.clip(category, index)
    return library
