"""Stage 1 of the two-stage schedule as a recipe config and one call: memory S = 1, everything trains.

``Stage1Config`` is what ``recipes/stage1.py`` reads (``ksaven/configs/stage1.yaml`` mirrors its defaults, a
small config for CPU runs; ``stage1_paper.yaml`` is the paper's scale, for GPUs). ``run_stage1`` checks the
pretrained classifier checkpoints exist, builds the network of the variant and the env pipeline, and trains
with :func:`ksaven.train.ppo.train_ppo`.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import torch

from ksaven import ontology
from ksaven.checkpoints import load_checkpoint
from ksaven.config import config_dict, start_run
from ksaven.evaluate.trained import PeriodicEvaluation
from ksaven.modules.variants import variant
from ksaven.sensors.sounds import family_assignment
from ksaven.soundspaces.world import make_world
from ksaven.train.env import make_agent_env, worker_num_envs
from ksaven.train.policy import build_network
from ksaven.train.ppo import PPOConfig, train_ppo
from ksaven.world import build_episode_set


@dataclasses.dataclass
class AgentModelConfig:
    d_model: int = 64  # SAVi: 256
    heads: int = 4  # SAVi: 8
    encoder_layers: int = 1
    decoder_layers: int = 1
    vision_kind: str = "cnn"  # cnn (CPU) or resnet (SAVi)
    audio_kind: str = "cnn"
    location_width: int = 16
    hidden: int = 128  # the GRU of the AudioGoal baselines
    ears: str = "mid-side"  # the audio networks read mid + side (ksaven.modules.encoders); left-right: the paper's
    #: the vision encoder reads the whole view averaged down to 64 x 64 (SAVi's resize of a square frame); crop:
    #: its central 64 x 64, where a goal near the view's edge is lost
    view: str = "resize"
    #: what the policy hears while the sound is off: "live" (silence, the paper's) or "held" (the last second that
    #: sounded and where it was heard; a memory of one entry keeps nothing else of the sound once it stops)
    heard: str = "live"
    #: the graph the GENs read: "paper" (the appendix's tables) or a triples file (.csv / .jsonl) from `ksaven kg
    #: build` or a user's; checkpoints carry it (each GEN's adjacency buffer)
    knowledge_graph: str = "paper"
    #: "" trains the location predictor with the agent (the paper's); a checkpoint of `ksaven pretrain locator`
    #: loads one trained offline on far more spectrograms than episodes hear, and freezes it (docs/learning.md)
    locator_checkpoint: str = ""
    #: the GENs' initialisation: "torch" (PyTorch's default, under which the graph vector barely varies with the
    #: scores) or "glorot" (Kipf's, the score's weight as wide as the embedding's norm; no better at the
    #: quickstart's budget, docs/learning.md)
    gen_init: str = "torch"


#: The small config's PPO, for laptop budgets: four epochs of four minibatches at 5e-4, the settings with which
#: ``benchmarks/learning_diagnostic.py``'s agent learns in 32k frames once it knows where the goal is (SAVi's
#: two of two at 2.5e-4, kept by the paper configs, have not been tried with the curriculum).
SMALL_PPO = dict(epochs=4, minibatches=4, lr=5e-4)
#: The small config's start-distance curriculum (``ksaven.train.curriculum``): starts within 6 m for the first
#: quarter of stage 1, within 10 m for the second, then the paper's.
SMALL_CURRICULUM = [[0.25, 6.0], [0.5, 10.0]]


def small_ppo(total_frames: int, curriculum=None, **overrides) -> PPOConfig:
    """The small config's PPO settings (:data:`SMALL_PPO`) for a run of ``total_frames``."""
    return PPOConfig(
        total_frames=total_frames,
        **{**SMALL_PPO, **overrides},
        curriculum=[list(stage) for stage in (curriculum or [])],
    )


@dataclasses.dataclass
class Stage1Config:
    out_dir: str = "ksaven_runs/stage1"
    variant: str = "ksaven"
    audio_checkpoint: str = "ksaven_runs/pretrain_audio/best.pt"  # from recipes/pretrain_audio.py
    vision_checkpoint: str = "ksaven_runs/pretrain_vision/best.pt"  # from recipes/pretrain_vision.py (GEN^v variants)
    num_envs: int = 16  # 16 envs collect twice as fast as 4 on 2 cores (benchmarks/train_throughput.py)
    max_steps: int = 500
    world_seed: int = 0
    num_houses: int = ontology.NUM_HOUSES
    data: str = ""  # "": ksaven's houses; soundspaces:ROOT: a SoundSpaces 1 data root (docs/soundspaces.md)
    families: str = "default"  # the env's sounds: default, or shuffled (the control; its audio classifier too)
    #: a stage-0 checkpoint (recipes/stage0.py, the oracle imitated) whose weights stage 1 starts from; "": fresh
    init_checkpoint: str = ""
    model: AgentModelConfig = dataclasses.field(default_factory=AgentModelConfig)
    ppo: PPOConfig = dataclasses.field(default_factory=lambda: small_ppo(128_000, SMALL_CURRICULUM))


