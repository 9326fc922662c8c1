"""The sound library: levels and lengths, distinct and deterministic clips, loops, classifiable categories,
family resemblance (and its shuffled control), and the loader of a user's WAV folder."""

from __future__ import annotations

import doctest
import importlib
import pickle
import pkgutil

import numpy as np
import pytest
from scipy.io import wavfile

from ksaven import ontology
from ksaven.sensors import sounds
from ksaven.sensors.sounds import (
    FAMILIES,
    FolderSoundLibrary,
    SoundLibrary,
    SoundSource,
    family_assignment,
    load_clip_folder,
    read_wav,
    sources,
)

SR = sounds.SAMPLE_RATE
TRAIN, TEST = ontology.CLIP_SPLITS["train"], ontology.CLIP_SPLITS["test"]
MIN_ACCURACY = 0.8


# --------------------------------------------------------------------------------------------------
# Features: mean and spread over time of a 32-band log-mel spectrogram (32 ms frames, 16 ms hop)
# --------------------------------------------------------------------------------------------------


def _mel_filters(n_fft: int = 512, bands: int = 32, low: float = 50.0, high: float = SR / 2) -> np.ndarray:
    """float64 [n_fft // 2 + 1, bands]: triangular mel filters."""
    mel = np.linspace(2595 * np.log10(1 + low / 700), 2595 * np.log10(1 + high / 700), bands + 2)
    edges = 700 * (10 ** (mel / 2595) - 1)
    freqs = np.fft.rfftfreq(n_fft, 1 / SR)[:, None]
    rise = (freqs - edges[:-2]) / (edges[1:-1] - edges[:-2])
    fall = (edges[2:] - freqs) / (edges[2:] - edges[1:-1])
    return np.maximum(0.0, np.minimum(rise, fall))


MEL = _mel_filters()
WINDOW = np.hanning(512)


def features(x: np.ndarray) -> np.ndarray:
    """float64 [64]: per band, the mean and the standard deviation over frames of the log-mel energy."""
    frames = np.lib.stride_tricks.sliding_window_view(x.astype(np.float64), 512)[::256] * WINDOW
    log_mel = np.log((np.abs(np.fft.rfft(frames, axis=1)) ** 2) @ MEL + 1e-10)
    return np.concatenate([log_mel.mean(axis=0), log_mel.std(axis=0)])


def survey(library: SoundLibrary, indices) -> dict:
    """One pass over ``indices`` of every category: features [21, k, 64], per-clip facts, and per category
    the largest correlation between the first 4 s of two of its clips."""
    feats, facts, likeness = [], [], {}
    for category in ontology.OBJECTS:
        row, heads = [], []
        for index in indices:
            x = library.clip(category, index)
            x64 = x.astype(np.float64)
            row.append(features(x))
            step = np.abs(np.diff(x64))
            heads.append(x64[: 4 * SR] / np.linalg.norm(x64[: 4 * SR]))
            facts.append(
                dict(
                    category=category,
                    index=index,
                    dtype=x.dtype,
                    ndim=x.ndim,
                    samples=len(x),
                    seconds=library.clip_seconds(category, index),
                    finite=bool(np.isfinite(x).all()),
                    rms=float(np.sqrt(np.mean(x64**2))),
                    peak=float(np.abs(x).max()),
                    digest=hash(x.tobytes()),
                    seam=abs(x64[0] - x64[-1]),
                    step_rms=float(np.sqrt(np.mean(step**2))),
                    step_max=float(step.max()),
                    first=x64[0],
                    last=x64[-1],
                )
            )
        heads = np.array(heads)
        likeness[category] = float(np.abs(heads @ heads.T - np.eye(len(heads))).max())
        feats.append(row)
    return dict(features=np.array(feats), facts=facts, likeness=likeness, indices=tuple(indices))


@pytest.fixture(scope="module")
def default_survey():
    return survey(SoundLibrary(), range(ontology.CLIPS_PER_CATEGORY))


@pytest.fixture(scope="module")
def shuffled_library():
    return SoundLibrary(families="shuffled")


@pytest.fixture(scope="module")
def shuffled_survey(shuffled_library):
    return survey(shuffled_library, TRAIN + TEST)


def nearest_centroid(survey_: dict) -> tuple[float, np.ndarray]:
    """Accuracy on the test clips of a nearest-centroid classifier fitted on the train clips (features
    standardised with the train statistics), and the standardised class centroids [21, 64]."""
    position = {index: k for k, index in enumerate(survey_["indices"])}
    feats = survey_["features"]
    train = feats[:, [position[i] for i in TRAIN]]
    test = feats[:, [position[i] for i in TEST]]
    mean, std = train.reshape(-1, feats.shape[-1]).mean(0), train.reshape(-1, feats.shape[-1]).std(0)
    centroids = ((train - mean) / std).mean(axis=1)
    distances = ((((test - mean) / std)[:, :, None, :] - centroids) ** 2).sum(-1)  # [21, 4, 21]
    predicted = distances.argmin(-1)
    return float((predicted == np.arange(len(ontology.OBJECTS))[:, None]).mean()), centroids


