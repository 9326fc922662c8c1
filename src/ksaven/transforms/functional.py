"""Binaural hearing features as pure tensor maths: one STFT per ear, shared by log-mel and GCC-PHAT.

``binaural_spectrogram`` turns 1 s of binaural sound ``audio [..., 2, 16000]`` into
``spectrogram [..., 3, 65, 26]`` (log-mel left, log-mel right, GCC-PHAT) and ``silent [..., 1]``. The
steps are separate functions so that they can be tested and reused on plain tensors:

``stft_pair`` (one STFT per ear) -> ``power_spectrum`` -> ``log_mel`` (per ear) and ``gcc_phat`` (between
the ears), both mean-pooled over ``time_pool`` frames in ceil mode (the last group may be shorter).

Conventions, the same in every function here:

- log-mel is ``log1p(mel power / power_floor)``: silence gives exactly 0, louder sound larger values, and
  everything well above the floor is compressed logarithmically. SAVi applies a bare ``log1p``; on
  ksaven's scale (clips at RMS 0.05, then tens of dB of room attenuation, so mel powers of 1e-6..1) a bare
  ``log1p`` is nearly linear and level swamps spectral shape — a nearest-centroid check of sound
  categories across houses scored 25% with it and 89% with the floor of :data:`POWER_FLOOR`.
- GCC-PHAT row ``i`` is lag ``i - max_lag`` samples; a POSITIVE lag means the sound reached the LEFT ear
  first (the right ear hears the same sound ``lag`` samples later). A pure delay of ``d`` samples gives a
  peak of about 1 at lag ``d``.
- The phase transform is guarded, ``C / sqrt(|C|^2 + eps)``: a frame where either ear is silent contributes
  0, so all-zero audio gives an all-zero spectrogram (every channel 0, never NaN or inf).
- Audio is expected in [-1, 1]; the spectrogram is float32; every function is batched over any leading dims.

The maths is linear after the two non-linear steps (the power and the phase transform), so pooling is done
before the mel matrix and before the inverse FFT: the same numbers, four times less work. Silent rows
(all-zero audio, most steps of an episode once its sound has stopped) are not computed at all: their
spectrogram is zeros by the conventions above.
"""

from __future__ import annotations

import math

import torch
import torchaudio

#: Guards the phase transform's normalisation ``C / sqrt(|C|^2 + eps)``; ``|C|^2`` reaches ~1e8 for a
#: full-scale tone and is still ~1e-16 for a tone of amplitude 1e-6.
PHAT_EPS = 1e-20
POWER_FLOOR = 1e-8  # mel power at which log-mel reaches log(2); see the module docstring
#: Rows (sound pairs) per block on CPU: a block's STFT intermediates (~0.4 MB a row) stay in the CPU cache,
#: about 1.8x faster than the whole batch of 32 at once on one thread (measured on a 2-core Xeon VM).
CPU_ROWS_PER_BLOCK = 4
#: ... unless a call has at most this many sounding rows (an env step's usual few: 16% of 32 rows sound), which
#: go in one block: a block costs ~210 µs of fixed work besides ~340 µs a row (2-core Xeon VM, one thread).
CPU_SINGLE_BLOCK_ROWS = 8


def spectrogram_shape(
    *,
    num_samples: int = 16000,
    hop_length: int = 160,
    n_mels: int = 65,
    time_pool: int = 4,
    max_lag: int = 32,
) -> tuple[int, int, int]:
    """The per-sound shape ``(3, n_mels, pooled frames)`` of :func:`binaural_spectrogram`'s output.

    The STFT is centred (``torch.stft(center=True)``), so it has ``1 + num_samples // hop_length`` frames;
    pooling ``time_pool`` of them in ceil mode keeps ``ceil(frames / time_pool)``.

    Args:
        num_samples: samples per ear.
        hop_length: STFT hop, in samples.
        n_mels: mel bands; must equal ``2 * max_lag + 1`` so the three channels stack.
        time_pool: frames averaged into one output column.
        max_lag: largest GCC-PHAT lag kept, in samples.

    Examples:
        >>> spectrogram_shape()
        (3, 65, 26)
        >>> spectrogram_shape(num_samples=8000, n_mels=33, max_lag=16)
        (3, 33, 13)
    """
    for name, value in (("num_samples", num_samples), ("hop_length", hop_length), ("time_pool", time_pool)):
        if value < 1:
            raise ValueError(f"{name}={value} must be a positive number of samples/frames")
    if max_lag < 0:
        raise ValueError(f"max_lag={max_lag} must be >= 0")
    if n_mels != 2 * max_lag + 1:
        raise ValueError(
            f"n_mels={n_mels} must equal 2 * max_lag + 1 = {2 * max_lag + 1} (max_lag={max_lag}) so the log-mel "
            f"and GCC-PHAT channels have the same height; pass n_mels={2 * max_lag + 1} or max_lag=(n_mels - 1) / 2"
        )
    num_frames = 1 + num_samples // hop_length
    return (3, n_mels, math.ceil(num_frames / time_pool))


