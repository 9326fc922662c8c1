"""The recipe configs a pipeline runs: a world's two classifiers (``recipes/pretrain_audio.py``,
``recipes/pretrain_vision.py``) and a variant's stages (``recipes/stage0.py``, ``stage1.py``, ``stage2.py``),
chained: stage 1 starts from stage 0's ``last.pt`` when there is a stage 0, stage 2 from stage 1's (or, without a
stage 1, from stage 0's). The quickstart and the experiment grid build their steps with these, each with its
own folders and scale.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ksaven.pretrain.audio import AudioDataConfig, AudioModelConfig, AudioPretrainConfig
from ksaven.pretrain.loop import TrainConfig
from ksaven.pretrain.vision import VisionDataConfig, VisionModelConfig, VisionPretrainConfig
from ksaven.train.imitation import ImitationConfig
from ksaven.train.ppo import PPOConfig
from ksaven.train.stage0 import Stage0Config
from ksaven.train.stage1 import AgentModelConfig, Stage1Config
from ksaven.train.stage2 import Stage2Config

#: The stages a variant can train, in the order they run.
STAGES = (0, 1, 2)


def audio_pretrain_config(
    out_dir: str | Path,
    *,
    world_seed: int,
    num_houses: int,
    spectrograms: int,
    epochs: int,
    patience: int,
    protocol: str = AudioDataConfig.protocol,
    families: str = AudioDataConfig.families,
    workers: int = AudioDataConfig.workers,
    width: int = AudioModelConfig.width,
) -> AudioPretrainConfig:
    """The audio classifier of a world: ``spectrograms`` training spectrograms and a quarter as many (at least
    one) in each of the val, test and unheard sets, ``epochs`` epochs stopped after ``patience`` without a better
    validation loss."""
    quarter = max(1, spectrograms // 4)
    return AudioPretrainConfig(
        out_dir=str(out_dir),
        data=AudioDataConfig(
            protocol=protocol,
            families=families,
            train=spectrograms,
            val=quarter,
            test=quarter,
            unheard=quarter,
            shard_size=min(AudioDataConfig.shard_size, spectrograms),
            workers=workers,
            world_seed=world_seed,
            num_houses=num_houses,
        ),
        model=AudioModelConfig(width=width),
        train=TrainConfig(epochs=epochs, patience=patience),
    )


def vision_pretrain_config(
    out_dir: str | Path,
    data_dir: str | Path,
    *,
    world_seed: int,
    num_houses: int,
    epochs: int,
    patience: int,
    protocol: str = VisionDataConfig.protocol,
    width: int = VisionModelConfig.width,
) -> VisionPretrainConfig:
    """The vision classifier of a world, its views under ``data_dir``: ``epochs`` epochs of minibatches of 64,
    stopped after ``patience`` without a better validation loss."""
    return VisionPretrainConfig(
        out_dir=str(out_dir),
        data_dir=str(data_dir),
        data=VisionDataConfig(protocol=protocol, world_seed=world_seed, num_houses=num_houses),
        model=VisionModelConfig(width=width),
        train=TrainConfig(epochs=epochs, patience=patience, batch_size=64),
    )


def stage_configs(
    directory: str | Path,
    variant: str,
    frames: dict[int, int],
    *,
    audio_checkpoint: str,
    vision_checkpoint: str,
    world_seed: int,
    num_houses: int,
    num_envs: int,
    frames_per_batch: int,
    memory_size: int,
    ppo: dict,
    stage1_ppo: dict,
    imitation: dict | None = None,
    model: AgentModelConfig | None = None,
    **agent,
) -> dict[int, Stage0Config | Stage1Config | Stage2Config]:
    """``{stage: its config}`` of ``variant``, each stage writing to ``directory/stage<k>``, for the stages that
    ``frames`` (``{stage: frames}``) gives frames (a stage of 0 frames is left out).

    Every stage reads the classifiers ``audio_checkpoint`` and ``vision_checkpoint`` ("" where the variant does
    not look) in the world ``(world_seed, num_houses)`` with ``num_envs`` envs and batches of
    ``frames_per_batch`` frames. ``ppo`` holds the ``PPOConfig`` fields of both PPO stages (``eval_every``,
    ``checkpoint_every``, ``seed``, ...), ``stage1_ppo`` stage 1's own (``epochs``, ``minibatches``, ``lr``,
    ``curriculum``; stage 2 keeps ``PPOConfig``'s); ``imitation`` the ``ImitationConfig`` fields of stage 0 past its
    frames; ``memory_size`` is stage 2's scene memory. ``model`` (default: ``AgentModelConfig()``) and ``agent``
    (``max_steps``, ``families``) go to every stage, each stage with a copy of the model.
    """
    directory = Path(directory)
    frames = {stage: n for stage, n in frames.items() if n}
    unknown = sorted(set(frames) - set(STAGES))
    if unknown:
        raise ValueError(f"frames: no stage {unknown}; the stages are {STAGES}")
    if 2 in frames and not (0 in frames or 1 in frames):
        raise ValueError(f"{variant}: stage 2 starts from a stage 0 or a stage 1; give one of them frames")
    last = {stage: str(directory / f"stage{stage}" / "last.pt") for stage in STAGES}
    model = model if model is not None else AgentModelConfig()
    shared = dict(
        variant=variant,
        num_envs=num_envs,
        audio_checkpoint=audio_checkpoint,
        vision_checkpoint=vision_checkpoint,
        world_seed=world_seed,
        num_houses=num_houses,
        **agent,
    )
    out: dict = {}
    if 0 in frames:
        out[0] = Stage0Config(
            out_dir=str(directory / "stage0"),
            model=dataclasses.replace(model),
            imitation=ImitationConfig(total_frames=frames[0], frames_per_batch=frames_per_batch, **(imitation or {})),
            **shared,
        )
    if 1 in frames:
        own = {**stage1_ppo, "curriculum": [list(step) for step in stage1_ppo.get("curriculum", [])]}
        out[1] = Stage1Config(
            out_dir=str(directory / "stage1"),
            init_checkpoint=last[0] if 0 in frames else "",
            model=dataclasses.replace(model),
            ppo=PPOConfig(total_frames=frames[1], frames_per_batch=frames_per_batch, **ppo, **own),
            **shared,
        )
    if 2 in frames:
        out[2] = Stage2Config(
            out_dir=str(directory / "stage2"),
            stage1_checkpoint=last[1] if 1 in frames else last[0],
            memory_size=memory_size,
            model=dataclasses.replace(model),
            ppo=PPOConfig(total_frames=frames[2], frames_per_batch=frames_per_batch, **ppo),
            **shared,
        )
    return out
