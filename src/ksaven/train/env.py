"""``make_agent_env``: the env pipeline a learning agent sees, built from plain values.

    SemanticAudioVisualNavEnv (default sensors: pose, category, episode id, rgb + depth, audio, privileged goal)
      -> BinauralSpectrogram            audio -> spectrogram, silent
      -> ExcludeTransform(audio)        the raw waveform (128 KB a frame) stays out of rollouts
      -> ClassifierScores (audio)       spectrogram -> audio_scores      (a checkpoint of recipes/pretrain_audio.py)
      -> ScoreBelief                    audio_scores -> audio_belief
      -> ClassifierScores (vision)      rgb -> vision_scores             (``vision_scores="per_step"`` only)
      -> GraphEmbedding (stage 2)       vision_scores -> vision_gen       (stage 1's frozen GEN^v, ``per_step`` only)
      -> ObservationNorm                spectrogram standardised per channel (the audio classifier's statistics)
      -> HoldLastSound                  while silent: the last sounding spectrogram, heard_offset (``heard="held"``)
      -> AreaResize (or CentreCrop)     rgb, depth -> 64 x 64, all the policy reads (``view``: resize or crop)
      -> InitTracker + TensorDictPrimer the policy's state keys (``ksaven.train.policy.policy_primers``)

With a ``vision_checkpoint`` the frozen vision classifier's scores come by default from the env itself
(``vision_scores="per_view"``: :func:`agent_sensors` adds a ``ViewFeatureSensor`` that scores every view of a
house once and gathers the scores like the views); ``"per_step"`` scores each step's rgb in the pipeline
instead (``ClassifierScores``, for checking that the two agree, and what other envs' images need). In stage 2
(a ``gen_v``) the frozen GEN^v's output goes the same way: per view, a second ``ViewFeatureSensor`` computes
``vision_gen`` from the scores table once per house (keyed by the classifier checkpoint's content and the
GEN's weights) and there is no ``GraphEmbedding`` transform; per step, ``GraphEmbedding`` runs on each step's
scores.

It lives in ``train`` (not ``envs``) because it adds the policy's state primers: imports run envs -> train.
"""

from __future__ import annotations

import copy
import os

import torch
from torchrl.envs import Compose, DeviceCastTransform, ExcludeTransform, ObservationNorm, TransformedEnv

from ksaven import keys
from ksaven.checkpoints import weights_digest
from ksaven.envs.nav_env import SemanticAudioVisualNavEnv
from ksaven.modules.encoders import VIEWS
from ksaven.modules.entries import check_heard
from ksaven.sensors import OracleSensor, Sensor, VisionSensor, default_sensors
from ksaven.sensors.view_features import ViewFeatureSensor
from ksaven.train.policy import policy_primers
from ksaven.transforms import (
    AreaResize,
    BinauralSpectrogram,
    CentreCrop,
    ClassifierScores,
    FrozenClassifier,
    GraphEmbedding,
    HoldLastSound,
    MuteAudio,
    ScoreBelief,
)
from ksaven.world import World

#: where the vision classifier's scores are computed: once per view of a house (a sensor), or per step (a transform)
VISION_SCORES = ("per_view", "per_step")


def _check_vision_scores(vision_scores: str) -> None:
    if vision_scores not in VISION_SCORES:
        raise ValueError(f"vision_scores={vision_scores!r}; expected one of {VISION_SCORES}")


def agent_sensors(
    families: str = "default",
    *,
    world=None,
    vision_checkpoint: str | os.PathLike | None = None,
    vision_scores: str = "per_view",
    oracle: bool = False,
    oracle_faces_goal: bool = False,
    gen_v=None,
) -> list[Sensor]:
    """The sensors of an agent's env: the default ones of ``world`` (ksaven's houses when None) playing
    ``families``, the frozen vision classifier's per-view scores (``vision_scores="per_view"`` with a
    ``vision_checkpoint``, over the views the vision sensor serves), with ``gen_v`` (stage 2's frozen GEN^v)
    its per-view ``vision_gen`` (:func:`gen_view_sensor`) and, with ``oracle``, the privileged
    ``OracleSensor`` (stage 0's teacher; ``oracle_faces_goal``: its plan ends facing the goal)."""
    _check_vision_scores(vision_scores)
    sensors = default_sensors(families, world=world)
    if vision_checkpoint is not None and vision_scores == "per_view":
        classifier = FrozenClassifier(vision_checkpoint)
        cache = next((s.cache for s in sensors if isinstance(s, VisionSensor)), None)
        scores = ViewFeatureSensor(
            keys.VISION_SCORES,
            classifier,
            classifier.num_outputs,
            classifier.digest,
            cache=cache,
            low=0.0,
            high=1.0,
        )
        sensors.append(scores)
        if gen_v is not None:
            sensors.append(gen_view_sensor(gen_v, scores))
    return sensors + ([OracleSensor(face_goal=oracle_faces_goal)] if oracle else [])


