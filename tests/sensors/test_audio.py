import numpy as np
import pytest
import torch
from scipy.io import wavfile

from ksaven import keys, ontology
from ksaven.envs import FixedEpisodes, SemanticAudioVisualNavEnv
from ksaven.sensors import AudioSensor, VisionSensor, default_sensors
from ksaven.sensors.sounds import load_clip_folder
from ksaven.transforms.functional import binaural_spectrogram
from ksaven.world import World, build_episode_set
from ksaven.world.navigation import HEADING_ANGLES, TURN_LEFT


@pytest.fixture(scope="module")
def world():
    return World(num_houses=10, cache_dir=None)


def test_the_sounds_are_learnable_across_houses_and_clips(world):
    """Nearest centroid on spectrograms of train clips in seen houses, scored on test clips in unseen ones."""
    sensor, rng = AudioSensor(), np.random.default_rng(0)

    def sample(houses, clips, per_category):
        audio, labels = [], []
        for label, category in enumerate(ontology.OBJECTS):
            for _ in range(per_category):
                index = int(rng.choice(houses))
                house = world.house(index)
                heard, _ = sensor.render(
                    index,
                    house,
                    int(rng.integers(len(house.objects))),
                    int(rng.integers(house.nav.num_nodes)),
                    int(rng.integers(4)),
                    category,
                    int(rng.choice(clips)),
                    int(rng.integers(60)),
                )
                audio.append(heard)
                labels.append(label)
        spectrogram, _ = binaural_spectrogram(torch.from_numpy(np.stack(audio)))
        mel = spectrogram[:, :2].numpy()
        shape = mel.mean(axis=(1, 3))
        features = np.concatenate([shape - shape.mean(1, keepdims=True), mel.std(axis=3).mean(1)], 1)
        return features, np.array(labels)

    train, train_labels = sample(world.house_indices("seen"), ontology.clip_indices("train"), 8)
    test, test_labels = sample(world.house_indices("unseen"), ontology.clip_indices("test"), 5)
    mean, scale = train.mean(0), train.std(0) + 1e-6
    train, test = (train - mean) / scale, (test - mean) / scale
    centroids = np.stack([train[train_labels == c].mean(0) for c in range(ontology.NUM_OBJECTS)])
    predicted = np.argmin(((test[:, None] - centroids[None]) ** 2).sum(-1), axis=1)
    assert (predicted == test_labels).mean() >= 0.5  # chance is 1/21


def _env(world, episodes, num_envs=2, sensors=None, **kwargs):
    sensors = [s for s in default_sensors() if not isinstance(s, VisionSensor)] if sensors is None else sensors
    return SemanticAudioVisualNavEnv(num_envs, world=world, episodes=FixedEpisodes(episodes), sensors=sensors, **kwargs)


def test_audio_is_exactly_zero_after_the_sound_and_drr_with_it(world):
    episodes = build_episode_set(world, "val", num_episodes=6)
    env = _env(world, episodes, num_envs=3, max_steps=60)
    td = env.reset()
    for _ in range(45):
        on = td[keys.SOUND_ON].reshape(-1)
        audio, ratio = td[keys.AUDIO], td[keys.DRR].reshape(-1)
        assert (audio[~on] == 0).all() and (ratio[~on] == 0).all()
        assert (audio[on].abs().amax(dim=(-1, -2)) > 0).all() and ((ratio[on] > 0) & (ratio[on] <= 1)).all()
        td = env.step_and_maybe_reset(td.set(keys.ACTION, torch.full((3,), TURN_LEFT)))[1]
    assert not td[keys.SOUND_ON].all()  # durations are mostly under 45 steps: silence was seen


def test_audio_is_computed_afresh_not_replayed(world):
    sensor = AudioSensor()
    episodes = build_episode_set(world, "val", num_episodes=60)
    # one whose clip does not loop back to the same second within four steps
    episodes.episodes = [
        e for e in episodes if e.duration >= 10 and sensor.sounds.clip_seconds(e.object_category, e.clip) % 4
    ][:1]
    env = _env(world, episodes, num_envs=1, sensors=[*default_sensors()[:3], sensor])  # pose, category, id
    td = env.reset()
    first = td[keys.AUDIO].clone()
    for _ in range(4):  # four left turns: the same place and heading, four seconds later
        td = env.step_and_maybe_reset(td.set(keys.ACTION, torch.tensor([TURN_LEFT])))[1]
    assert not torch.equal(td[keys.AUDIO], first)
    again = _env(world, episodes, num_envs=1).reset()[keys.AUDIO]
    assert torch.equal(again, first)  # and the same moment of the same episode sounds the same