def stft_window(win_length: int = 400, n_fft: int = 512, *, device: torch.device | str | None = None) -> torch.Tensor:
    """A periodic Hann window of ``win_length`` samples, zero-padded on both sides to ``n_fft`` (as
    ``torch.stft`` centres a short window).

    Args:
        win_length: samples under the window (400 = 25 ms at 16 kHz).
        n_fft: FFT size (a power of two is fastest).
        device: where the window lives.

    Returns:
        window: float32 [n_fft].

    Examples:
        >>> w = stft_window()
        >>> w.shape, w[:56].abs().max().item(), round(w.max().item(), 3)
        (torch.Size([512]), 0.0, 1.0)
    """
    if not 0 < win_length <= n_fft:
        raise ValueError(f"win_length={win_length} must be in 1..n_fft={n_fft}; lower win_length or raise n_fft")
    left = (n_fft - win_length) // 2
    window = torch.zeros(n_fft, device=device)
    window[left : left + win_length] = torch.hann_window(win_length, device=device)
    return window


def mel_filterbank(
    sample_rate: int = 16000, n_fft: int = 512, n_mels: int = 65, *, device: torch.device | str | None = None
) -> torch.Tensor:
    """Triangular HTK mel filters from 0 Hz to Nyquist (``torchaudio.functional.melscale_fbanks``, no norm).

    Args:
        sample_rate: in Hz.
        n_fft: FFT size; the filters act on its ``n_fft // 2 + 1`` bins.
        n_mels: number of mel bands.
        device: where the matrix lives.

    Returns:
        mel_fbanks: float32 [n_fft // 2 + 1, n_mels]; ``power [..., F] @ mel_fbanks`` gives mel power.

    Examples:
        >>> mel_filterbank().shape
        torch.Size([257, 65])
    """
    fbanks = torchaudio.functional.melscale_fbanks(
        n_freqs=n_fft // 2 + 1, f_min=0.0, f_max=sample_rate / 2, n_mels=n_mels, sample_rate=sample_rate
    )
    return fbanks.to(device=device, dtype=torch.float32)


def stft_pair(audio: torch.Tensor, window: torch.Tensor, hop_length: int = 160) -> torch.Tensor:
    """One centred STFT per ear, frames first: ``torch.stft`` (``center=True``, zero padding) over every sound
    of the batch, with the frame axis before the frequency axis.

    Args:
        audio: float [..., 2, S]: left ear then right ear.
        window: float [n_fft] (see :func:`stft_window`); its length is the FFT size.
        hop_length: samples between frames.

    Returns:
        stft: complex64 [..., 2, 1 + S // hop_length, n_fft // 2 + 1].

    Examples:
        >>> stft_pair(torch.zeros(4, 2, 16000), stft_window()).shape
        torch.Size([4, 2, 101, 257])
    """
    n_fft = window.shape[-1]
    batch = audio.shape[:-1]
    stft = torch.stft(
        audio.reshape(-1, audio.shape[-1]),
        n_fft,
        hop_length,
        window=window,
        center=True,
        pad_mode="constant",
        return_complex=True,
    )
    return stft.reshape(*batch, *stft.shape[-2:]).transpose(-1, -2)


def power_spectrum(stft: torch.Tensor) -> torch.Tensor:
    """``|X|^2`` of a complex STFT, without the slow complex ``abs``.

    Args:
        stft: complex [..., T, F].

    Returns:
        power: real [..., T, F].

    Examples:
        >>> power_spectrum(torch.tensor([3 + 4j])).item()
        25.0
    """
    squares = torch.view_as_real(stft).square()  # contiguous; .real / .imag are strided and 2x slower here
    return squares[..., 0] + squares[..., 1]