def gen_view_sensor(gen_v, scores: ViewFeatureSensor) -> ViewFeatureSensor:
    """``vision_gen`` per view: the pooled output of (a frozen CPU copy of) ``gen_v`` on each row of the
    ``scores`` sensor's table, what ``GraphEmbedding`` computes per step. Its tables are keyed by the
    classifier's digest and the GEN's weights (``weights_digest``), so another stage-1 GEN^v never reads them."""
    gen = copy.deepcopy(gen_v).cpu().eval().requires_grad_(False)  # the tables are numpy, computed on the CPU
    return ViewFeatureSensor(keys.VISION_GEN, gen.pooled, gen.out_features, f"gen-{weights_digest(gen)}", source=scores)


def agent_transforms(num_envs: int, **options) -> Compose:
    """The transforms above, for an env of batch ``[num_envs]`` with the default sensors (the evaluator puts
    them behind its own env); ``options`` are :func:`agent_transform_list`'s."""
    return Compose(*agent_transform_list(num_envs, **options))


def agent_transform_list(
    num_envs: int,
    *,
    audio_checkpoint: str | os.PathLike,
    vision_checkpoint: str | os.PathLike | None = None,
    recurrent_size: int = 0,
    memory: tuple[int, int] | None = None,
    gen_v=None,
    mute: bool = False,
    view: str = "resize",
    vision_scores: str = "per_step",
    heard: str = "live",
) -> list:
    """The transforms above, in order, for an env of batch ``[num_envs]``; ``recurrent_size`` primes the GRU state of the seq2seq baselines,
    ``memory = (S, E)`` the stage-2 memory; ``gen_v`` (stage 2, the stage-1 network's frozen GEN^v) adds
    ``GraphEmbedding``: vision_scores -> vision_gen, which the stage-2 network reads instead of the scores
    (``"per_step"`` only: per view, the env's sensors serve ``vision_gen``).
    ``mute`` zeroes the waveform first (``MuteAudio``: the control of an agent that hears nothing); ``view`` is
    how the frames become the policy's 64 x 64 (``resize`` or ``crop``, the network's ``model.view``).
    With a ``vision_checkpoint`` the transforms score each step's rgb (``vision_scores="per_step"``, so that
    they work behind any env with the default sensors); ``"per_view"`` leaves the scores (and ``vision_gen``)
    to the env, which must carry :func:`agent_sensors`' per-view sensors (:func:`make_agent_env` does)."""
    if view not in VIEWS:
        raise ValueError(f"view={view!r}; expected one of {VIEWS}")
    check_heard(heard)
    _check_vision_scores(vision_scores)
    audio = ClassifierScores(audio_checkpoint, keys.SPECTROGRAM, keys.AUDIO_SCORES)
    transforms = [BinauralSpectrogram(), ExcludeTransform(keys.AUDIO), audio, ScoreBelief()]
    if mute:
        transforms.insert(0, MuteAudio())
    if vision_checkpoint is not None:
        if vision_scores == "per_step":
            transforms.append(ClassifierScores(vision_checkpoint, keys.RGB, keys.VISION_SCORES))
            if gen_v is not None:
                transforms.append(GraphEmbedding(copy.deepcopy(gen_v)))  # its own frozen copy
    # the policy's spectrogram, standardised per channel with the audio classifier's training statistics (the
    # GCC-PHAT channel's scale is ~0.04, the log-mel channels' ~5: raw, the encoders would not hear direction)
    transforms.append(
        ObservationNorm(
            loc=audio.mean.clone(), scale=audio.std.clone(), in_keys=[keys.SPECTROGRAM], standard_normal=True
        )
    )
    if heard == "held":  # after all that hears the live sound; the location predictor skips silent steps
        transforms.append(HoldLastSound())
    transforms.append(AreaResize() if view == "resize" else CentreCrop())
    transforms.append(policy_primers(num_envs, recurrent_size, memory))
    return transforms


