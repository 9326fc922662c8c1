"""Stage 2 from a stage-1 checkpoint: the memory, what it freezes, and the errors it names."""

import dataclasses

import pytest
import torch

from ksaven.checkpoints import load_checkpoint
from ksaven.config import load_config
from ksaven.train.policy import build_network
from ksaven.train.ppo import PPOConfig
from ksaven.train.stage1 import AgentModelConfig, Stage1Config, run_stage1
from ksaven.train.stage2 import Stage2Config, freeze_for_stage2, run_stage2

MODEL = AgentModelConfig(d_model=16, heads=2, location_width=4)
TINY_PPO = PPOConfig(total_frames=16, frames_per_batch=16, logger="")


@pytest.fixture(scope="module")
def stage1(tmp_path_factory, fake_checkpoints):
    out = tmp_path_factory.mktemp("stage1")
    config = Stage1Config(
        out_dir=str(out),
        audio_checkpoint=str(fake_checkpoints[0]),
        vision_checkpoint=str(fake_checkpoints[1]),
        num_envs=2,
        max_steps=8,
        num_houses=6,
        model=MODEL,
        ppo=TINY_PPO,
    )
    run_stage1(config, progress=False)
    return config


def stage2_config(stage1, out, **changes):
    base = Stage2Config(
        out_dir=str(out),
        stage1_checkpoint=f"{stage1.out_dir}/last.pt",
        memory_size=4,
        audio_checkpoint=stage1.audio_checkpoint,
        vision_checkpoint=stage1.vision_checkpoint,
        num_envs=2,
        max_steps=8,
        num_houses=6,
        model=MODEL,
        ppo=TINY_PPO,
    )
    return dataclasses.replace(base, **changes)


def test_freezing_entry_or_vision():
    net = build_network("ksaven", d_model=16, heads=2, location_width=4)
    frozen = freeze_for_stage2(net, "entry")
    assert frozen and all(n.startswith("entry.") for n in frozen)
    assert any(n.startswith("entry.audio.") for n in frozen) and any(n.startswith("entry.action.") for n in frozen)
    net = build_network("ksaven", d_model=16, heads=2, location_width=4)
    literal = freeze_for_stage2(net, "vision")
    assert any(n.startswith("entry.gen_v.") for n in literal) and not any(n.startswith("entry.audio.") for n in literal)
    with pytest.raises(ValueError, match="freeze='all'"):
        freeze_for_stage2(net, "all")


def test_stage2_trains_what_is_not_frozen(stage1, tmp_path):
    start = load_checkpoint(f"{stage1.out_dir}/last.pt", "ppo")["model"]
    summary = run_stage2(stage2_config(stage1, tmp_path / "s2"), progress=False)
    assert summary["updates"] == 1
    state = load_checkpoint(tmp_path / "s2" / "last.pt", "ppo")
    assert state["stage"] == 2 and state["variant"] == "ksaven"
    assert load_config(Stage2Config, tmp_path / "s2" / "config.yaml").memory_size == 4  # the run folder's config
    after = state["model"]
    entry = [k for k in start if k.startswith("entry.") and start[k].is_floating_point()]
    assert all(torch.equal(start[k], after[k]) for k in entry), "stage 2 changed a frozen part"
    assert any(not torch.equal(start[k], after[k]) for k in start if k.startswith("smt."))


def test_stage2_names_what_is_wrong(stage1, tmp_path):
    with pytest.raises(FileNotFoundError, match="stage1_checkpoint=.*recipes/stage1.py"):
        run_stage2(stage2_config(stage1, tmp_path / "a", stage1_checkpoint=str(tmp_path / "none.pt")), progress=False)
    with pytest.raises(ValueError, match="'ksaven' checkpoint; stage 2 of 'savi'"):
        run_stage2(stage2_config(stage1, tmp_path / "b", variant="savi"), progress=False)
    with pytest.raises(ValueError, match="trained with families=default; stage 2 has families=shuffled"):
        run_stage2(stage2_config(stage1, tmp_path / "e", families="shuffled"), progress=False)
    with pytest.raises(ValueError, match="memory_size=1"):
        run_stage2(stage2_config(stage1, tmp_path / "c", memory_size=1), progress=False)
    with pytest.raises(ValueError, match="does not fit model"):
        run_stage2(
            stage2_config(stage1, tmp_path / "d", model=AgentModelConfig(d_model=32, heads=2, location_width=4)),
            progress=False,
        )


def test_stage2_collects_with_worker_processes_and_names_a_bad_split(stage1, tmp_path):
    """Stage 2's env factory carries the frozen GEN^v to the MultiSyncCollector's workers (its own copy: the
    policy's own module reaches them as meta tensors)."""
    ppo = dataclasses.replace(TINY_PPO, total_frames=32, collector_workers=2)
    summary = run_stage2(stage2_config(stage1, tmp_path / "w", num_envs=4, ppo=ppo), progress=False)
    assert summary["frames"] == 32 and torch.isfinite(torch.tensor(summary["train/loss_objective"]))
    with pytest.raises(ValueError, match="num_envs=3 cannot be shared by ppo.collector_workers=2"):
        run_stage2(stage2_config(stage1, tmp_path / "x", num_envs=3, ppo=ppo), progress=False)
    with pytest.raises(ValueError, match="ppo.frames_per_batch=16 is not a whole number of steps of num_envs=6"):
        run_stage2(stage2_config(stage1, tmp_path / "y", num_envs=6, ppo=ppo), progress=False)


def test_stage2_by_imitation_learns_with_the_memory_and_keeps_the_entry_frozen(stage1, tmp_path):
    """trainer=imitation: DAgger with the stage-2 memory; each stored frame keeps the memory it read, so the
    labelled frames train the SMT's attention over past entries while the entry stays exactly as it was."""
    from ksaven.evaluate.trained import load_trained_agent
    from ksaven.train.imitation import ImitationConfig

    imitation = ImitationConfig(
        total_frames=32, frames_per_batch=16, teacher=[1.0, 0.0], epochs=3, batch_size=8, logger=""
    )
    start = load_checkpoint(f"{stage1.out_dir}/last.pt", "ppo")["model"]
    config = stage2_config(stage1, tmp_path / "im", trainer="imitation", imitation=imitation)
    summary = run_stage2(config, progress=False)
    assert summary["rounds"] == 2 and summary["train/buffer_frames"] == 32.0
    state = load_checkpoint(tmp_path / "im" / "last.pt", "ppo")
    assert state["stage"] == 2 and state["config"]["trainer"] == "imitation"
    after = state["model"]
    assert all(torch.equal(start[k], after[k]) for k in start if k.startswith("entry."))
    assert any(not torch.equal(start[k], after[k]) for k in start if k.startswith("smt."))
    assert load_trained_agent(tmp_path / "im" / "last.pt").memory_size == 4
    with pytest.raises(ValueError, match="trainer='dagger'"):
        run_stage2(stage2_config(stage1, tmp_path / "bad", trainer="dagger"), progress=False)
    odd = dataclasses.replace(imitation, frames_per_batch=15)
    with pytest.raises(ValueError, match="imitation.frames_per_batch=15 is not a whole number of steps of num_envs=2"):
        run_stage2(stage2_config(stage1, tmp_path / "odd", trainer="imitation", imitation=odd), progress=False)
    assert not (tmp_path / "odd").exists()