def mean_pool_frames(x: torch.Tensor, time_pool: int) -> torch.Tensor:
    """Mean over groups of ``time_pool`` consecutive frames (dim -2), in ceil mode: a shorter last group is
    averaged over the frames it has (like ``avg_pool1d(ceil_mode=True)``).

    Args:
        x: [..., T, D] (real or complex).
        time_pool: frames per group.

    Returns:
        pooled: [..., ceil(T / time_pool), D].

    Examples:
        >>> mean_pool_frames(torch.arange(5.0).reshape(5, 1), 2).flatten().tolist()
        [0.5, 2.5, 4.0]
    """
    if x.is_complex():  # pooled as interleaved reals: complex reductions are slower
        pooled = mean_pool_frames(torch.view_as_real(x).flatten(-2), time_pool)
        return torch.view_as_complex(pooled.contiguous().unflatten(-1, (-1, 2)))
    # avg_pool1d in ceil mode averages a shorter last group over the frames it has; on the transposed view it
    # is about twice as fast here as summing groups and concatenating the last one.
    pooled = torch.nn.functional.avg_pool1d(x.reshape(-1, *x.shape[-2:]).transpose(-1, -2), time_pool, ceil_mode=True)
    return pooled.transpose(-1, -2).reshape(*x.shape[:-2], pooled.shape[-1], x.shape[-1])


def log_mel(
    power: torch.Tensor, mel_fbanks: torch.Tensor, time_pool: int = 4, power_floor: float | None = None
) -> torch.Tensor:
    """``log1p(mel power / power_floor)``, mean-pooled over ``time_pool`` frames; bands first, time last.

    Args:
        power: float [..., T, F] (see :func:`power_spectrum`).
        mel_fbanks: float [F, n_mels] (see :func:`mel_filterbank`).
        time_pool: frames per output column (ceil mode).

    Returns:
        log_mel: float [..., n_mels, ceil(T / time_pool)], >= 0, exactly 0 for silence.

    Examples:
        >>> log_mel(torch.zeros(2, 101, 257), mel_filterbank()).shape
        torch.Size([2, 65, 26])
    """
    mel_power = mean_pool_frames(power, time_pool) @ mel_fbanks
    return mel_power.div_(POWER_FLOOR if power_floor is None else power_floor).log1p_().transpose(-1, -2)


def gcc_phat(
    stft: torch.Tensor,
    power: torch.Tensor | None = None,
    *,
    max_lag: int = 32,
    time_pool: int = 4,
    eps: float = PHAT_EPS,
) -> torch.Tensor:
    """Generalised cross-correlation with phase transform between the ears, per frame, mean-pooled over
    ``time_pool`` frames: ``irfft(C / sqrt(|C|^2 + eps), n_fft)`` with ``C = X_R conj(X_L)``, at lags
    ``-max_lag..max_lag``.

    Row ``i`` is lag ``i - max_lag``; a positive lag means the sound reached the left ear first. Frames
    where either ear is silent are 0.

    Args:
        stft: complex [..., 2, T, F] from :func:`stft_pair` (left, right); ``n_fft = 2 * (F - 1)``.
        power: its :func:`power_spectrum`, [..., 2, T, F], when already computed (for the log-mel).
        max_lag: largest lag kept, in samples (< n_fft / 2).
        time_pool: frames per output column (ceil mode).
        eps: guards the normalisation.

    Returns:
        gcc: float [..., 2 * max_lag + 1, ceil(T / time_pool)], in [-1, 1].

    Examples:
        >>> left = torch.randn(16000)
        >>> right = torch.roll(left, 5)  # the right ear hears it 5 samples later
        >>> gcc = gcc_phat(stft_pair(torch.stack([left, right]), stft_window()))
        >>> gcc.shape, gcc.mean(-1).argmax().item() - 32
        (torch.Size([65, 26]), 5)
    """
    n_fft = 2 * (stft.shape[-1] - 1)
    if not 0 <= max_lag < n_fft // 2:
        raise ValueError(f"max_lag={max_lag} must be in 0..{n_fft // 2 - 1} for n_fft={n_fft}; lower max_lag")
    if power is None:
        power = power_spectrum(stft)
    left, right = stft.unbind(-3)
    squared_magnitude = power[..., 0, :, :] * power[..., 1, :, :]  # |X_R conj(X_L)|^2 = |X_L|^2 |X_R|^2
    # Multiplying by a real scale in place: complex division by a real tensor is ~5x slower.
    phat = (right * left.conj()).mul_(squared_magnitude.add_(eps).rsqrt_())
    correlation = torch.fft.irfft(mean_pool_frames(phat, time_pool), n=n_fft)  # [..., T', n_fft], lag 0 first
    lags = torch.cat([correlation[..., n_fft - max_lag :], correlation[..., : max_lag + 1]], dim=-1)
    return lags.transpose(-1, -2)