def test_the_gcc_phat_peak_moves_to_the_other_side_after_a_half_turn(world):
    sensor = AudioSensor()
    index, house = next(
        (i, world.house(i)) for i in range(10) if any(r.region == "bedroom" for r in world.house(i).rooms)
    )
    # a receiver in a bedroom (damped: the direct sound stands out), the source a metre or two to its left
    rooms = house.room_of_node(np.arange(house.nav.num_nodes))
    found = None
    for obj, o in enumerate(house.objects):
        if house.rooms[o.room].region != "bedroom":
            continue
        for node in np.nonzero(rooms == o.room)[0]:
            delta = np.array(o.center[:2]) - house.nav.positions[node]
            lateral = np.sin(np.arctan2(delta[1], delta[0]) - HEADING_ANGLES)
            if 0.8 < np.hypot(*delta) < 2.5 and lateral.max() > 0.9:
                found = obj, int(node), int(np.argmax(lateral))
                break
        if found:
            break
    obj, node, h = found
    left, _ = sensor.render(index, house, obj, node, h, "tv_monitor", 20, 3)
    right, _ = sensor.render(index, house, obj, node, (h + 2) % 4, "tv_monitor", 20, 3)
    gcc = binaural_spectrogram(torch.from_numpy(np.stack([left, right])))[0][:, 2].mean(-1)  # [2, 65]
    lag = gcc.argmax(-1) - 32
    assert lag[0] > 0 > lag[1]  # the left ear hears it first, then, turned round, the right one
    np.testing.assert_array_equal(right, left[::-1])


def test_the_sensor_plays_a_users_wav_clips(tmp_path, world):
    rate = 22050
    t = np.arange(2 * rate) / rate
    for i, category in enumerate(ontology.OBJECTS):
        (tmp_path / category).mkdir()
        tone = (0.3 * np.sin(2 * np.pi * (200 + 40 * i) * t) * 32767).astype(np.int16)
        wavfile.write(tmp_path / category / "a.wav", rate, np.stack([tone, tone], axis=1))
    sounds = load_clip_folder(tmp_path)
    episodes = build_episode_set(world, "val", num_episodes=2)
    for e in range(len(episodes.episodes)):  # user folders may hold one clip per category
        episodes.episodes[e] = type(episodes.episodes[e])(**{**episodes.episodes[e].__dict__, "clip": 0})
    sensors = [s for s in default_sensors() if not isinstance(s, (AudioSensor, VisionSensor))] + [AudioSensor(sounds)]
    td = _env(world, episodes, num_envs=2, sensors=sensors).reset()
    assert td[keys.AUDIO].shape == (2, 2, 16000) and td[keys.AUDIO].abs().amax() > 0


def test_the_batched_sensor_hears_what_render_computes_row_by_row(world):
    """Every miss of a step shares one FFT call; a row of the batch must still be exactly its own sound,
    with the ears swapped at headings 2 and 3, from cold caches, from warm ones, and for two rows that ask
    for the same spectra in one step."""
    episodes = build_episode_set(world, "val", num_episodes=4)
    episodes.episodes = [episodes.episodes[0], episodes.episodes[0], *episodes.episodes[1:3]]  # rows 0, 1 alike
    sensor = AudioSensor()
    env = _env(world, episodes, num_envs=4, sensors=[*default_sensors()[:3], sensor])
    td, headings, checked = env.reset(), set(), 0
    for _ in range(3):
        task = env.task
        for row in np.nonzero(task.sound_on(np.arange(4)))[0]:
            episode = task.episodes[row]
            expected, ratio = AudioSensor().render(  # a fresh sensor: its own caches, one row at a time
                int(task.house_index[row]),
                task.house(row),
                episode.goal_object,
                int(task.node[row]),
                int(task.heading[row]),
                episode.object_category,
                episode.clip,
                episode.offset + int(task.t[row]),
            )
            torch.testing.assert_close(td[keys.AUDIO][row], torch.from_numpy(expected), rtol=1e-4, atol=1e-7)
            checked += 1
            assert td[keys.DRR][row, 0].item() == pytest.approx(ratio, rel=1e-6)
            headings.add(int(task.heading[row]))
        td = env.step_and_maybe_reset(td.set(keys.ACTION, torch.tensor([TURN_LEFT, TURN_LEFT, 1, TURN_LEFT])))[1]
    assert torch.equal(td[keys.AUDIO][0], td[keys.AUDIO][1])
    audio, ratio = sensor.render_many([])
    assert audio.shape == (0, 2, 16000) and ratio.shape == (0,)
    assert checked >= 8 and headings & {0, 1} and headings & {2, 3}  # both ear orders were checked