def family_distances(centroids: np.ndarray, family: dict[str, str]) -> tuple[float, float, float]:
    """Mean distance of a category's centroid to its own family's others and to the other families', over
    the categories with a relative, and the fraction of them nearer their own family."""
    distance = np.sqrt(((centroids[:, None] - centroids[None]) ** 2).sum(-1))
    own, other = [], []
    for i, category in enumerate(ontology.OBJECTS):
        kin = [j for j, c in enumerate(ontology.OBJECTS) if j != i and family[c] == family[category]]
        rest = [j for j, c in enumerate(ontology.OBJECTS) if family[c] != family[category]]
        if kin:
            own.append(distance[i, kin].mean())
            other.append(distance[i, rest].mean())
    own, other = np.array(own), np.array(other)
    return float(own.mean()), float(other.mean()), float((own < other).mean())


# --------------------------------------------------------------------------------------------------
# Clips
# --------------------------------------------------------------------------------------------------


def test_every_clip_is_finite_float32_mono_longer_than_a_second_at_the_target_level(default_survey):
    facts = default_survey["facts"]
    assert len(facts) == len(ontology.OBJECTS) * ontology.CLIPS_PER_CATEGORY
    for f in facts:
        where = f"{f['category']} clip {f['index']}"
        assert f["dtype"] == np.float32 and f["ndim"] == 1, where
        assert f["finite"], where
        assert f["samples"] == f["seconds"] * SR and f["seconds"] in sounds.CLIP_SECONDS, where
        assert f["seconds"] > 1, where
        assert f["rms"] == pytest.approx(sounds.TARGET_RMS, rel=1e-3), where
        assert f["peak"] <= 1.0, where


def test_clips_of_a_category_are_distinct(default_survey):
    facts = default_survey["facts"]
    for category in ontology.OBJECTS:
        mine = [f for f in facts if f["category"] == category]
        assert len({f["digest"] for f in mine}) == ontology.CLIPS_PER_CATEGORY, category
        likeness = default_survey["likeness"][category]
        assert likeness < 0.5, f"{category}: two clips correlate {likeness:.2f} (copies, not distinct clips)"


def test_same_arguments_give_the_same_bits():
    library, again = SoundLibrary(), SoundLibrary()
    for category, index in (("sink", 0), ("tv_monitor", 23), ("fireplace", 7)):
        first = library.clip(category, index)
        assert first.tobytes() == library.clip(category, index).tobytes()
        assert first.tobytes() == again.clip(category, index).tobytes()
        assert first.tobytes() == SoundLibrary()._make(category, index).tobytes()  # made afresh, not cached
    assert SoundLibrary(seed=1).clip("sink", 0).tobytes() != library.clip("sink", 0).tobytes()
    shuffled = SoundLibrary(families="shuffled").clip("gym_equipment", 3)
    assert shuffled.tobytes() == SoundLibrary(families="shuffled").clip("gym_equipment", 3).tobytes()
    assert shuffled.tobytes() != library.clip("gym_equipment", 3).tobytes()


def test_clips_are_read_only_cached_within_the_bound_and_survive_pickling(monkeypatch):
    monkeypatch.setattr(sources, "CACHE_CLIPS", 2)
    library = SoundLibrary()
    first = library.clip("bed", 0)
    with pytest.raises(ValueError):
        first[0] = 1.0
    assert library.clip("bed", 0) is first  # cached
    library.clip("bed", 1)
    library.clip("bed", 0)  # bed 0 is now the most recent, so bed 2 pushes bed 1 out
    library.clip("bed", 2)
    assert library.clip("bed", 0) is first
    copy = pickle.loads(pickle.dumps(library))
    assert copy.clip("bed", 0) is not first and np.array_equal(copy.clip("bed", 0), first)


def test_second_wraps_around_the_clip():
    library = SoundLibrary()
    for category, index in (("shower", 2), ("gym_equipment", 21), ("clothes", 13)):
        clip, seconds = library.clip(category, index), library.clip_seconds(category, index)
        for t in (0, 1, seconds - 1, seconds, 59, 59 + 17):
            x = library.second(category, index, t)
            assert x.shape == (SR,) and x.dtype == np.float32
            assert np.array_equal(x, library.second(category, index, t + seconds))
            s = t % seconds
            assert np.array_equal(x, clip[s * SR : (s + 1) * SR])
        assert np.array_equal(library.second(category, index, -1), clip[-SR:])
    with pytest.raises(ValueError, match="1.5"):
        library.second("sink", 0, 1.5)


