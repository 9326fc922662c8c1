"""The sound-family control in the agents' env: ``families="shuffled"`` plays other sounds in the same
episodes, the same way for the same seed, and a checkpoint's evaluator rebuilds the env it trained in."""

import torch

from ksaven import keys
from ksaven.checkpoints import save_checkpoint
from ksaven.evaluate.evaluator import _agent_sensors
from ksaven.evaluate.trained import load_trained_agent
from ksaven.sensors import AudioSensor
from ksaven.train.env import make_agent_env
from ksaven.train.policy import build_network
from ksaven.world import World


def _heard(families, audio_checkpoint, world, steps=3):
    """The episodes the slots run and the spectrograms of the first ``steps`` observations (fixed actions)."""
    env = make_agent_env(2, audio_checkpoint=audio_checkpoint, world=world, seed=0, families=families)
    td = env.reset()
    episodes = [(ep.scene_id, ep.object_category, ep.episode_id) for ep in env.base_env.task.episodes]
    heard = [td[keys.SPECTROGRAM].clone()]
    for _ in range(steps - 1):
        td = env.step(td.set(keys.ACTION, torch.ones(2, dtype=torch.int64)))
        td = td["next"]
        heard.append(td[keys.SPECTROGRAM].clone())
    return episodes, torch.stack(heard)


def test_shuffled_families_play_other_sounds_in_the_same_episodes(fake_checkpoints):
    world = World(num_houses=6)
    default_episodes, default = _heard("default", fake_checkpoints[0], world)
    shuffled_episodes, shuffled = _heard("shuffled", fake_checkpoints[0], world)
    again_episodes, again = _heard("shuffled", fake_checkpoints[0], world)
    assert shuffled_episodes == default_episodes == again_episodes  # the same episodes, sounding otherwise
    assert not torch.allclose(shuffled, default)
    assert torch.equal(shuffled, again)  # the same seed: the same sounds, bit for bit


def test_a_shuffled_checkpoint_is_evaluated_with_the_sounds_it_trained_with(tmp_path, fake_checkpoints):
    model = {"d_model": 16, "heads": 2, "location_width": 4, "hidden": 16, "ears": "mid-side"}
    net = build_network("savi", **model)
    for families in ("shuffled", None):  # None: a checkpoint written before the option (the default sounds)
        config = {"variant": "savi", "model": model, "audio_checkpoint": str(fake_checkpoints[0])}
        if families:
            config["families"] = families
        path = save_checkpoint(
            tmp_path / f"{families}.pt",
            {"model": net.state_dict(), "variant": "savi", "stage": 1, "config": config},
            "ppo",
        )
        agent = load_trained_agent(path)
        (audio,) = [s for s in _agent_sensors(agent) if isinstance(s, AudioSensor)]
        assert agent.families == audio.sounds.families == (families or "default")
        assert agent.info.get("families") == families  # default sounds leave the evaluation's tag as it was