def is_silent(audio: torch.Tensor) -> torch.Tensor:
    """Whether each sound is all zeros (zero intensity in both ears).

    Args:
        audio: float [..., 2, S].

    Returns:
        silent: bool [..., 1].

    Examples:
        >>> is_silent(torch.stack([torch.zeros(2, 8), torch.full((2, 8), 1e-30)])).flatten().tolist()
        [True, False]
    """
    samples = audio.flatten(-2)  # min and max: faster than any() on floats, which casts to bool first
    return (samples.amax(dim=-1, keepdim=True) == 0) & (samples.amin(dim=-1, keepdim=True) == 0)


def check_audio_shape(audio: torch.Tensor, num_samples: int = 16000) -> None:
    """Raise a ValueError unless ``audio`` is ``[..., 2, num_samples]``.

    Args:
        audio: the tensor to check.
        num_samples: samples expected per ear.

    Examples:
        >>> check_audio_shape(torch.zeros(3, 2, 16000))
        >>> check_audio_shape(torch.zeros(3, 1, 16000))
        Traceback (most recent call last):
        ...
        ValueError: audio has shape [3, 1, 16000]; expected [..., 2, 16000] (left and right ear, 16000 samples each)...
    """
    if audio.ndim >= 2 and tuple(audio.shape[-2:]) == (2, num_samples):
        return
    expected = f"expected [..., 2, {num_samples}] (left and right ear, {num_samples} samples each)"
    if audio.ndim < 2 or audio.shape[-2] != 2:
        fix = "give binaural audio with the ears on dim -2 (stack a mono sound twice for no interaural cue)"
    else:
        fix = f"resample or crop the sound to {num_samples} samples, or pass num_samples={audio.shape[-1]}"
    raise ValueError(f"audio has shape {list(audio.shape)}; {expected}; {fix}")


