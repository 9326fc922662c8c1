"""A trained checkpoint evaluates on a SoundSpaces root behind the same transforms as on ksaven's houses."""

import torch

from ksaven.checkpoints import save_checkpoint
from ksaven.evaluate import evaluate
from ksaven.evaluate.trained import load_trained_agent
from ksaven.train.policy import build_network

MODEL = {"d_model": 16, "heads": 2, "location_width": 4, "hidden": 16, "ears": "mid-side"}


def test_a_ksaven_checkpoint_runs_on_the_root(tmp_path, fake_checkpoints, ss_world):
    audio, vision = fake_checkpoints
    torch.manual_seed(1)
    net = build_network("ksaven", **MODEL)
    config = {"variant": "ksaven", "model": MODEL, "audio_checkpoint": str(audio), "vision_checkpoint": str(vision)}
    path = save_checkpoint(
        tmp_path / "last.pt", {"model": net.state_dict(), "variant": "ksaven", "stage": 1, "config": config}, "ppo"
    )
    episodes = ss_world.episode_set("val")
    results = evaluate(
        load_trained_agent(path, seed=0), episodes, world=ss_world, num_envs=2, max_steps=8, progress=False
    )
    assert [r.episode_id for r in results] == [e.episode_id for e in episodes]
    assert all(1 <= r.num_actions <= 8 for r in results)
