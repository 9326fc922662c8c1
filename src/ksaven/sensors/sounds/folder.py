"""The user's clips: a folder of WAV files as a sound source, with the procedural library's interface.

:func:`load_clip_folder` reads a user's clips instead of the procedural ones: ``root/<category>/*.wav`` for
every category of ``ontology.OBJECTS``, clip index = sorted file order. A file is read on its first use (or
all at load with ``eager=True``) with ``scipy.io.wavfile`` (:func:`read_wav`), mixed to mono, resampled
with torchaudio when its rate differs, trimmed to whole seconds with the same loop crossfade, and
RMS-normalised like the synthetic clips (``loops``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import torch
import torchaudio.functional
from scipy.io import wavfile

from ksaven import ontology
from ksaven.sensors.sounds.loops import CROSSFADE_SECONDS, SAMPLE_RATE, _level, _loop
from ksaven.sensors.sounds.sources import _check_index, _is_int, _LoopingSource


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
        if not _is_int(sample_rate) or sample_rate <= 0:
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