def binaural_spectrogram(
    audio: torch.Tensor,
    *,
    sample_rate: int = 16000,
    num_samples: int = 16000,
    n_fft: int = 512,
    hop_length: int = 160,
    win_length: int = 400,
    n_mels: int = 65,
    time_pool: int = 4,
    max_lag: int = 32,
    power_floor: float | None = None,
    window: torch.Tensor | None = None,
    mel_fbanks: torch.Tensor | None = None,
    rows_per_block: int | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Log-mel (left, right) and GCC-PHAT channels from one shared STFT per ear, and the silence flag.

    Args:
        audio: float [..., 2, num_samples] (left ear, right ear), in [-1, 1].
        sample_rate: in Hz.
        num_samples: samples expected per ear.
        n_fft, hop_length, win_length: the STFT (512, 160, 400: 25 ms Hann windows every 10 ms at 16 kHz).
        n_mels: mel bands; must equal ``2 * max_lag + 1``.
        time_pool: frames averaged into one output column (ceil mode).
        max_lag: largest GCC-PHAT lag, in samples (32 covers any interaural delay at 16 kHz).
        power_floor: mel power mapped to log1p(1); :data:`POWER_FLOOR` when None.
        window: precomputed :func:`stft_window` ``[n_fft]`` (built here when None).
        mel_fbanks: precomputed :func:`mel_filterbank` ``[n_fft // 2 + 1, n_mels]`` (built here when None).
        rows_per_block: sounds computed together; None = :data:`CPU_ROWS_PER_BLOCK` on CPU (cache-sized
            blocks are faster there; up to :data:`CPU_SINGLE_BLOCK_ROWS` sounding rows go in one) and the whole
            batch on other devices.

    Returns:
        spectrogram: float32 [..., 3, n_mels, T'] with T' = ``spectrogram_shape(...)[-1]``: log-mel left,
            log-mel right, GCC-PHAT (row i = lag i - max_lag; positive = the left ear heard it first).
        silent: bool [..., 1], True where the audio is all zeros (its spectrogram is all zeros).

    Examples:
        >>> audio = torch.zeros(4, 2, 16000)
        >>> audio[0] = torch.sin(torch.arange(16000) * 2 * torch.pi * 440 / 16000)
        >>> spectrogram, silent = binaural_spectrogram(audio)
        >>> spectrogram.shape, silent.flatten().tolist()
        (torch.Size([4, 3, 65, 26]), [False, True, True, True])
        >>> spectrogram[1:].abs().max().item()
        0.0
    """
    shape = spectrogram_shape(
        num_samples=num_samples, hop_length=hop_length, n_mels=n_mels, time_pool=time_pool, max_lag=max_lag
    )
    check_audio_shape(audio, num_samples)
    if not audio.is_floating_point():
        raise ValueError(f"audio has dtype {audio.dtype}; expected floating point in [-1, 1] (convert int PCM first)")
    if window is None:
        window = stft_window(win_length, n_fft, device=audio.device)
    if mel_fbanks is None:
        mel_fbanks = mel_filterbank(sample_rate, n_fft, n_mels, device=audio.device)
    if window.shape != (n_fft,) or mel_fbanks.shape != (n_fft // 2 + 1, n_mels):
        raise ValueError(
            f"window {list(window.shape)} and mel_fbanks {list(mel_fbanks.shape)} do not match n_fft={n_fft}, "
            f"n_mels={n_mels}: expected [{n_fft}] and [{n_fft // 2 + 1}, {n_mels}]; build them with stft_window "
            f"and mel_filterbank from the same parameters"
        )
    if rows_per_block is not None and rows_per_block < 1:
        raise ValueError(f"rows_per_block={rows_per_block} must be >= 1, or None to choose by device")
    window, mel_fbanks = window.to(torch.float32), mel_fbanks.to(torch.float32)
    batch = audio.shape[:-2]
    rows = audio.reshape(-1, 2, num_samples).to(torch.float32)

    def features(block: torch.Tensor) -> torch.Tensor:
        stft = stft_pair(block, window, hop_length)
        power = power_spectrum(stft)
        mels = log_mel(power, mel_fbanks, time_pool, power_floor)  # [B, 2, n_mels, T']
        gcc = gcc_phat(stft, power, max_lag=max_lag, time_pool=time_pool)  # [B, 2 * max_lag + 1, T']
        return torch.cat([mels, gcc.unsqueeze(-3)], dim=-3)

    silent = is_silent(audio)
    spectrogram = rows.new_zeros((rows.shape[0], *shape))
    sounding = (~silent).reshape(-1).nonzero().reshape(-1)
    if rows_per_block is None:  # one block off the CPU, or for a few rows; cache-sized blocks for many
        one = rows.device.type != "cpu" or len(sounding) <= CPU_SINGLE_BLOCK_ROWS
        rows_per_block = max(len(sounding), 1) if one else CPU_ROWS_PER_BLOCK
    if len(sounding):  # silence is all zeros by definition: only sounding rows are computed
        # near-equal blocks of at most rows_per_block: a lone last row costs ~1.5x a row of a block of 3 or 4
        blocks = rows[sounding].tensor_split(-(-len(sounding) // rows_per_block))
        spectrogram[sounding] = torch.cat([features(block) for block in blocks])
    return spectrogram.reshape(*batch, *shape), silent


def belief_update(
    previous: torch.Tensor, scores: torch.Tensor, silent: torch.Tensor, delta: float = 0.5
) -> torch.Tensor:
    """The paper's running belief: ``c_t = (1 - δ) ĉ_t + δ c_{t-1}``, and ``c_t = c_{t-1}`` while silent.

    Args:
        previous: c_{t-1}, probabilities [..., K] (a uniform prior before the first sound).
        scores: ĉ_t, probabilities [..., K].
        silent: bool [..., 1]: the sound is off, so the belief is held.
        delta: the weight of the past.

    Returns:
        c_t [..., K].

    Examples:
        >>> prior = torch.full((2, 4), 0.25)
        >>> scores = torch.tensor([[1.0, 0, 0, 0], [1.0, 0, 0, 0]])
        >>> belief_update(prior, scores, torch.tensor([[False], [True]]))
        tensor([[0.6250, 0.1250, 0.1250, 0.1250],
                [0.2500, 0.2500, 0.2500, 0.2500]])
    """
    if not 0.0 <= delta <= 1.0:
        raise ValueError(f"delta must lie in [0, 1], got {delta}")
    return torch.where(silent, previous, (1.0 - delta) * scores + delta * previous)
