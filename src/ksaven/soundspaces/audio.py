"""What the agent hears on a SoundSpaces root, as SoundSpaces 1 computes it (``simulator.py _compute_audiogoal``).

Each step is one second, float32 [2, 16000]: the episode's clip ``sounds/semantic_splits/{sound_id}`` (mono, any
rate resampled to 16 kHz with torchaudio) convolved with the binaural RIR
``binaural_rirs/{dataset}/{scene}/{az}/{r}_{s}.wav`` of receiver node ``r`` (the agent's), source node ``s``
(``goals[0].position``) and azimuth ``az = (-θ) mod 360``. At step ``t`` (0 at reset, +1 per action) the agent hears
second ``i = t mod floor(len / 16000)`` of the *full* convolution of the clip with the RIR, so a long clip's earlier
seconds ring on into later ones (a 1 s clip: always its first second); once ``t`` exceeds the episode's
``duration`` the waveform is zeros. A distractor episode adds its distractor clip
(``sounds/1s_all_distractor/{distractor_sound_id}``) through the RIR from its node ``distractor_position_index``.
Channel 0 of the RIR file is ``audio[0]``. The file's sample rate is ignored (RIRs are 16 kHz); an unreadable or
empty RIR file is one second of zeros, as in SoundSpaces; a missing one raises ``FileNotFoundError`` naming it.

SoundSpaces also replays its cached waveform whenever the agent returns to a (source, receiver, azimuth) it has
heard, across episodes, zeros included; ksaven computes every step afresh (as for its own houses) and caches only
spectra. The episode's ``offset`` is ignored, as in SoundSpaces.

The convolution is a product of spectra at ``n``, the power of two >= 16000 + len(RIR) - 1: the second is the last
16000 samples of the circular convolution of the RIR with the clip's ``n`` samples ending at that second's end (the
earlier ones are where the tail comes from; zeros before the clip's start). RIR files are read only when heard, and
their spectra (with the DRR, privileged) and the clips' window spectra are kept in caches bounded in bytes.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import scipy.io.wavfile
import torch
import torchaudio

from ksaven import keys
from ksaven.files import FileFormatError
from ksaven.sensors.acoustics import SpectrumCache, drr
from ksaven.sensors.base import Field, Sensor
from ksaven.soundspaces.metadata import rir_azimuth

SAMPLE_RATE = 16_000  # SoundSpaces' RIR_SAMPLING_RATE


def _as_float(data: np.ndarray) -> np.ndarray:
    """Samples as float32 in [-1, 1] the way librosa reads integer WAV files (float files as they are)."""
    if data.dtype == np.uint8:
        return (data.astype(np.float32) - 128.0) / 128.0
    if np.issubdtype(data.dtype, np.integer):
        return data.astype(np.float32) / float(-np.iinfo(data.dtype).min)
    return data.astype(np.float32)


def load_clip(path: str | os.PathLike) -> np.ndarray:
    """float32 [T]: a sound clip, mono (the mean of its channels), resampled to 16 kHz, at least one second long
    (a shorter clip is padded with zeros)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing (an episode's sound_id names it)")
    try:
        rate, data = scipy.io.wavfile.read(path)
    except ValueError as exc:
        raise FileFormatError(f"{path} is not a readable WAV file: {exc}") from exc
    clip = _as_float(np.asarray(data))
    clip = clip.mean(axis=1) if clip.ndim == 2 else clip.reshape(-1)
    if rate != SAMPLE_RATE:
        clip = torchaudio.functional.resample(torch.from_numpy(np.ascontiguousarray(clip)), rate, SAMPLE_RATE).numpy()
    if len(clip) < SAMPLE_RATE:
        clip = np.pad(clip, (0, SAMPLE_RATE - len(clip)))
    return np.ascontiguousarray(clip, dtype=np.float32)


def read_rir(path: str | os.PathLike) -> np.ndarray:
    """float32 [2, L]: a binaural RIR file's two channels as stored (the rate is ignored); one second of zeros for an
    unreadable or empty file (SoundSpaces' rule). A missing file raises ``FileNotFoundError`` naming it."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"the binaural RIR file {path} is missing; the SoundSpaces root needs binaural_rirs/ for every heard "
            f"(receiver, source, azimuth) (see https://github.com/facebookresearch/sound-spaces)"
        )
    try:
        data = np.asarray(scipy.io.wavfile.read(path)[1], dtype=np.float32)
    except ValueError as exc:
        warnings.warn(f"{path} is not readable ({exc}); it is heard as one second of silence", stacklevel=2)
        data = np.zeros((0, 2), dtype=np.float32)
    if data.size == 0:
        return np.zeros((2, SAMPLE_RATE), dtype=np.float32)
    if data.ndim != 2 or data.shape[1] != 2:
        raise FileFormatError(f"{path} holds samples of shape {data.shape}; a binaural RIR has two channels")
    return np.ascontiguousarray(data.T)


def fft_size(rir_length: int) -> int:
    """The power of two >= one second plus the RIR's length minus one."""
    return 1 << int(SAMPLE_RATE + rir_length - 2).bit_length()


def clip_window(clip: np.ndarray, second: int, n: int) -> np.ndarray:
    """float32 [n]: the clip's ``n`` samples that end where its second ``second`` ends, zeros before its start."""
    end = (second + 1) * SAMPLE_RATE
    window = np.zeros(n, dtype=np.float32)
    start = max(0, end - n)
    window[n - (end - start) :] = clip[start:end]
    return window


def heard_second(clip: np.ndarray, rir: np.ndarray, second: int) -> np.ndarray:
    """float32 [2, 16000]: second ``second`` of the full convolution of ``clip`` [T] with ``rir`` [2, L] (the maths of
    the sensor, unbatched and uncached)."""
    n = fft_size(rir.shape[1])
    spectrum = torch.fft.rfft(torch.from_numpy(rir), n=n) * torch.fft.rfft(
        torch.from_numpy(clip_window(clip, second, n)), n=n
    )
    return torch.fft.irfft(spectrum, n=n)[:, n - SAMPLE_RATE :].numpy()


class SoundSpacesAudioSensor(Sensor):
    """``audio`` float32 [2, 16000] heard on a SoundSpaces root, and the privileged ``drr`` [1] of the goal's RIR (0
    while silent); see the module docstring.

    Args:
        rir_cache_bytes: bound of the RIR spectrum cache (262 KB an entry for RIRs under 16,769 samples).
        clip_cache_bytes: bound of the clip-window spectrum cache.
    """

    fields = (
        Field(keys.AUDIO, (2, SAMPLE_RATE), np.float32),  # not clipped to [-1, 1]: SoundSpaces does not clip
        Field(keys.DRR, (1,), np.float32, low=0.0, high=1.0, privileged=True),
    )

    def __init__(self, *, rir_cache_bytes: int = 128 << 20, clip_cache_bytes: int = 32 << 20):
        self.rir_spectra = SpectrumCache(rir_cache_bytes)
        self.clip_spectra = SpectrumCache(clip_cache_bytes)
        self._clips: dict[Path, np.ndarray] = {}

    def clip(self, path: Path) -> np.ndarray:
        if path not in self._clips:
            self._clips[path] = load_clip(path)
        return self._clips[path]

    def _rir(self, path: Path) -> tuple[torch.Tensor, int, float]:
        """(complex64 [2, n/2+1] spectrum, n, DRR) of a RIR file, read on first use."""
        hit = self.rir_spectra.get(path)
        if hit is None:
            rir = read_rir(path)
            n = fft_size(rir.shape[1])
            hit = (torch.fft.rfft(torch.from_numpy(rir), n=n), n, drr(rir, SAMPLE_RATE))
            self.rir_spectra.put(path, hit, nbytes=2 * (n // 2 + 1) * 8)
        return hit

    def _window(self, path: Path, t: int, n: int) -> torch.Tensor:
        """complex64 [n/2+1]: the spectrum of the clip's window heard at step ``t``."""
        clip = self.clip(path)
        second = t % (len(clip) // SAMPLE_RATE)
        key = (path, second, n)
        hit = self.clip_spectra.get(key)
        if hit is None:
            hit = torch.fft.rfft(torch.from_numpy(clip_window(clip, second, n)), n=n)
            self.clip_spectra.put(key, hit, nbytes=(n // 2 + 1) * 8)
        return hit

    def sources(self, task, row: int) -> list[tuple[Path, int]]:
        """(clip file, source node id) of each source the agent in ``row`` hears: the goal, then any distractor."""
        scene, episode = task.house(row), task.episodes[row]
        out = [(scene.layout.sound_file(episode.sound_id), int(scene.node_ids[episode.goal_object]))]
        if episode.distractor_sound_id is not None:
            out.append((scene.layout.distractor_file(episode.distractor_sound_id), episode.distractor_node_id))
        return out

    def render_many(self, requests: list[tuple]) -> tuple[np.ndarray, np.ndarray]:
        """What receivers hear: ``requests`` are ``(scene, node, heading, sources, t)`` with ``sources`` the
        (clip file, source node id) pairs of :meth:`sources` and ``t`` the step (the clip's second ``t`` mod its
        length). Returns audio float32 [R, 2, 16000] and the first source's RIR DRR float32 [R]; one inverse FFT
        call per FFT size."""
        audio = np.zeros((len(requests), 2, SAMPLE_RATE), dtype=np.float32)
        ratio = np.zeros(len(requests), dtype=np.float32)
        groups: dict[int, list[tuple[int, torch.Tensor]]] = {}  # FFT size -> (output row, product spectrum)
        for i, (scene, node, heading, sources, t) in enumerate(requests):
            receiver, azimuth = int(scene.node_ids[node]), int(rir_azimuth(heading))
            for k, (clip, source) in enumerate(sources):
                spectrum, n, rir_drr = self._rir(scene.layout.rir_file(scene.house_id, azimuth, receiver, source))
                if k == 0:
                    ratio[i] = rir_drr
                groups.setdefault(n, []).append((i, spectrum * self._window(clip, int(t), n)))
        for n, products in groups.items():
            heard = torch.fft.irfft(torch.stack([p for _, p in products]), n=n)[..., n - SAMPLE_RATE :].numpy()
            for (i, _), second in zip(products, heard):
                audio[i] += second
        return audio, ratio

    def observe(self, task, rows):
        rows = np.asarray(rows)
        audio = np.zeros((len(rows), 2, SAMPLE_RATE), dtype=np.float32)
        ratio = np.zeros((len(rows), 1), dtype=np.float32)
        # SoundSpaces: silent once the step count exceeds the duration
        sounding = [i for i, row in enumerate(rows.tolist()) if task.t[row] <= task.duration[row]]
        if sounding:
            requests = [
                (
                    task.house(row),
                    int(task.node[row]),
                    int(task.heading[row]),
                    self.sources(task, row),
                    int(task.t[row]),
                )
                for row in rows[sounding].tolist()
            ]
            audio[sounding], ratio[sounding, 0] = self.render_many(requests)
        return {keys.AUDIO: audio, keys.DRR: ratio}
