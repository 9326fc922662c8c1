"""What the agent hears on a SoundSpaces root: the clip convolved with the named RIR file, second by second."""

import numpy as np
import pytest
import scipy.io.wavfile
import scipy.signal
import torch

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.soundspaces import SoundSpacesAudioSensor, SoundSpacesWorld
from ksaven.soundspaces.audio import SAMPLE_RATE, heard_second, load_clip
from ksaven.world.navigation import TURN_LEFT


def reference(root, scene, angle, receiver, source, clip, second):
    """Second ``second`` of the clip's full convolution with the RIR file named by SoundSpaces' convention."""
    _, rir = scipy.io.wavfile.read(
        root / "binaural_rirs" / "mp3d" / scene / str((-angle) % 360) / f"{receiver}_{source}.wav"
    )
    full = np.stack([scipy.signal.fftconvolve(clip.astype(np.float64), rir[:, c].astype(np.float64)) for c in (0, 1)])
    return full[:, second * SAMPLE_RATE : (second + 1) * SAMPLE_RATE]


def _env(world, split, n=1):
    return SemanticAudioVisualNavEnv(n, world=world, episodes=split, sensors=[SoundSpacesAudioSensor()])


def test_first_step_audio_is_the_clip_convolved_with_the_named_rir(ss_root, ss_world):
    env = _env(ss_world, "train")
    audio = env.reset()[keys.AUDIO][0].numpy()
    ep = env.task.episodes[0]
    scene = ss_world.house(ep.house)
    _, clip = scipy.io.wavfile.read(ss_root / "sounds" / "semantic_splits" / ep.sound_id)  # 1 s, 16 kHz
    ids = scene.node_ids
    expected = reference(
        ss_root, scene.house_id, 90 * ep.start_heading, ids[ep.start_node], ids[ep.goal_object], clip, 0
    )
    assert np.allclose(audio, expected, atol=1e-6 * np.abs(expected).max(), rtol=0)
    assert np.abs(audio).max() > 0.01


def test_a_long_clip_carries_its_tail_and_falls_silent_after_duration(ss_root, ss_world):
    env = _env(ss_world, "train")
    env.reset()
    env.task.next_episode = 1  # episode 1 plays the 3.2 s sofa clip at 22.05 kHz
    td = env.reset()
    ep = env.task.episodes[0]
    assert ep.sound_id.endswith("sofa.wav")
    clip = load_clip(ss_root / "sounds" / "semantic_splits" / ep.sound_id)
    assert len(clip) == round(3.2 * SAMPLE_RATE)  # resampled to 16 kHz
    scene, ids = ss_world.house(ep.house), ss_world.house(ep.house).node_ids
    for t in range(ep.duration + 2):
        audio = td[keys.AUDIO][0].numpy()
        if t > ep.duration:
            assert not audio.any()
        else:
            angle = 90 * int(env.task.heading[0])
            node = ids[env.task.node[0]]
            expected = reference(ss_root, scene.house_id, angle, node, ids[ep.goal_object], clip, t % 3)
            assert np.allclose(audio, expected, atol=1e-6 * np.abs(expected).max(), rtol=0)
        td = env.step(td.set(keys.ACTION, torch.tensor([TURN_LEFT])))["next"]


def test_heard_second_carries_the_earlier_seconds_tail():
    rng = np.random.default_rng(0)
    clip, rir = (
        rng.standard_normal(3 * SAMPLE_RATE).astype(np.float32),
        rng.standard_normal((2, 900)).astype(np.float32),
    )
    full = np.stack([np.convolve(clip, rir[c]) for c in (0, 1)])
    for second in range(3):
        assert np.allclose(
            heard_second(clip, rir, second), full[:, second * SAMPLE_RATE : (second + 1) * SAMPLE_RATE], atol=1e-3
        )


def test_a_distractor_adds_its_own_convolution(ss_root, ss_world):
    episodes = ss_world.episode_set("val")
    k = next(i for i, e in enumerate(episodes) if e.distractor_sound_id is not None)
    env = _env(ss_world, "val")
    env.reset()
    env.task.next_episode = k
    audio = env.reset()[keys.AUDIO][0].numpy()
    ep = env.task.episodes[0]
    scene, ids = ss_world.house(ep.house), ss_world.house(ep.house).node_ids
    angle, receiver = 90 * ep.start_heading, ids[ep.start_node]
    goal = load_clip(ss_root / "sounds" / "semantic_splits" / ep.sound_id)
    _, other = scipy.io.wavfile.read(ss_root / "sounds" / "1s_all_distractor" / ep.distractor_sound_id)
    expected = reference(ss_root, scene.house_id, angle, receiver, ids[ep.goal_object], goal, 0) + reference(
        ss_root, scene.house_id, angle, receiver, ep.distractor_node_id, other, 0
    )
    assert np.allclose(audio, expected, atol=1e-6 * np.abs(expected).max(), rtol=0)


def test_a_missing_rir_file_is_named(fresh_root):
    world = SoundSpacesWorld(fresh_root)
    env = _env(world, "train")
    ep, scene = env.task.source.episode(0), world.house(0)
    missing = fresh_root / "binaural_rirs" / "mp3d" / scene.house_id / str((-90 * ep.start_heading) % 360)
    missing = missing / f"{scene.node_ids[ep.start_node]}_{scene.node_ids[ep.goal_object]}.wav"
    missing.unlink()
    with pytest.raises(FileNotFoundError, match=str(missing)):
        env.reset()