def test_loop_seams_do_not_jump(default_survey):
    """The step from a clip's last sample to its first is an ordinary step: never beyond the clip's own
    largest step, and on average like its typical (RMS) step; joining two unrelated clips is not."""
    facts = default_survey["facts"]
    seam = np.array([f["seam"] / f["step_rms"] for f in facts])
    joins = np.array([abs(b["first"] - a["last"]) / a["step_rms"] for a, b in zip(facts, facts[1:] + facts[:1])])
    assert seam.mean() < 1.0, f"mean seam step {seam.mean():.2f} typical steps"
    assert joins.mean() > 2 * seam.mean(), "the seam statistic should tell a crossfaded loop from a cut"
    for f in facts:
        assert f["seam"] <= f["step_max"], f"{f['category']} clip {f['index']}: the seam is its largest step"


# --------------------------------------------------------------------------------------------------
# Categories and families
# --------------------------------------------------------------------------------------------------


def test_categories_are_recognisable_by_a_nearest_centroid_classifier(default_survey):
    accuracy, _ = nearest_centroid(default_survey)
    print(f"nearest-centroid accuracy, default families: {accuracy:.3f}")
    assert accuracy >= MIN_ACCURACY, f"test-clip accuracy {accuracy:.3f} (chance {1 / len(ontology.OBJECTS):.3f})"


def test_families_cover_every_category_once():
    members = [c for family in FAMILIES.values() for c in family]
    assert sorted(members) == sorted(ontology.OBJECTS)
    assert set(FAMILIES) == set(sounds.FAMILY_TRAITS)
    assert SoundLibrary().families_table == FAMILIES


def test_a_category_sounds_more_like_its_own_family(default_survey):
    _, centroids = nearest_centroid(default_survey)
    own, other, nearer = family_distances(centroids, sounds.DEFAULT_FAMILY)
    print(f"default families: own {own:.2f}, other {other:.2f}, {nearer:.0%} nearer their own")
    # The signatures alone (every family given the same traits) already reach own/other ~0.8 -- alike
    # materials make alike event patterns -- so the bar is set where only the shared traits get.
    assert own < 0.65 * other
    assert nearer >= 0.85


def test_shuffled_families_move_the_traits_and_keep_categories_recognisable(shuffled_library, shuffled_survey):
    shuffled = shuffled_library.family
    moved = sum(shuffled[c] != sounds.DEFAULT_FAMILY[c] for c in ontology.OBJECTS)
    assert moved == len(ontology.OBJECTS)  # every category gets another family's traits
    sizes = sorted(len(v) for v in shuffled_library.families_table.values())
    assert sizes == sorted(len(v) for v in FAMILIES.values())
    assert family_assignment("shuffled", seed=0) == shuffled
    assert family_assignment("shuffled", seed=1) != shuffled

    accuracy, centroids = nearest_centroid(shuffled_survey)
    print(f"nearest-centroid accuracy, shuffled families: {accuracy:.3f}")
    assert accuracy >= MIN_ACCURACY
    # Resemblance follows the traits now, not the material.
    own, other, _ = family_distances(centroids, shuffled)
    own_by_material, other_by_material, _ = family_distances(centroids, sounds.DEFAULT_FAMILY)
    print(f"shuffled: by traits {own:.2f}/{other:.2f}, by material {own_by_material:.2f}/{other_by_material:.2f}")
    assert own < 0.9 * other
    assert own_by_material > 0.9 * other_by_material


def test_bad_arguments_name_the_value_and_what_is_accepted():
    library = SoundLibrary()
    with pytest.raises(ValueError, match="'sofa_bed'.*chair"):
        library.clip("sofa_bed", 0)
    for index in (24, -1, 1.0, True):
        with pytest.raises(ValueError, match=rf"{index!r}.*0\.\.23"):
            library.clip("sink", index)
    with pytest.raises(ValueError, match="'random'.*default.*shuffled"):
        SoundLibrary(families="random")
    with pytest.raises(ValueError, match="-1"):
        SoundLibrary(seed=-1)


def test_both_sources_are_sound_sources(tmp_path):
    path = tmp_path / "a.wav"
    wavfile.write(path, SR, np.ones(SR, dtype=np.float32))
    assert isinstance(SoundLibrary(), SoundSource)
    assert isinstance(FolderSoundLibrary({"sink": [path]}), SoundSource)


def test_docstring_examples():
    names = [sounds.__name__, *(f"{sounds.__name__}.{m.name}" for m in pkgutil.iter_modules(sounds.__path__))]
    results = [doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS) for name in names]
    assert sum(r.attempted for r in results) > 0 and sum(r.failed for r in results) == 0


