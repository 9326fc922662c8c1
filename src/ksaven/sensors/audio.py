"""``AudioSensor``: what the agent hears each step, and the privileged DRR.

``audio`` float32 [2, 16000] is one second of binaural sound at 16 kHz (left ear first): the clip's
current second — ``offset + t``, looping — convolved with the current binaural impulse response from the
goal object to the agent's head (``ksaven.sensors.acoustics``). It is computed afresh every step from
where the agent stands now (the reference code replayed cached audio when an agent came back to a place;
here only the impulse responses are cached, never the audio). The convolution runs over the clip's
previous and current second (overlap-save), so reverberation carries over from one second to the next as
it would in a room where the source has been sounding. Once the episode's sound duration has passed,
the audio is exactly zero.

``drr`` float32 [1] (privileged): the direct-to-reverberant ratio of the current impulse response, 0 while
the source is silent.

The convolution is a product of spectra with ``torch.fft`` at a power-of-two size (32768 >= 16000 + 8191),
batched over the rows that sound. Impulse-response spectra are cached per (house, object, node, heading
parity) in a least-recently-used cache bounded in bytes; clip-window spectra likewise.

Examples:
    >>> from ksaven.envs import SemanticAudioVisualNavEnv
    >>> from ksaven.sensors import AudioSensor, default_sensors
    >>> from ksaven.world import World
    >>> env = SemanticAudioVisualNavEnv(2, world=World(num_houses=6, cache_dir=None))
    >>> env.reset()["audio"].shape
    torch.Size([2, 2, 16000])
"""

from __future__ import annotations

import numpy as np
import torch

from ksaven import keys
from ksaven.sensors.acoustics import RIR_LENGTH, SAMPLE_RATE, AcousticModel, SpectrumCache, drr
from ksaven.sensors.base import Field, Sensor
from ksaven.sensors.sounds import SoundLibrary, SoundSource

FFT_SIZE = 32768  # a power of two >= SAMPLE_RATE + RIR_LENGTH - 1
_BINS = FFT_SIZE // 2 + 1


class AudioSensor(Sensor):
    """One second of binaural audio per step, and the privileged DRR.

    Args:
        sounds: where clips come from; the procedural :class:`~ksaven.sensors.sounds.SoundLibrary` if None
            (or a user's folder of WAV files, ``ksaven.sensors.sounds.load_clip_folder``).
        rir_cache_bytes: bound of the impulse-response spectrum cache (262 KB an entry).
        clip_cache_bytes: bound of the clip-window spectrum cache (131 KB an entry).
        seed: seeds the reverberant tails (with each house's own seed).
    """

    fields = (
        Field(keys.AUDIO, (2, SAMPLE_RATE), np.float32),
        Field(keys.DRR, (1,), np.float32, low=0.0, high=1.0, privileged=True),
    )

    def __init__(
        self,
        sounds: SoundSource | None = None,
        *,
        rir_cache_bytes: int = 128 << 20,
        clip_cache_bytes: int = 32 << 20,
        seed: int = 0,
    ):
        self.sounds = SoundLibrary() if sounds is None else sounds
        self.seed = int(seed)
        self._models: dict[int, AcousticModel] = {}
        self._periods: dict[tuple[str, int], int] = {}
        self.rir_spectra = SpectrumCache(rir_cache_bytes)
        self.clip_spectra = SpectrumCache(clip_cache_bytes)

    def _rir_spectrum(self, house_index: int, house, obj: int, node: int, parity: int) -> tuple[torch.Tensor, float]:
        """complex64 [2, F] spectrum of the response at heading ``parity`` (0 or 1), and its DRR."""
        key = (house_index, obj, node, parity)
        hit = self.rir_spectra.get(key)
        if hit is None:
            if house_index not in self._models:
                self._models[house_index] = AcousticModel(house, seed=self.seed)
            rir = self._models[house_index].rir(obj, node, parity)
            hit = (torch.fft.rfft(torch.from_numpy(rir), n=FFT_SIZE), drr(rir))
            self.rir_spectra.put(key, hit, nbytes=2 * _BINS * 8)
        return hit

    def _clip_spectrum(self, category: str, clip: int, second: int) -> torch.Tensor:
        """complex64 [F]: spectrum of the clip's samples from RIR_LENGTH - 1 before ``second`` to its end."""
        period = self._periods.get((category, clip))
        if period is None:
            period = self._periods[category, clip] = self.sounds.clip_seconds(category, clip)
        key = (category, clip, second % period)
        hit = self.clip_spectra.get(key)
        if hit is None:
            before = self.sounds.second(category, clip, (second - 1) % period)[SAMPLE_RATE - (RIR_LENGTH - 1) :]
            window = np.concatenate([before, self.sounds.second(category, clip, second % period)])
            hit = torch.fft.rfft(torch.from_numpy(np.ascontiguousarray(window, dtype=np.float32)), n=FFT_SIZE)
            self.clip_spectra.put(key, hit, nbytes=_BINS * 8)
        return hit

    def render(self, house_index: int, house, obj: int, node: int, heading: int, category: str, clip: int, second: int):
        """One second of what a receiver at (``node``, ``heading``) hears of ``category``'s clip ``clip`` at
        ``second`` sounding from object ``obj``: (audio float32 [2, 16000], DRR). For data sets; the sensor
        computes the same thing, batched."""
        spectrum, ratio = self._rir_spectrum(house_index, house, obj, node, heading % 2)
        y = torch.fft.irfft(spectrum * self._clip_spectrum(category, clip, second), n=FFT_SIZE)
        y = y[:, RIR_LENGTH - 1 : RIR_LENGTH - 1 + SAMPLE_RATE]
        return (y.flip(0) if heading >= 2 else y).numpy(), ratio

    def observe(self, task, rows):
        rows = np.asarray(rows)
        audio = np.zeros((len(rows), 2, SAMPLE_RATE), dtype=np.float32)
        ratio = np.zeros((len(rows), 1), dtype=np.float32)
        sounding = np.nonzero(task.sound_on(rows))[0]
        if len(sounding):
            product = torch.empty(len(sounding), 2, _BINS, dtype=torch.complex64)
            for j, i in enumerate(sounding):
                row = int(rows[i])
                episode = task.episodes[row]
                spectrum, ratio[i, 0] = self._rir_spectrum(
                    int(task.house_index[row]), task.house(row), episode.goal_object, int(task.node[row]),
                    int(task.heading[row]) % 2,
                )
                window = self._clip_spectrum(episode.object_category, episode.clip, episode.offset + int(task.t[row]))
                # headings 2 and 3 hear headings 0 and 1 with the ears swapped
                torch.mul(spectrum.flip(0) if task.heading[row] >= 2 else spectrum, window, out=product[j])
            y = torch.fft.irfft(product, n=FFT_SIZE)
            audio[sounding] = y[..., RIR_LENGTH - 1 : RIR_LENGTH - 1 + SAMPLE_RATE].numpy()
        return {keys.AUDIO: audio, keys.DRR: ratio}
