"""Stage 2 of the two-stage schedule: start from stage 1, a scene memory of ``memory_size`` entries (150 in
the paper), and what feeds the memory entry frozen.

``freeze="entry"`` (the default, as SAVi's code does) freezes everything that makes a memory entry — the
vision encoder, GEN^v, the audio encoder and the action embedding — so the entries a rollout stores are the
ones the network would compute again, exactly. ``freeze="vision"`` is the paper's literal reading (only
f_e^v and GEN^v frozen); the audio encoder and action embedding then go on training, and stored entries are
stale by construction (the policy attends over entries an older network made). GEN^b, the location
predictor, the SMT and the heads train in both. GEN^v, frozen in both, moves into the env (a copy of the
stage-1 GEN^v): its 64 features are a function of the view, so a sensor computes them once per view of a
house from the vision classifier's per-view scores and gathers them (``ksaven.train.env.gen_view_sensor``;
``vision_scores="per_step"`` runs a ``GraphEmbedding`` transform on each step's scores instead). Rollouts
store the 64 features and the PPO epochs do not run GEN^v again.

``trainer="imitation"`` trains the same stage by DAgger on the oracle's labels (``ksaven.train.imitation``,
stage 0's trainer) instead of PPO: each stored frame keeps the memory it read, so the policy learns to attend
over its past entries from the teacher's actions. Not the paper's; docs/learning.md has what it measured.

``Stage2Config`` is what ``recipes/stage2.py`` reads (``ksaven/configs/stage2.yaml`` mirrors its defaults).
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

from ksaven import ontology
from ksaven.checkpoints import load_checkpoint
from ksaven.config import config_dict, start_run
from ksaven.modules.variants import variant
from ksaven.soundspaces.world import make_world
from ksaven.train.env import frozen_copy, make_agent_env, worker_num_envs
from ksaven.train.imitation import ImitationConfig, check_imitation, train_imitation
from ksaven.train.policy import build_network
from ksaven.train.ppo import PPOConfig, train_ppo
from ksaven.train.stage1 import AgentModelConfig, _checkpoint, periodic_evaluation

FREEZE = ("entry", "vision")
TRAINERS = ("ppo", "imitation")


@dataclasses.dataclass
class Stage2Config:
    out_dir: str = "ksaven_runs/stage2"
    #: what stage 2 starts from: a stage-1 checkpoint, or a stage-0 one (recipes/stage0.py) to skip stage 1
    stage1_checkpoint: str = "ksaven_runs/stage1/last.pt"
    variant: str = "ksaven"  # must be the stage-1 checkpoint's
    memory_size: int = 16  # the paper: 150 (the small config keeps CPU runs fast)
    freeze: str = "entry"  # entry (SAVi's code: everything feeding the memory entry) or vision (the paper's text)
    audio_checkpoint: str = "ksaven_runs/pretrain_audio/best.pt"
    vision_checkpoint: str = "ksaven_runs/pretrain_vision/best.pt"
    num_envs: int = 16  # 16 envs collect twice as fast as 4 on 2 cores (benchmarks/train_throughput.py)
    max_steps: int = 500
    world_seed: int = 0
    num_houses: int = ontology.NUM_HOUSES
    data: str = ""  # "": ksaven's houses; soundspaces:ROOT: a SoundSpaces 1 data root (docs/soundspaces.md)
    families: str = "default"  # the env's sounds: must be the stage-1 run's
    model: AgentModelConfig = dataclasses.field(default_factory=AgentModelConfig)  # must match stage 1's
    #: SAVi's PPO (2 epochs of 2 minibatches at 2.5e-4): the small config's 4 x 4 at 5e-4 moved the stage-1 policy
    #: too far; 48k frames, as 16k did not win back what the switch to a 16-entry memory costs (docs/training.md)
    ppo: PPOConfig = dataclasses.field(default_factory=lambda: PPOConfig(total_frames=48_000))
    #: ppo (the paper) or imitation: DAgger on the oracle's labels with the memory (``ksaven.train.imitation``)
    trainer: str = "ppo"
    #: the imitation trainer's settings (read only with trainer=imitation; 4 epochs, as it was measured)
    imitation: ImitationConfig = dataclasses.field(
        default_factory=lambda: ImitationConfig(total_frames=16_000, teacher=[0.5, 0.0], epochs=4, batch_size=512)
    )


def freeze_for_stage2(net, freeze: str = "entry") -> list[str]:
    """Set ``requires_grad=False`` on what stage 2 freezes; returns the frozen parameter names."""
    if freeze not in FREEZE:
        raise ValueError(f"freeze={freeze!r}; expected one of {FREEZE}")
    parts = [net.entry] if freeze == "entry" else [net.entry.vision, *([net.entry.gen_v] if net.entry.gen_v else [])]
    for part in parts:
        part.requires_grad_(False)
    return [name for name, p in net.named_parameters() if not p.requires_grad]


def run_stage2(
    config: Stage2Config, *, resume: bool | str = False, progress: bool = True, overwrite: bool = False
) -> dict:
    """Train stage 2 of ``config.variant`` from ``config.stage1_checkpoint``; returns the training summary."""
    spec = variant(config.variant)
    if spec.policy != "smt":
        raise ValueError(f"variant {config.variant!r} has no scene memory: stage 2 is for the SMT agents")
    if config.trainer not in TRAINERS:
        raise ValueError(f"trainer={config.trainer!r}; expected one of {TRAINERS}")
    if config.memory_size < 2:
        raise ValueError(f"memory_size={config.memory_size}; stage 2 needs a memory of at least 2 entries (paper: 150)")
    if not Path(config.stage1_checkpoint).exists():
        raise FileNotFoundError(
            f"stage1_checkpoint={config.stage1_checkpoint} does not exist; run "
            f"`python recipes/stage1.py variant={config.variant}` first or point stage1_checkpoint=... at one"
        )
    state = load_checkpoint(config.stage1_checkpoint, "ppo")
    if state.get("variant") != config.variant or state.get("stage", 1) not in (0, 1):
        raise ValueError(
            f"{config.stage1_checkpoint} is a stage-{state.get('stage', 1)} {state.get('variant')!r} "
            f"checkpoint; stage 2 of {config.variant!r} starts from its own stage 1 (or stage 0)"
        )
    trained_with = state.get("config", {}).get("families", "default")
    if trained_with != config.families:
        raise ValueError(
            f"{config.stage1_checkpoint} was trained with families={trained_with}; stage 2 has "
            f"families={config.families}: use the stage-1 run's sounds"
        )
    net = build_network(config.variant, **config_dict(config.model))
    try:
        net.load_state_dict(state["model"])
    except RuntimeError as exc:
        raise ValueError(
            f"{config.stage1_checkpoint} does not fit model={config_dict(config.model)}: use the "
            f"stage-1 run's model settings ({exc})"
        ) from exc
    freeze_for_stage2(net, config.freeze)
    audio = _checkpoint(config.audio_checkpoint, "audio_checkpoint", "pretrain_audio")
    vision = _checkpoint(config.vision_checkpoint, "vision_checkpoint", "pretrain_vision") if spec.gen_v else None
    world = make_world(config.data, config.world_seed, config.num_houses)
    imitation = config.trainer == "imitation"
    if imitation:
        check_imitation(config.imitation, config.num_envs)
    slots = (
        config.num_envs
        if imitation
        else worker_num_envs(config.num_envs, config.ppo.collector_workers, config.ppo.frames_per_batch)
    )
    make_env = functools.partial(
        make_agent_env,
        slots,
        audio_checkpoint=audio,
        vision_checkpoint=vision,
        world=world,
        seed=(config.imitation if imitation else config.ppo).seed,
        max_steps=config.max_steps,
        memory=(config.memory_size, spec.entry_dim),
        gen_v=frozen_copy(net.entry.gen_v),
        families=config.families,
        view=config.model.view,
        heard=config.model.heard,
        device=(config.imitation if imitation else config.ppo).device,
        oracle=imitation,
        oracle_faces_goal=imitation and config.imitation.teacher_faces_goal,
    )  # the imitation's teacher
    if imitation:
        resume = start_run(config, resume, overwrite)
        return train_imitation(
            net,
            make_env,
            config.imitation,
            config.out_dir,
            resume=resume,
            progress=progress,
            run_config=config_dict(config),
            memory_size=config.memory_size,
            stage=2,
        )
    evaluation = periodic_evaluation(config, world, audio, vision, config.memory_size)
    resume = start_run(config, resume, overwrite)
    return train_ppo(
        net,
        make_env,
        config.ppo,
        config.out_dir,
        resume=resume,
        progress=progress,
        run_config=config_dict(config),
        memory_size=config.memory_size,
        stage=2,
        evaluation=evaluation,
    )
