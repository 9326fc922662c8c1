"""Signatures: what each of the 21 categories does -- its event pattern and rhythm, the resonances its
events ring through, and the pitch a pitched excitation plays at -- and the vowel table its talk uses.

A signature is ``(rng, n, loop, material) -> float64 [n]``; ``loop`` is the clip length in samples.
Frequencies and decay times are nominal (the category's own family's); the material (``blocks._Material``)
moves them under another family's traits. Each of a category's 24 clips draws its own parameters
(resonance frequencies, rates, durations, pitch) and event times, so no two are alike. By family
(``families`` gives each family's traits):

* ``water`` -- sink: discrete drips on a steady beat, each a short burst ringing through an
  upward-gliding 1-1.6 kHz mode. shower: continuous broadband hiss with a slow swell and a 3-7 kHz spray
  emphasis. toilet: once per clip a loud broadband rush, then a gurgle (12-18 Hz bumps through a ~400 Hz
  resonance), then a quiet refill hiss. bathtub: a steady low burble (150-450 Hz resonances, 8-14 Hz
  bumps).
* ``wood`` -- chair: high gliding squeaks (500-800 Hz pulse rate, 1.3 and 2.6 kHz modes). stool: brief
  low creaks (70-130 Hz pulses, 60-140 ms). table: knock-knock groups on low modes from 150-220 Hz.
  cabinet: a door creak gliding up (opening) or down (closing) in pitch, then a bright latch click
  (~3 kHz). chest_of_drawers: a rough drawer slide, then a low thump.
* ``fabric`` -- cushion: soft puffs (~500 Hz) about once a second. bed: long overlapping sheet swells
  around 2 kHz. towel: brisk back-and-forth strokes at 3-5 Hz around 3.5 kHz. clothes: short swishes
  around 1.3 kHz and now and then a zip (a fast grain train).
* ``hard`` -- counter: clusters of ceramic clinks (inharmonic 2-3.2 kHz modes). picture: a frame
  rattling on the wall (bursts of taps at 14-22 Hz, dull 700-1000 Hz modes). gym_equipment: a steady
  metal clank (free-bar modes from 220-320 Hz) with a softer lift clack between.
* ``upholstery`` -- sofa: padded shifts, each with a coil-spring boing (150-230 Hz, gliding down).
  seating: a soft thud (70-100 Hz), then a shuffle of two or three swishes (~800 Hz).
* ``crackle`` -- fireplace: a low rumble, a faint hiss and random isolated pops. plant: gusts of leaf
  rustle around 2.5 and 4-5.5 kHz.
* ``electronic`` -- tv_monitor: speech-like talk -- phrases of 4-5 syllables a second, each a vowel
  (F1-F3 from a vowel table through three formant resonances) on a falling intonation contour, with
  pauses between phrases.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ksaven.sensors.sounds.blocks import (
    _beat_onsets,
    _cut,
    _envelope,
    _lay,
    _lengths,
    _Material,
    _place,
    _poisson_onsets,
    _ring,
    _seconds,
)
from ksaven.sensors.sounds.excitations import _slow_noise
from ksaven.sensors.sounds.loops import SAMPLE_RATE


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
