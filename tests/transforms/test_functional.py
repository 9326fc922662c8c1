"""The binaural spectrogram maths on plain tensors: shapes, conventions (log-mel, GCC-PHAT sign, silence)
and errors, with no env or TensorDict."""

import doctest
import math

import pytest
import torch

from ksaven.transforms import functional as F

SR = 16000


def tone(freq, amplitude=0.5, num_samples=SR):
    return amplitude * torch.sin(2 * math.pi * freq * torch.arange(num_samples) / SR)


def delayed_pair(delay, num_samples=SR, seed=0):
    """White noise in the left ear and the same noise ``delay`` samples later in the right ear."""
    noise = torch.randn(num_samples + 128, generator=torch.Generator().manual_seed(seed)) * 0.1
    left = noise[64 : 64 + num_samples]
    right = noise[64 - delay : 64 - delay + num_samples]  # right[t] = left[t - delay]
    return torch.stack([left, right])


def lag_of_peak(spectrogram, max_lag=32):
    return spectrogram[..., 2, :, :].mean(-1).argmax(-1) - max_lag


def test_docstring_examples():
    result = doctest.testmod(F, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_default_shape_and_dtypes():
    spectrogram, silent = F.binaural_spectrogram(torch.randn(5, 2, SR) * 0.1)
    assert F.spectrogram_shape() == (3, 65, 26)
    assert spectrogram.shape == (5, 3, 65, 26) and spectrogram.dtype == torch.float32
    assert silent.shape == (5, 1) and silent.dtype == torch.bool


@pytest.mark.parametrize(
    "params",
    [
        dict(num_samples=8000),
        dict(hop_length=320),
        dict(time_pool=3),
        dict(n_mels=33, max_lag=16),
        dict(num_samples=8000, n_fft=256, win_length=200, hop_length=80, n_mels=21, max_lag=10, time_pool=2),
        dict(num_samples=300, time_pool=4),  # 2 frames, fewer than one pooling group
    ],
)
def test_parameters_change_the_shape_as_spectrogram_shape_says(params):
    shape_args = ("num_samples", "hop_length", "n_mels", "time_pool", "max_lag")
    shape_params = {k: v for k, v in params.items() if k in shape_args}
    expected = F.spectrogram_shape(**shape_params)
    assert expected != (3, 65, 26)
    spectrogram, silent = F.binaural_spectrogram(torch.randn(2, 2, params.get("num_samples", SR)) * 0.1, **params)
    assert spectrogram.shape == (2, *expected) and torch.isfinite(spectrogram).all()
    assert silent.shape == (2, 1)


def test_n_mels_must_match_the_lags():
    with pytest.raises(ValueError, match=r"n_mels=64 must equal 2 \* max_lag \+ 1 = 65"):
        F.spectrogram_shape(n_mels=64)
    with pytest.raises(ValueError, match="n_mels=64"):
        F.binaural_spectrogram(torch.zeros(2, SR), n_mels=64)


@pytest.mark.parametrize("shape", [(1, SR), (3, 1, SR), (2, 8000), (4, 2, 8000), (SR,)])
def test_wrong_input_shape_names_it_and_what_is_expected(shape):
    with pytest.raises(ValueError) as info:
        F.binaural_spectrogram(torch.zeros(shape))
    message = str(info.value)
    assert str(list(shape)) in message and "expected [..., 2, 16000]" in message
    if len(shape) >= 2 and shape[-2] == 2:
        assert f"pass num_samples={shape[-1]}" in message
    else:
        assert "ears on dim -2" in message


def test_rows_per_block_must_be_positive():
    with pytest.raises(ValueError, match="rows_per_block=0"):
        F.binaural_spectrogram(torch.zeros(2, SR), rows_per_block=0)


def test_integer_audio_is_refused():
    with pytest.raises(ValueError, match="dtype torch.int16"):
        F.binaural_spectrogram(torch.zeros(2, SR, dtype=torch.int16))


@pytest.mark.parametrize("batch", [(), (2,), (2, 4)])
def test_batch_shapes_match_row_by_row(batch):
    audio = torch.randn(*batch, 2, SR) * 0.1
    spectrogram, silent = F.binaural_spectrogram(audio)
    assert spectrogram.shape == (*batch, 3, 65, 26) and silent.shape == (*batch, 1)
    rows = audio.reshape(-1, 2, SR)
    one_by_one = torch.stack([F.binaural_spectrogram(row)[0] for row in rows])
    torch.testing.assert_close(spectrogram.reshape(-1, 3, 65, 26), one_by_one)


def test_blocks_do_not_change_the_result():
    audio = torch.randn(7, 2, SR) * 0.1
    whole = F.binaural_spectrogram(audio, rows_per_block=7)[0]
    for rows_per_block in (1, 3, None):
        torch.testing.assert_close(F.binaural_spectrogram(audio, rows_per_block=rows_per_block)[0], whole)


def test_empty_batch():
    spectrogram, silent = F.binaural_spectrogram(torch.zeros(0, 2, SR))
    assert spectrogram.shape == (0, 3, 65, 26) and silent.shape == (0, 1)


def test_stft_pair_is_torch_stft_frames_first():
    audio = torch.randn(3, 2, SR)
    window = F.stft_window(400, 512)
    expected = torch.stft(
        audio.reshape(-1, SR), 512, 160, window=window, center=True, pad_mode="constant", return_complex=True
    )
    torch.testing.assert_close(F.stft_pair(audio, window, 160), expected.reshape(3, 2, 257, 101).transpose(-1, -2))


def test_power_spectrum_is_squared_magnitude():
    stft = torch.randn(4, 101, 257, dtype=torch.complex64)
    torch.testing.assert_close(F.power_spectrum(stft), stft.abs().square())


@pytest.mark.parametrize("num_frames", [101, 100, 3, 1])
@pytest.mark.parametrize("time_pool", [1, 4, 7])
def test_mean_pool_frames_is_ceil_mode_average_pooling(num_frames, time_pool):
    x = torch.randn(2, 3, num_frames, 5)
    groups = [x[..., i : i + time_pool, :].mean(-2) for i in range(0, num_frames, time_pool)]  # the last may be short
    torch.testing.assert_close(F.mean_pool_frames(x, time_pool), torch.stack(groups, dim=-2))
    torch.testing.assert_close(F.mean_pool_frames(x[0, 0], time_pool), torch.stack(groups, dim=-2)[0, 0])  # no batch
    z = torch.randn(2, num_frames, 5, dtype=torch.complex64)
    torch.testing.assert_close(F.mean_pool_frames(z, 4).real, F.mean_pool_frames(z.real, 4))
    torch.testing.assert_close(F.mean_pool_frames(z, 4).imag, F.mean_pool_frames(z.imag, 4))


def nearest_mel_band(freq, n_mels=65, f_max=SR / 2):
    """HTK mel centres are equally spaced in mel between 0 and f_max, excluding both ends."""
    mel = 2595 * math.log10(1 + freq / 700)
    mel_max = 2595 * math.log10(1 + f_max / 700)
    return round(mel / (mel_max / (n_mels + 1))) - 1


@pytest.mark.parametrize("freq", [500.0, 1000.0, 2500.0, 6000.0])
def test_log_mel_of_a_tone_peaks_in_its_band(freq):
    spectrogram, _ = F.binaural_spectrogram(torch.stack([tone(freq), tone(freq)]))
    expected = nearest_mel_band(freq)
    for ear in (0, 1):
        assert spectrogram[ear].mean(-1).argmax().item() == expected


def test_louder_sound_gives_larger_log_mel_and_the_same_gcc():
    audio = delayed_pair(7)
    quiet, _ = F.binaural_spectrogram(audio)
    loud, _ = F.binaural_spectrogram(4 * audio)
    assert (loud[:2] > quiet[:2]).all()
    torch.testing.assert_close(loud[2], quiet[2], atol=1e-5, rtol=0)  # the phase transform ignores loudness


def test_log_mel_is_log1p_of_pooled_mel_power_over_the_floor():
    audio = torch.randn(2, SR) * 0.1
    window, fbanks = F.stft_window(), F.mel_filterbank()
    power = torch.stft(audio, 512, 160, window=window, center=True, pad_mode="constant", return_complex=True)
    power = power.abs().square()  # [2, 257, 101]
    mel = fbanks.T @ power  # [2, 65, 101]
    pooled = torch.nn.functional.avg_pool1d(mel, 4, ceil_mode=True)
    expected = (pooled / F.POWER_FLOOR).log1p()
    torch.testing.assert_close(F.binaural_spectrogram(audio)[0][:2], expected, rtol=1e-4, atol=1e-4)
    floor = 1e-3
    torch.testing.assert_close(
        F.binaural_spectrogram(audio, power_floor=floor)[0][:2], (pooled / floor).log1p(), rtol=1e-4, atol=1e-4
    )


@pytest.mark.parametrize("delay", [-32, -17, -3, 0, 1, 5, 20, 32])
def test_gcc_phat_peaks_at_the_delay_and_swapping_ears_mirrors_it(delay):
    audio = delayed_pair(delay)
    spectrogram, _ = F.binaural_spectrogram(audio)
    assert lag_of_peak(spectrogram).item() == delay  # positive: the left ear heard it first
    assert spectrogram[2].mean(-1).max() > 0.5  # a pure delay correlates almost perfectly
    swapped, _ = F.binaural_spectrogram(audio.flip(0))
    assert lag_of_peak(swapped).item() == -delay
    torch.testing.assert_close(swapped[2], spectrogram[2].flip(0), atol=1e-5, rtol=0)


def test_gcc_phat_of_a_delayed_tone_in_every_frame():
    left = tone(700.0, num_samples=SR + 64)
    audio = torch.stack([left[32 : 32 + SR], left[32 - 9 : 32 - 9 + SR]])  # right 9 samples later
    gcc = F.gcc_phat(F.stft_pair(audio, F.stft_window()))
    assert gcc.shape == (65, 26)
    # A tone's correlation is periodic; its central peak is the delay in every pooled frame but the first and
    # last, which the centred STFT half fills with padding (and PHAT whitens the padding's leakage bins).
    central = gcc[32 - 10 : 32 + 11, 1:-1].argmax(0) - 10
    assert (central == 9).all()


def test_gcc_phat_refuses_lags_beyond_half_the_fft():
    with pytest.raises(ValueError, match="max_lag=256 must be in 0..255"):
        F.gcc_phat(torch.zeros(2, 101, 257, dtype=torch.complex64), max_lag=256)


def test_silence_gives_zeros_and_silent_true():
    spectrogram, silent = F.binaural_spectrogram(torch.zeros(3, 2, SR))
    assert torch.isfinite(spectrogram).all() and (spectrogram == 0).all()
    assert silent.all()


def test_one_silent_ear_gives_a_zero_gcc_channel():
    audio = torch.stack([torch.randn(SR) * 0.1, torch.zeros(SR)])
    spectrogram, silent = F.binaural_spectrogram(audio)
    assert torch.isfinite(spectrogram).all()
    assert (spectrogram[2] == 0).all() and (spectrogram[1] == 0).all() and (spectrogram[0] > 0).any()
    assert not silent.item()


@pytest.mark.parametrize("scale", [1e-6, 1e-12, 1e-30])
def test_tiny_audio_is_not_silent_and_stays_finite(scale):
    audio = delayed_pair(4) * scale
    spectrogram, silent = F.binaural_spectrogram(audio)
    assert not silent.item() and torch.isfinite(spectrogram).all()
    if scale >= 1e-6:  # still loud enough for float32 cross-spectra: the delay is found
        assert lag_of_peak(spectrogram).item() == 4


def test_a_single_nonzero_sample_is_not_silent():
    audio = torch.zeros(2, 2, SR)
    audio[1, 1, 1234] = 1e-20
    assert F.is_silent(audio).flatten().tolist() == [True, False]
    assert F.is_silent(torch.full((2, SR), float("nan"))).item() is False


def test_full_scale_audio_stays_finite():
    spectrogram, _ = F.binaural_spectrogram(torch.stack([tone(440.0, 1.0), tone(440.0, 1.0)]))
    assert torch.isfinite(spectrogram).all() and spectrogram[2].abs().max() <= 1.0 + 1e-4


def test_float64_audio_gives_float32():
    spectrogram, _ = F.binaural_spectrogram(torch.randn(2, SR, dtype=torch.float64) * 0.1)
    assert spectrogram.dtype == torch.float32


def test_mismatched_precomputed_matrices_are_refused():
    with pytest.raises(ValueError, match=r"mel_fbanks \[257, 33\]"):
        F.binaural_spectrogram(torch.zeros(2, SR), mel_fbanks=F.mel_filterbank(n_mels=33))
