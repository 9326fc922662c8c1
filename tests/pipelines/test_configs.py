"""ksaven.pipelines.configs: the classifiers' configs carry the scale, and a variant's stages chain their
checkpoints (stage 1 from stage 0, stage 2 from stage 1 or, without one, from stage 0)."""

import pytest

from ksaven.pipelines.configs import audio_pretrain_config, stage_configs, vision_pretrain_config
from ksaven.train.stage1 import AgentModelConfig

WORLD = dict(world_seed=3, num_houses=6)
STAGES = dict(
    audio_checkpoint="a.pt",
    vision_checkpoint="",
    num_envs=4,
    frames_per_batch=24,
    memory_size=5,
    ppo=dict(eval_every=0, checkpoint_every=7, seed=2),
    stage1_ppo=dict(epochs=4, lr=5e-4, curriculum=[[0.5, 6.0]]),
    **WORLD,
)


def test_the_classifiers_carry_the_world_and_the_scale(tmp_path):
    audio = audio_pretrain_config(tmp_path / "a", spectrograms=10, epochs=2, patience=1, families="shuffled", **WORLD)
    assert (audio.data.train, audio.data.val, audio.data.test, audio.data.unheard) == (10, 2, 2, 2)
    assert (audio.data.shard_size, audio.data.families, audio.data.world_seed, audio.train.patience) == (
        10,
        "shuffled",
        3,
        1,
    )
    assert audio_pretrain_config(tmp_path, spectrograms=3, epochs=1, patience=1, **WORLD).data.val == 1
    vision = vision_pretrain_config(tmp_path / "v", tmp_path / "views", epochs=5, patience=2, width=8, **WORLD)
    assert (vision.data_dir, vision.data.num_houses, vision.model.width) == (str(tmp_path / "views"), 6, 8)
    assert (vision.train.epochs, vision.train.patience, vision.train.batch_size) == (5, 2, 64)


def test_the_stages_chain_their_checkpoints(tmp_path):
    model = AgentModelConfig(d_model=16)
    out = stage_configs(tmp_path, "savi", {0: 96, 1: 48, 2: 24}, imitation={"epochs": 3}, model=model, **STAGES)
    assert list(out) == [0, 1, 2]
    assert out[0].out_dir == str(tmp_path / "stage0") and out[0].imitation.epochs == 3
    assert (out[0].imitation.total_frames, out[0].imitation.frames_per_batch) == (96, 24)
    assert out[1].init_checkpoint == str(tmp_path / "stage0" / "last.pt")
    assert out[2].stage1_checkpoint == str(tmp_path / "stage1" / "last.pt") and out[2].memory_size == 5
    assert (out[1].ppo.epochs, out[1].ppo.lr, out[1].ppo.curriculum, out[1].ppo.checkpoint_every) == (
        4,
        5e-4,
        [[0.5, 6.0]],
        7,
    )
    assert (out[2].ppo.epochs, out[2].ppo.curriculum, out[2].ppo.seed, out[2].ppo.total_frames) == (2, [], 2, 24)
    assert all(out[s].model == model and out[s].model is not model for s in out)  # a copy each
    assert out[1].ppo.curriculum is not STAGES["stage1_ppo"]["curriculum"]
    assert {out[s].num_houses for s in out} == {6} and {out[s].audio_checkpoint for s in out} == {"a.pt"}

    fresh = stage_configs(tmp_path, "savi", {0: 0, 1: 48, 2: 24}, **STAGES)
    assert list(fresh) == [1, 2] and fresh[1].init_checkpoint == "" and fresh[1].model == AgentModelConfig()
    skip = stage_configs(tmp_path, "savi", {0: 96, 2: 24}, **STAGES)
    assert skip[2].stage1_checkpoint == str(tmp_path / "stage0" / "last.pt")
    gru = stage_configs(tmp_path, "audiogoal", {1: 72}, max_steps=9, families="shuffled", **STAGES)
    assert list(gru) == [1] and (gru[1].max_steps, gru[1].families) == (9, "shuffled")


def test_a_stage_2_with_nothing_to_start_from_and_an_unknown_stage_are_named(tmp_path):
    with pytest.raises(ValueError, match="stage 2 starts from a stage 0 or a stage 1"):
        stage_configs(tmp_path, "savi", {0: 0, 2: 24}, **STAGES)
    with pytest.raises(ValueError, match=r"no stage \[3\]"):
        stage_configs(tmp_path, "savi", {1: 24, 3: 24}, **STAGES)
