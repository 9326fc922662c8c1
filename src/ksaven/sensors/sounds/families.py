"""Families: which categories share acoustic traits (by material or use), each family's traits, and the
shuffled control that reassigns them.

A family's traits (:class:`FamilyTraits`) are what its categories share: the excitation kind that drives
every event; the spectral envelope (a band-pass and the material's broad body resonances, over the whole
clip, :func:`_family_sos`); the register and ringing of the material (how high its resonances sit, how
long its modes ring); and the texture statistics (a random amplitude flutter, and the continuous floor of
the excitation heard between events). The families and their default traits (``signatures`` describes
their categories'):

* ``water`` -- bubbly excitation (noise plus rising-pitch bubble chirps), band 200 Hz up, a bright body
  peak at 2.2 kHz, a trickle floor (-12 dB), liquid flutter at 12 Hz.
* ``wood`` -- stick-slip friction pulses (a creak is a pulse train), 120-2500 Hz, warm body peaks at 260
  and 750 Hz, almost silent between events.
* ``fabric`` -- fibre noise (noise gated by dense micro-grains), 500-6500 Hz, damped, a faint rustle
  floor, grainy flutter at 35 Hz.
* ``hard`` -- sharp clicks with sparse followers, 500 Hz up, a body peak at 4.2 kHz, long ringing, a few
  stray ticks between events.
* ``upholstery`` -- padded low noise, 40-1200 Hz, a body peak at 120 Hz, damped, a faint floor, slow
  flutter at 3 Hz.
* ``crackle`` -- dry organic matter: heavy-tailed micro-impulses, 60 Hz up, a crackling floor (-12 dB).
* ``electronic`` -- a voice through a small speaker: glottal pulses with vibrato and breath, 250-3500 Hz,
  speaker body peaks at 600 Hz and 1.6 kHz, a faint mains-hum floor.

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
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from scipy import signal

from ksaven import ontology
from ksaven.sensors.sounds.blocks import _peak
from ksaven.sensors.sounds.loops import SAMPLE_RATE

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