# --------------------------------------------------------------------------------------------------
# The loader
# --------------------------------------------------------------------------------------------------


def _tone(freq: float, seconds: float, rate: int) -> np.ndarray:
    return np.sin(2 * np.pi * freq * np.arange(int(seconds * rate)) / rate)


def _dominant_hz(x: np.ndarray) -> float:
    spectrum = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    return float(np.fft.rfftfreq(len(x), 1 / SR)[spectrum.argmax()])


@pytest.fixture
def clip_root(tmp_path):
    """A folder per category, each with one 1 s float WAV at 16 kHz."""
    root = tmp_path / "clips"
    for k, category in enumerate(ontology.OBJECTS):
        (root / category).mkdir(parents=True)
        wavfile.write(root / category / "clip.wav", SR, (0.3 * _tone(200.0 + 50 * k, 1.0, SR)).astype(np.float32))
    return root


def test_the_loader_reads_mixes_resamples_and_levels(clip_root):
    stereo = np.stack([0.5 * _tone(440.0, 2.5, 44_100), 0.2 * _tone(440.0, 2.5, 44_100)], axis=1)
    wavfile.write(clip_root / "sink" / "b_int16_stereo.wav", 44_100, (stereo * 32767).astype(np.int16))
    wavfile.write(clip_root / "sink" / "a_float_mono.wav", SR, (0.1 * _tone(1000.0, 1.5, SR)).astype(np.float32))
    library = load_clip_folder(clip_root)
    assert library.num_clips("sink") == 3  # a_float_mono, b_int16_stereo, clip: sorted order
    assert library.files["sink"][0].name == "a_float_mono.wav"

    mono = library.clip("sink", 0)  # 1.5 s -> 1 s, its last half second crossfaded into the loop
    stereo_clip = library.clip("sink", 1)  # 2.5 s at 44.1 kHz -> 2.5 s at 16 kHz -> 2 s
    for x, seconds, hz in ((mono, 1, 1000.0), (stereo_clip, 2, 440.0)):
        assert x.dtype == np.float32 and x.shape == (seconds * SR,)
        assert np.sqrt(np.mean(x.astype(np.float64) ** 2)) == pytest.approx(sounds.TARGET_RMS, rel=1e-3)
        assert np.abs(x).max() <= 1.0
        assert _dominant_hz(x) == pytest.approx(hz, abs=2.0)
    assert library.clip_seconds("sink", 1) == 2
    assert np.array_equal(library.second("sink", 1, 5), stereo_clip[SR:])

    raw = read_wav(clip_root / "sink" / "b_int16_stereo.wav")  # integer PCM to [-1, 1], channels averaged
    assert raw.shape == (40_000,) and np.abs(raw).max() == pytest.approx(0.35, abs=0.01)


def test_the_loader_names_the_bad_file(clip_root):
    bad = {
        "empty.wav": b"",
        "corrupt.wav": b"RIFF\x24\x00\x00\x00WAVEfmt nonsense" + bytes(range(40)),
    }
    for name, content in bad.items():
        (clip_root / "bed" / name).write_bytes(content)
    wavfile.write(clip_root / "bed" / "silent.wav", SR, np.zeros(SR, dtype=np.int16))
    library = load_clip_folder(clip_root)
    names = [p.name for p in library.files["bed"]]
    for name, message in (("empty.wav", "cannot read"), ("corrupt.wav", "cannot read"), ("silent.wav", "silent")):
        with pytest.raises(ValueError, match=message) as info:
            library.clip("bed", names.index(name))
        assert str(clip_root / "bed" / name) in str(info.value)
    with pytest.raises(ValueError, match="corrupt.wav|empty.wav|silent.wav"):
        load_clip_folder(clip_root, eager=True)  # eager: the first bad file stops the load


def test_the_loader_names_the_missing_or_empty_folder(clip_root):
    (clip_root / "toilet" / "clip.wav").unlink()
    (clip_root / "toilet" / "notes.txt").write_text("no clips here")
    with pytest.raises(ValueError, match="holds no .wav") as info:
        load_clip_folder(clip_root)
    assert str(clip_root / "toilet") in str(info.value)
    for path in (clip_root / "toilet").iterdir():
        path.unlink()
    (clip_root / "toilet").rmdir()
    with pytest.raises(ValueError, match="missing category folder") as info:
        load_clip_folder(clip_root)
    assert str(clip_root / "toilet") in str(info.value)
    with pytest.raises(ValueError, match="does not exist"):
        load_clip_folder(clip_root / "nowhere")
    with pytest.raises(ValueError, match=r"clip index of 'sink' \(1 files\) 1; expected an integer in 0\.\.0"):
        FolderSoundLibrary({"sink": [clip_root / "sink" / "clip.wav"]}).clip("sink", 1)
