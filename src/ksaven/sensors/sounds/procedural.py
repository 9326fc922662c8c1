"""The procedural sound library: 21 categories x 24 looping clips at 16 kHz, each a category's signature
played through its family's traits.

Every clip is synthesised (numpy and scipy.signal only, nothing downloaded) from two parts:

* its **family** (the categories of one material or use) supplies the *traits* (``families.FamilyTraits``):
  the excitation kind that drives every event; the spectral envelope (a band-pass and the material's
  broad body resonances, over the whole clip); the register and ringing of the material (how high its
  resonances sit, how long its modes ring); and the texture statistics (a random amplitude flutter, and
  the continuous floor of the excitation heard between events);
* its **category** supplies the *signature* (``signatures``): the event pattern and rhythm (when events
  happen, how long, how loud), the resonances the events ring through, and the pitch a pitched
  excitation plays at.

Clips last 4, 5 or 6 whole seconds (:data:`CLIP_SECONDS`, drawn per clip) and loop: a clip is synthesised
:data:`PREROLL_SECONDS` earlier (dropped) and :data:`~ksaven.sensors.sounds.loops.CROSSFADE_SECONDS` longer,
and that tail is crossfaded into its head (``loops``). The same ``(families, seed, category, index)`` gives
the same samples bit for bit: a clip draws only from ``np.random.SeedSequence([seed, category index, clip
index])``.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from ksaven import ontology
from ksaven.sensors.sounds.blocks import _Material, _seconds
from ksaven.sensors.sounds.excitations import _EXCITATIONS, _slow_noise
from ksaven.sensors.sounds.families import DEFAULT_FAMILY, FAMILIES, FAMILY_TRAITS, _family_sos, family_assignment
from ksaven.sensors.sounds.loops import CROSSFADE_SECONDS, SAMPLE_RATE, _level, _loop, _rms
from ksaven.sensors.sounds.signatures import _SIGNATURES
from ksaven.sensors.sounds.sources import _check_index, _is_int, _LoopingSource

CLIP_SECONDS = (4, 5, 6)  # a clip's length is one of these, drawn per clip
PREROLL_SECONDS = 0.1  # synthesised and dropped, so filters have settled when the clip starts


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
        if not _is_int(seed) or seed < 0:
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
            x = x + traits.bed * _rms(x) * material.excite(rng, len(x), traits.bed_pitch)
        x = signal.sosfilt(_family_sos(traits.band_hz, traits.body), x)
        if traits.flutter_depth:
            x = x * (1.0 + traits.flutter_depth * _slow_noise(rng, len(x), traits.flutter_hz, np.tanh))
        return _level(_loop(x[preroll:], loop))
