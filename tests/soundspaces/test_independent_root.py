"""ksaven on a SoundSpaces root written by another tool from the same format description (``independent_root``).

What the issue asks of such a root: the oracle scores SR = SPL = SNA = 100 on every episode and the random walk
finishes; ``check_env_specs`` passes; the first step's audio is, to float rounding, the first second of the clip
convolved with the RIR file SoundSpaces' convention names — the expected audio computed here from the files, by
sound-spaces' own steps (``_compute_audiogoal``), without ksaven's reader.
"""

import gzip
import json
import pickle

import numpy as np
import pytest
import scipy.io.wavfile
import scipy.signal
import torch
import torchaudio
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.evaluate import evaluate, make_agent
from ksaven.soundspaces import SoundSpacesAudioSensor, SoundSpacesWorld
from ksaven.transforms import BinauralSpectrogram
from tests.soundspaces import independent_root as other

SPLITS = ("train", "val", "val_distractor")
RATE = other.RIR_RATE


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return other.write_root(tmp_path_factory.mktemp("independent"))


@pytest.fixture(scope="module")
def world(root):
    return SoundSpacesWorld(root.parent)  # the folder holding data/, as sound-spaces' working directory


def file_episodes(root, split):
    """Every episode of the split's content files, with its scene name, read as sound-spaces' dataset reads them."""
    out = []
    for path in sorted((root / "datasets" / "semantic_audionav" / "mp3d" / "v1" / split / "content").iterdir()):
        with gzip.open(path, "rt") as f:
            out += json.load(f)["episodes"]
    return {e["episode_id"]: e for e in out}


def load_clip(path):
    """``librosa.load(path, sr=16000)``: mono float32; int16 scaled by 1/32768; other rates resampled to 16 kHz."""
    rate, clip = scipy.io.wavfile.read(path)
    clip = clip / 32768.0 if clip.dtype == np.int16 else clip.astype(np.float64)
    clip = clip.mean(axis=1) if clip.ndim == 2 else clip
    if rate != RATE:
        clip = torchaudio.functional.resample(torch.from_numpy(clip), rate, RATE).numpy()
    return clip


def read_rir(path):
    """The simulator's RIR read: scipy's wavfile, an empty file heard as one second of zeros."""
    _, rir = scipy.io.wavfile.read(path)
    return np.zeros((RATE, 2), np.float32) if len(rir) == 0 else rir


def first_second(root, record):
    """``_compute_audiogoal`` at step 0 for an episode record: what SoundSpaces' agent hears on reset."""
    scene = record["scene_id"].split("/")[0]
    points, graph = other.load_metadata(root / "metadata" / "mp3d" / scene)
    index = {other.position_encoding(graph.nodes[n]["point"]): n for n in graph.nodes()}
    receiver = index[other.position_encoding(record["start_position"])]
    source = index[other.position_encoding(record["goals"][0]["position"])]
    azimuth = (-other.rotation_angle(record["start_rotation"])) % 360
    rirs = root / "binaural_rirs" / "mp3d" / scene / str(azimuth)

    def heard(clip, s):
        rir = read_rir(rirs / f"{receiver}_{s}.wav")
        return np.array([scipy.signal.fftconvolve(clip, rir[:, c]) for c in range(rir.shape[-1])])[:, :RATE]

    audio = heard(load_clip(root / "sounds" / "semantic_splits" / record["sound_id"])[:RATE], source)
    if "distractor_sound_id" in record:
        distractor = load_clip(root / "sounds" / "1s_all_distractor" / record["distractor_sound_id"])
        audio = audio + heard(distractor, record["distractor_position_index"])
    return audio


@pytest.mark.parametrize("split", SPLITS)
def test_the_oracle_scores_100_on_every_episode_and_the_random_walk_finishes(root, world, split):
    episodes = world.episode_set(split)
    assert sorted(e.episode_id for e in episodes) == sorted(int(i) for i in file_episodes(root, split))
    results = evaluate(make_agent("oracle"), episodes, world=world, num_envs=3, progress=False)
    assert [(r.success, r.spl, r.sna, r.distance_to_goal) for r in results] == [(1.0, 1.0, 1.0, 0.0)] * len(episodes)
    walks = evaluate(make_agent("random", seed=3), episodes, world=world, num_envs=3, progress=False)
    assert [r.episode_id for r in walks] == [e.episode_id for e in episodes]


def test_check_env_specs_with_the_default_sensors_and_the_spectrogram(world):
    env = SemanticAudioVisualNavEnv(3, world=world)  # views from both pickle writers, audio from the RIR files
    check_env_specs(env)
    check_env_specs(TransformedEnv(SemanticAudioVisualNavEnv(2, world=world, episodes="val"), BinauralSpectrogram()))
    td = env.reset()
    assert td[keys.RGB].shape == (3, 3, 128, 128) and td[keys.AUDIO].shape == (3, 2, RATE)


@pytest.mark.parametrize("split", SPLITS)
def test_the_first_step_audio_is_the_clip_convolved_with_the_named_rir(root, world, split):
    records = file_episodes(root, split)
    env = SemanticAudioVisualNavEnv(1, world=world, episodes=split, sensors=[SoundSpacesAudioSensor()])
    env.reset()
    silent = 0
    for k in range(len(records)):
        env.task.next_episode = k
        audio = env.reset()[keys.AUDIO][0].numpy()
        expected = first_second(root, records[str(env.task.episodes[0].episode_id)])
        assert np.allclose(audio, expected, atol=1e-5 * max(np.abs(expected).max(), 1e-3), rtol=0)
        silent += not expected.any()
    assert silent == (split == "val")  # l_corridor's episode 3 starts on an empty RIR file


def test_the_views_are_the_cached_observations_of_node_and_angle(root, world):
    for house in range(2):
        scene = world.house(house)
        spec = next(s for s in other._scenes() if s.name == scene.house_id)
        views = scene.views()
        for node, node_id in enumerate(scene.node_ids):
            for h, angle in enumerate(other.ANGLES):
                rgb, depth = views.rgb[node, h], views.depth[node, h]
                assert (rgb[0] == node_id % 256).all() and (rgb[1] == angle // 90 * 80).all()
                metres = other.view_depth_metres(int(node_id), angle, 128)
                if spec.resolution == 128:  # stored as the camera gave it: every pixel is comparable
                    assert (np.moveaxis(rgb, 0, -1) == other.view_rgb(int(node_id), angle, 128)).all()
                    assert np.allclose(depth[0], np.clip(metres, 0, 10) / 10, atol=1e-3)  # views keep depth in float16
                else:  # resized 64 -> 128: the upper left quarter is uniform
                    assert np.allclose(depth[0, :60, :60], metres[0, 0] / 10, atol=1e-3)


def test_moves_follow_soundspaces_step_rule_on_the_pickled_graph(root, world):
    for house in range(2):
        scene = world.house(house)
        with open(root / "metadata" / "mp3d" / scene.house_id / "graph.pkl", "rb") as f:
            graph = pickle.load(f)
        assert sorted(int(n) for n in scene.node_ids) == sorted(graph.nodes())
        ids = [int(n) for n in scene.node_ids]
        for node, node_id in enumerate(ids):
            for h, angle in enumerate(other.ANGLES):
                ahead = [n for n in graph[node_id] if other.direction(graph, node_id, n) == other.orientation(angle)]
                got = scene.nav.neighbors[node, h]
                assert (ids[got] if got >= 0 else None) == (ahead[0] if ahead else None), (scene.house_id, node_id, h)
