"""``AudioSensor``: what the agent hears each step, and the privileged DRR.

``audio`` float32 [2, 16000] is one second of binaural sound at 16 kHz (left ear first): the clip's
current second — ``offset + t``, looping — convolved with the current binaural impulse response from the
goal object to the agent's head (``ksaven.sensors.acoustics``). It is computed afresh every step from
where the agent stands now (the reference code replayed cached audio when an agent came back to a place;
here only the impulse responses are cached, never the audio). The convolution runs over the clip's
previous and current second (overlap-save), so reverberation carries over from one second to the next as
it would in a room where the source has been sounding. Samples are clipped to [-1, 1], as a recorder
saturates, so the audio stays in the range the spectrogram expects. Once the episode's sound duration has
passed, the audio is exactly zero.

``drr`` float32 [1] (privileged): the direct-to-reverberant ratio of the current impulse response, 0 while
the source is silent.

The convolution is a product of spectra with ``torch.fft`` at 24576 = 3 * 2^13 points (>= 16000 + 8191),
batched over the rows that sound: MKL's mixed-radix transform at that size took 20-25% less time than at the
next power of two, 32768 (2-core Xeon VM, batches of 4 and 10 rows), and its spectra take 25% less memory.
Impulse-response spectra are cached per (house, object, node, heading parity) in a least-recently-used cache
bounded in bytes; clip-window spectra likewise. A step's misses are transformed together, in one FFT call
(see ``AudioSensor._spectra``).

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

FFT_SIZE = 24576  # 3 * 2^13 >= SAMPLE_RATE + RIR_LENGTH - 1 (see the module docstring)
_BINS = FFT_SIZE // 2 + 1


def _even(rows: int) -> int:
    """``rows`` rounded up to an even count. MKL transforms the odd last row of a batch on another code path,
    whose rounding differs; with an even count each row's transform is the same bits whatever else is in the
    call, so the audio does not depend on which spectra the caches held (and a resumed run hears what the
    uninterrupted one heard)."""
    return rows + rows % 2


class AudioSensor(Sensor):
    """One second of binaural audio per step, and the privileged DRR.

    Args:
        sounds: where clips come from; the procedural :class:`~ksaven.sensors.sounds.SoundLibrary` if None
            (or a user's folder of WAV files, ``ksaven.sensors.sounds.load_clip_folder``).
        rir_cache_bytes: bound of the impulse-response spectrum cache (197 KB an entry).
        clip_cache_bytes: bound of the clip-window spectrum cache (98 KB an entry).
        seed: seeds the reverberant tails (with each house's own seed).
    """

    fields = (
        Field(keys.AUDIO, (2, SAMPLE_RATE), np.float32, low=-1.0, high=1.0),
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

    def _spectra(self, rirs: list[tuple], clips: list[tuple]) -> tuple[list[tuple[torch.Tensor, float]], list]:
        """Cached spectra, the missing ones computed together.

        ``rirs``: (house_index, house, obj, node, parity) requests -> (complex64 [2, F] spectrum of the response
        at heading ``parity`` (0 or 1), its DRR); ``clips``: (category, clip, second) requests -> complex64 [F]
        spectrum of the clip's samples from RIR_LENGTH - 1 before ``second`` to its end.

        Every miss of a step goes through ONE ``torch.fft.rfft`` call: on CPU (MKL) a 24576-point transform
        costs ~430 µs of set-up per call and ~35 µs per extra row (2-core Xeon), so one call per miss was most
        of the sensor's time.
        """
        rir_out: list = [None] * len(rirs)
        clip_out: list = [None] * len(clips)
        rir_missing: dict[tuple, list[int]] = {}
        clip_missing: dict[tuple, list[int]] = {}
        houses = {}
        for i, (house_index, house, obj, node, parity) in enumerate(rirs):
            key = (house_index, obj, node, parity)
            if key in rir_missing or (hit := self.rir_spectra.get(key)) is None:
                rir_missing.setdefault(key, []).append(i)
                houses[house_index] = house
            else:
                rir_out[i] = hit
        for i, (category, clip, second) in enumerate(clips):
            period = self._periods.get((category, clip))
            if period is None:
                period = self._periods[category, clip] = self.sounds.clip_seconds(category, clip)
            key = (category, clip, second % period)
            if key in clip_missing or (hit := self.clip_spectra.get(key)) is None:
                clip_missing.setdefault(key, []).append(i)
            else:
                clip_out[i] = hit
        if not rir_missing and not clip_missing:
            return rir_out, clip_out
        window_length = SAMPLE_RATE + RIR_LENGTH - 1
        signals = np.zeros((_even(2 * len(rir_missing) + len(clip_missing)), window_length), dtype=np.float32)
        ratios = []
        for j, (house_index, obj, node, parity) in enumerate(rir_missing):
            if house_index not in self._models:
                self._models[house_index] = AcousticModel(houses[house_index], seed=self.seed)
            rir = self._models[house_index].rir(obj, node, parity)
            signals[2 * j : 2 * j + 2, :RIR_LENGTH] = rir
            ratios.append(drr(rir))
        offset = 2 * len(rir_missing)
        for j, (category, clip, second) in enumerate(clip_missing):
            period = self._periods[category, clip]
            signals[offset + j, : RIR_LENGTH - 1] = self.sounds.second(category, clip, (second - 1) % period)[
                SAMPLE_RATE - (RIR_LENGTH - 1) :
            ]
            signals[offset + j, RIR_LENGTH - 1 :] = self.sounds.second(category, clip, second)
        spectra = torch.fft.rfft(torch.from_numpy(signals), n=FFT_SIZE)
        for j, (key, requests) in enumerate(rir_missing.items()):
            hit = (spectra[2 * j : 2 * j + 2].clone(), ratios[j])  # a copy: a cached view would pin the batch
            self.rir_spectra.put(key, hit, nbytes=2 * _BINS * 8)
            for i in requests:
                rir_out[i] = hit
        for j, (key, requests) in enumerate(clip_missing.items()):
            hit = spectra[offset + j].clone()
            self.clip_spectra.put(key, hit, nbytes=_BINS * 8)
            for i in requests:
                clip_out[i] = hit
        return rir_out, clip_out

    def render(self, house_index: int, house, obj: int, node: int, heading: int, category: str, clip: int, second: int):
        """One second of what a receiver at (``node``, ``heading``) hears of ``category``'s clip ``clip`` at
        ``second`` sounding from object ``obj``: (audio float32 [2, 16000], DRR). For data sets; the sensor
        computes the same thing, batched (:meth:`render_many`)."""
        audio, ratio = self.render_many([(house_index, house, obj, node, heading, category, clip, second)])
        return audio[0], float(ratio[0])

    def render_many(self, requests: list[tuple]) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`render` for many receivers at once: ``requests`` are its arguments, a tuple each.

        Returns:
            audio: float32 [len(requests), 2, 16000], in [-1, 1]; ratio: float32 [len(requests)], the DRRs.

        One inverse FFT call for the batch and one forward call for its cache misses: a 24576-point
        transform per call costs far more than one more row (see :meth:`_spectra`).
        """
        if not requests:  # MKL refuses an empty transform
            return np.zeros((0, 2, SAMPLE_RATE), dtype=np.float32), np.zeros(0, dtype=np.float32)
        rirs, windows = self._spectra(
            [(index, house, obj, node, heading % 2) for index, house, obj, node, heading, *_ in requests],
            [(category, clip, second) for *_, category, clip, second in requests],
        )
        product = torch.empty(len(requests), 2, _BINS, dtype=torch.complex64)  # 2 rows each: an even count
        for j, ((spectrum, _), window) in enumerate(zip(rirs, windows)):
            torch.mul(spectrum, window, out=product[j])
        y = torch.fft.irfft(product, n=FFT_SIZE)
        # headings 2 and 3 hear headings 0 and 1 with the ears swapped
        ears = torch.tensor([[1, 0] if request[4] >= 2 else [0, 1] for request in requests]).reshape(-1, 2)
        heard = y[torch.arange(len(requests))[:, None], ears, RIR_LENGTH - 1 : RIR_LENGTH - 1 + SAMPLE_RATE]
        return heard.clamp_(-1.0, 1.0).numpy(), np.array([ratio for _, ratio in rirs], dtype=np.float32)

    def observe(self, task, rows):
        rows = np.asarray(rows)
        audio = np.zeros((len(rows), 2, SAMPLE_RATE), dtype=np.float32)
        ratio = np.zeros((len(rows), 1), dtype=np.float32)
        sounding = np.nonzero(task.sound_on(rows))[0]
        if len(sounding):
            requests = []
            for row in rows[sounding]:
                row = int(row)
                episode = task.episodes[row]
                requests.append(
                    (
                        int(task.house_index[row]),
                        task.house(row),
                        episode.goal_object,
                        int(task.node[row]),
                        int(task.heading[row]),
                        episode.object_category,
                        episode.clip,
                        episode.offset + int(task.t[row]),
                    )
                )
            audio[sounding], ratio[sounding, 0] = self.render_many(requests)
        return {keys.AUDIO: audio, keys.DRR: ratio}
