"""Sound sources: the interface the audio sensor reads clips through, and what both sources share (the
bounded clip cache, looping by the second, the argument checks).
"""

from __future__ import annotations

import abc
from collections import OrderedDict
from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

CACHE_CLIPS = 384  # clips kept per library: every train and val clip (at most 384 x 6 s x 64 kB/s = 147 MB)


def _is_int(x) -> bool:
    """Whether ``x`` is an integer (Python's or numpy's) and not a bool."""
    return not isinstance(x, bool) and isinstance(x, (int, np.integer))


def _check_index(index, count: int, what: str) -> int:
    if not _is_int(index) or not 0 <= index < count:
        raise ValueError(f"bad {what} {index!r}; expected an integer in 0..{count - 1}")
    return int(index)


def _check_second(t) -> int:
    if not _is_int(t):
        raise ValueError(f"bad second {t!r}; expected a whole number of seconds (an int)")
    return int(t)


@runtime_checkable
class SoundSource(Protocol):
    """What the audio sensor needs of a sound library: mono clips that loop in whole seconds.

    Attributes:
        sample_rate: samples per second of every clip.

    ``clip(category, index)`` is float32 [clip_seconds * sample_rate]; ``second(category, clip, t)`` is
    float32 [sample_rate], second ``t mod clip_seconds`` of it; ``clip_seconds(category, index)`` its
    length in seconds. :class:`SoundLibrary` and :class:`FolderSoundLibrary` are both sound sources.

    Examples:
        >>> from ksaven.sensors.sounds import SoundLibrary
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


class _LoopingSource(abc.ABC):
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

    @abc.abstractmethod
    def _make(self, category: str, index: int) -> np.ndarray:
        """Clip ``index`` of ``category``, float32 [whole seconds]."""

    @abc.abstractmethod
    def _check(self, category: str, index) -> tuple[str, int]:
        """``(category, index)`` validated, or a ValueError naming the bad one."""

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