def _checkpoint(path: str, option: str, recipe: str) -> str:
    """``path``, checked to be the classifier ``option`` names (``recipe`` trains it)."""
    if not Path(path).exists():
        raise FileNotFoundError(
            f"{option}={path} does not exist; train it with `python recipes/{recipe}.py` "
            f"or point {option}=... at a checkpoint"
        )
    kind = recipe.removeprefix("pretrain_") + "_classifier"
    found = load_checkpoint(path).get("kind")
    if found != kind:
        raise ValueError(
            f"{option}={path} holds a {found!r} checkpoint, not the {kind!r} of "
            f"`python recipes/{recipe}.py`: are the audio and vision checkpoints swapped?"
        )
    return path


def periodic_evaluation(config, world, audio: str, vision: str | None, memory_size: int = 1):
    """The evaluation a stage's run makes every ``ppo.eval_every`` updates: ``ppo.eval_episodes`` episodes of
    the val split (seen houses, heard objects, the val clips), or None when ``eval_every`` is 0."""
    if not config.ppo.eval_every:
        return None
    episodes = build_episode_set(world, "val", num_episodes=config.ppo.eval_episodes, seed=config.ppo.seed)
    return PeriodicEvaluation(
        episodes,
        world,
        audio,
        vision,
        memory_size=memory_size,
        num_envs=config.num_envs,
        max_steps=config.max_steps,
        seed=config.ppo.seed,
        families=config.families,
    )


def load_stage0(net, config: Stage1Config) -> None:
    """Load ``config.init_checkpoint``, a stage-0 checkpoint of the same variant and model, into ``net``."""
    path = config.init_checkpoint
    if not Path(path).exists():
        raise FileNotFoundError(
            f"init_checkpoint={path} does not exist; run `python recipes/stage0.py "
            f"variant={config.variant}` first, or init_checkpoint='' to start afresh"
        )
    state = load_checkpoint(path, "ppo")
    if (state.get("variant"), state.get("stage")) != (config.variant, 0):
        raise ValueError(
            f"init_checkpoint={path} is a stage-{state.get('stage', 1)} {state.get('variant')!r} "
            f"checkpoint; stage 1 of {config.variant!r} starts from a stage-0 run of the same variant"
        )
    trained_with = state.get("config", {}).get("model")

    def weights_decide(model: dict) -> dict:  # the weights are loaded over the GENs' init, so it need not match
        return {k: v for k, v in model.items() if k != "gen_init"}

    if trained_with is not None and weights_decide(trained_with) != weights_decide(config_dict(config.model)):
        raise ValueError(
            f"init_checkpoint={path} was trained with model={trained_with}; stage 1 has "
            f"model={config_dict(config.model)}: use the stage-0 run's model settings"
        )
    net.load_state_dict(state["model"])


def run_stage1(
    config: Stage1Config, *, resume: bool | str = False, progress: bool = True, overwrite: bool = False
) -> dict:
    """Train stage 1 of ``config.variant`` (see the module docstring); returns the training summary."""
    spec = variant(config.variant)
    family_assignment(config.families)  # an unknown one is named before anything is built
    torch.manual_seed(config.ppo.seed)  # the initial weights are the seed's
    net = build_network(config.variant, **config_dict(config.model))
    if config.init_checkpoint:
        load_stage0(net, config)
    audio = _checkpoint(config.audio_checkpoint, "audio_checkpoint", "pretrain_audio")
    vision = _checkpoint(config.vision_checkpoint, "vision_checkpoint", "pretrain_vision") if spec.gen_v else None
    world = make_world(config.data, config.world_seed, config.num_houses)
    slots = worker_num_envs(config.num_envs, config.ppo.collector_workers, config.ppo.frames_per_batch)
    make_env = functools.partial(
        make_agent_env,
        slots,
        audio_checkpoint=audio,
        vision_checkpoint=vision,
        world=world,
        seed=config.ppo.seed,
        max_steps=config.max_steps,
        recurrent_size=config.model.hidden if spec.policy == "gru" else 0,
        families=config.families,
        view=config.model.view,
        heard=config.model.heard,
        device=config.ppo.device,
    )
    resume = start_run(config, resume, overwrite)
    return train_ppo(
        net,
        make_env,
        config.ppo,
        config.out_dir,
        resume=resume,
        progress=progress,
        run_config=config_dict(config),
        evaluation=periodic_evaluation(config, world, audio, vision),
    )