def make_agent_env(
    num_envs: int,
    *,
    audio_checkpoint: str | os.PathLike,
    vision_checkpoint: str | os.PathLike | None = None,
    world: World | None = None,
    episodes=None,
    seed: int = 0,
    max_steps: int = 500,
    recurrent_size: int = 0,
    memory: tuple[int, int] | None = None,
    gen_v=None,
    families: str = "default",
    view: str = "resize",
    heard: str = "live",
    oracle: bool = False,
    oracle_faces_goal: bool = False,
    vision_scores: str = "per_view",
    device: str | torch.device | None = None,
) -> TransformedEnv:
    """The pipeline above for ``num_envs`` episode slots (training episodes unless ``episodes`` names a split);
    ``families`` is the sound library's (``"shuffled"``: the sound-family control, heard through an audio
    classifier trained on the same sounds); ``oracle`` adds the privileged ``OracleSensor`` (stage 0's
    teacher; ``oracle_faces_goal``: its plan ends facing the goal); ``vision_scores`` is where the vision scores are computed (:data:`VISION_SCORES`); ``device``
    (the training device, e.g. ``cuda``) moves the env's outputs there once, as they leave the numpy task
    (``DeviceCastTransform``), and runs every transform there: the spectrogram, the audio classifier and, per
    step, the vision classifier and GEN^v on the GPU (per view, their tables are computed on the CPU once per
    house and only gathered); ``None`` or ``cpu`` moves nothing. The other arguments are :func:`agent_transforms`'."""
    sensors = agent_sensors(
        families,
        world=world,
        vision_checkpoint=vision_checkpoint,
        vision_scores=vision_scores,
        oracle=oracle,
        oracle_faces_goal=oracle_faces_goal,
        gen_v=gen_v,
    )
    base = SemanticAudioVisualNavEnv(
        num_envs, world=world, episodes=episodes, seed=seed, sensors=sensors, max_steps=max_steps
    )
    transforms = agent_transform_list(
        num_envs,
        audio_checkpoint=audio_checkpoint,
        vision_checkpoint=vision_checkpoint,
        recurrent_size=recurrent_size,
        memory=memory,
        gen_v=gen_v,
        view=view,
        vision_scores=vision_scores,
        heard=heard,
    )
    device = torch.device("cpu" if device is None else device)
    if device.type == "cpu":
        return TransformedEnv(base, Compose(*transforms))
    # the cast comes first; append_transform then moves each transform to the device the env reports after it
    env = TransformedEnv(base, Compose(DeviceCastTransform(device)))
    for transform in transforms:
        env.append_transform(transform)
    return env


def frozen_copy(module):
    """A copy of ``module`` (stage 2's GEN^v) for an env factory, sharing no tensors with the policy: TorchRL's
    MultiSyncCollector ships the policy to its workers as meta tensors, which would reach a factory holding the
    policy's own module (``Cannot copy out of meta tensor``)."""
    return None if module is None else copy.deepcopy(module).requires_grad_(False)


def worker_num_envs(num_envs: int, workers: int, frames_per_batch: int) -> int:
    """The episode slots of each collector worker's env when ``num_envs`` are shared by ``workers`` processes
    (``ppo.collector_workers``): ``num_envs / workers``, so a batch holds the same rollouts however it is
    collected. A ValueError names the setting to change when they do not divide."""
    if num_envs % workers:
        raise ValueError(
            f"num_envs={num_envs} cannot be shared by ppo.collector_workers={workers}: choose a "
            f"num_envs divisible by it"
        )
    if frames_per_batch % num_envs:
        raise ValueError(
            f"ppo.frames_per_batch={frames_per_batch} is not a whole number of steps of num_envs="
            f"{num_envs} envs: choose a multiple of {num_envs}"
        )
    return num_envs // workers
