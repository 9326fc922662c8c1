"""Stage 0 as a recipe config and one call: the student imitates the privileged oracle before PPO.

``Stage0Config`` is what ``recipes/stage0.py`` reads (``ksaven/configs/stage0.yaml`` mirrors its defaults).
``run_stage0`` builds the network of the variant and the env pipeline with the ``OracleSensor`` added, and
trains with :func:`ksaven.train.imitation.train_imitation`; stage 1 starts from its ``last.pt``
(``Stage1Config.init_checkpoint``). The paper has no stage 0: its configs leave it out.
"""

from __future__ import annotations

import dataclasses
import functools

import torch

from ksaven import ontology
from ksaven.config import config_dict, start_run
from ksaven.modules.variants import variant
from ksaven.sensors.sounds import family_assignment
from ksaven.soundspaces.world import make_world
from ksaven.train.env import make_agent_env
from ksaven.train.imitation import ImitationConfig, check_imitation, train_imitation
from ksaven.train.policy import build_network
from ksaven.train.stage1 import AgentModelConfig, _checkpoint


@dataclasses.dataclass
class Stage0Config:
    out_dir: str = "ksaven_runs/stage0"
    variant: str = "ksaven"
    audio_checkpoint: str = "ksaven_runs/pretrain_audio/best.pt"  # from recipes/pretrain_audio.py
    vision_checkpoint: str = "ksaven_runs/pretrain_vision/best.pt"  # from recipes/pretrain_vision.py (GEN^v variants)
    num_envs: int = 16
    max_steps: int = 500
    world_seed: int = 0
    num_houses: int = ontology.NUM_HOUSES
    data: str = ""  # "": ksaven's houses; soundspaces:ROOT: a SoundSpaces 1 data root (docs/soundspaces.md)
    families: str = "default"
    model: AgentModelConfig = dataclasses.field(default_factory=AgentModelConfig)
    imitation: ImitationConfig = dataclasses.field(default_factory=ImitationConfig)


def run_stage0(
    config: Stage0Config, *, resume: bool | str = False, progress: bool = True, overwrite: bool = False
) -> dict:
    """Train stage 0 of ``config.variant`` (see the module docstring); returns the training summary."""
    spec = variant(config.variant)
    if spec.policy != "smt":
        raise ValueError(f"variant {config.variant!r} is not an SMT agent; stage 0 trains the SMT agents")
    family_assignment(config.families)
    check_imitation(config.imitation, config.num_envs)
    torch.manual_seed(config.imitation.seed)
    net = build_network(config.variant, **config_dict(config.model))
    audio = _checkpoint(config.audio_checkpoint, "audio_checkpoint", "pretrain_audio")
    vision = _checkpoint(config.vision_checkpoint, "vision_checkpoint", "pretrain_vision") if spec.gen_v else None
    world = make_world(config.data, config.world_seed, config.num_houses)
    make_env = functools.partial(
        make_agent_env,
        config.num_envs,
        audio_checkpoint=audio,
        vision_checkpoint=vision,
        world=world,
        seed=config.imitation.seed,
        max_steps=config.max_steps,
        families=config.families,
        view=config.model.view,
        heard=config.model.heard,
        device=config.imitation.device,
        oracle=True,
        oracle_faces_goal=config.imitation.teacher_faces_goal,
    )
    resume = start_run(config, resume, overwrite)
    return train_imitation(
        net,
        make_env,
        config.imitation,
        config.out_dir,
        resume=resume,
        progress=progress,
        run_config=config_dict(config),
    )
