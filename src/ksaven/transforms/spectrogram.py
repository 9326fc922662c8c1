"""``BinauralSpectrogram``: binaural audio to log-mel + GCC-PHAT features, as a TorchRL transform.

``audio [..., 2, 16000] -> spectrogram [..., 3, 65, 26]`` (log-mel left, log-mel right, GCC-PHAT) and
``silent [..., 1]``. The maths and its conventions live in :mod:`ksaven.transforms.functional`; this class
holds the window and mel matrix as buffers and states the keys and specs. It imports nothing from
``ksaven.envs``, so other projects can put it on their own envs.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs.transforms import Transform

from ksaven import keys
from ksaven.transforms.arguments import key_list
from ksaven.transforms.functional import (
    binaural_spectrogram,
    mel_filterbank,
    spectrogram_shape,
    stft_window,
)


class BinauralSpectrogram(Transform):
    """Write the binaural spectrogram of ``in_keys[0]`` and whether that sound is silent.

    Channels: log-mel of the left ear, log-mel of the right ear (``log1p(mel power / power_floor)``, 0 for silence), and
    GCC-PHAT between the ears (row ``i`` = lag ``i - max_lag`` samples; a positive lag means the sound
    reached the LEFT ear first; 0 for silence). ``silent`` is True where the waveform is all zeros. Both
    outputs are written after reset (for the reset rows only, on a partial reset) and after every step.
    The raw audio stays; compose ``ExcludeTransform(keys.AUDIO)`` after this transform to drop it.

    The Hann window and mel matrix are non-persistent buffers: ``.to(device)`` moves them, and they are
    rebuilt from the constructor arguments rather than saved in a ``state_dict``.

    Args:
        in_keys: ``[audio]``, binaural audio float [..., 2, num_samples] (left, right), in [-1, 1]
            (default ``keys.AUDIO``; nested keys allowed).
        out_keys: ``[spectrogram, silent]``: float32 [..., 3, n_mels, T'] (see ``spectrogram_shape``) and the
            silence flag, bool [..., 1] (default ``keys.SPECTROGRAM, keys.SILENT``).
        in_key, out_key, silent_key: single-key aliases of the above.
        sample_rate, num_samples, n_fft, hop_length, win_length, n_mels, time_pool, max_lag, power_floor: as in
            :func:`~ksaven.transforms.functional.binaural_spectrogram`; the defaults give [3, 65, 26].
        rows_per_block: sounds computed together (None: cache-sized blocks on CPU, all at once elsewhere).

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> t = BinauralSpectrogram()
        >>> td = t(TensorDict({keys.AUDIO: torch.randn(2, 4, 2, 16000) * 0.1}, batch_size=[2, 4]))
        >>> td[keys.SPECTROGRAM].shape, td[keys.SILENT].shape, td[keys.SILENT].any().item()
        (torch.Size([2, 4, 3, 65, 26]), torch.Size([2, 4, 1]), False)
    """

    def __init__(
        self,
        in_keys: NestedKey | Sequence[NestedKey] | None = None,
        out_keys: Sequence[NestedKey] | None = None,
        *,
        in_key: NestedKey | None = None,
        out_key: NestedKey | None = None,
        silent_key: NestedKey | None = None,
        sample_rate: int = 16000,
        num_samples: int = 16000,
        n_fft: int = 512,
        hop_length: int = 160,
        win_length: int = 400,
        n_mels: int = 65,
        time_pool: int = 4,
        max_lag: int = 32,
        power_floor: float | None = None,
        rows_per_block: int | None = None,
    ):
        name = type(self).__name__
        super().__init__(
            in_keys=key_list(name, "in_keys", in_keys, [in_key], [keys.AUDIO]),
            out_keys=key_list(name, "out_keys", out_keys, [out_key, silent_key], [keys.SPECTROGRAM, keys.SILENT]),
        )
        self.shape = spectrogram_shape(
            num_samples=num_samples, hop_length=hop_length, n_mels=n_mels, time_pool=time_pool, max_lag=max_lag
        )
        self.params = dict(
            sample_rate=sample_rate,
            num_samples=num_samples,
            n_fft=n_fft,
            hop_length=hop_length,
            win_length=win_length,
            n_mels=n_mels,
            time_pool=time_pool,
            max_lag=max_lag,
            power_floor=power_floor,
            rows_per_block=rows_per_block,
        )
        self.register_buffer("window", stft_window(win_length, n_fft), persistent=False)
        self.register_buffer("mel_fbanks", mel_filterbank(sample_rate, n_fft, n_mels), persistent=False)

    def _apply_transform(self, audio: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        # Buffers follow the audio, so a transform left on CPU still works on a CUDA env's data.
        return binaural_spectrogram(
            audio,
            window=self.window.to(audio.device),
            mel_fbanks=self.mel_fbanks.to(audio.device),
            **self.params,
        )

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        audio = next_tensordict.get(self.in_keys[0], None)
        if audio is None:
            if self.missing_tolerance:
                return next_tensordict
            raise KeyError(
                f"{type(self).__name__}: no {self.in_keys[0]!r} in the tensordict (keys: "
                f"{sorted(map(str, next_tensordict.keys(True, True)))}); add an audio sensor or pass in_keys="
            )
        spectrogram, silent = self._apply_transform(audio)
        next_tensordict.set(self.out_keys[0], spectrogram)
        next_tensordict.set(self.out_keys[1], silent)
        return next_tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get(keys.RESET, None)
        audio = tensordict_reset.get(self.in_keys[0], None)
        if mask is None or audio is None or mask.all():
            return self._call(tensordict_reset)
        # A partial reset: EnvBase keeps the old values of the rows not reset, so only reset rows are computed
        # (the others are left zero here and never reach the caller).
        rows = mask.reshape(audio.shape[:-2])
        spectrogram, silent = self._apply_transform(audio[rows])
        spectrogram = spectrogram.new_zeros((*audio.shape[:-2], *self.shape)).index_put_((rows,), spectrogram)
        silent = silent.new_zeros((*audio.shape[:-2], 1)).index_put_((rows,), silent)
        tensordict_reset.set(self.out_keys[0], spectrogram)
        tensordict_reset.set(self.out_keys[1], silent)
        return tensordict_reset

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        source = observation_spec[self.in_keys[0]]
        expected = (2, self.params["num_samples"])
        if tuple(source.shape[-2:]) != expected:
            raise ValueError(
                f"{self.in_keys[0]!r} has spec shape {list(source.shape)}; {type(self).__name__} expects "
                f"[..., {expected[0]}, {expected[1]}] (left and right ear); pass num_samples= to match the sensor"
            )
        batch = source.shape[:-2]
        observation_spec[self.out_keys[0]] = Unbounded(
            shape=(*batch, *self.shape), dtype=torch.float32, device=source.device
        )
        observation_spec[self.out_keys[1]] = Categorical(2, shape=(*batch, 1), dtype=torch.bool, device=source.device)
        return observation_spec

    def __repr__(self) -> str:
        return f"{type(self).__name__}(in_keys={self.in_keys}, out_keys={self.out_keys}, shape={list(self.shape)})"
