"""``ClassifierScores``: a frozen pretrained classifier (a checkpoint of ``ksaven.pretrain``) as a transform.

``spectrogram [..., 3, 65, 26] -> audio_scores [..., 21]`` (softmax) for the audio classifier and
``rgb uint8 [..., 3, 128, 128] -> vision_scores [..., 45]`` (sigmoid) for the vision classifier; the network
is rebuilt from the checkpoint's ``model_config``, put in ``eval()`` with ``requires_grad_(False)`` and
kept so. A checkpoint made for another input shape fails when the transform meets the env's specs.

Views repeat (an agent sees one of a house's node x heading views), so scores can be cached: the key is a
128-bit BLAKE2 digest of the input's bytes — it works for any env, whatever keys it has — and the cache
keeps the ``cache_size`` most recently used entries (0 turns it off; 45 floats an entry).

Inference runs a copy of the network with its batch norms folded into the convolutions
(``ksaven.modules.resnet.fold_batch_norm``): the same scores up to float rounding. With the ResNet's
channels-last activations, 1.2-2.4x faster per input than before at the batches an env step has (1-16 new
views or sounds; 2-core VM here).
"""

from __future__ import annotations

import hashlib
import os
from collections import OrderedDict
from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import Transform

from ksaven.checkpoints import load_checkpoint
from ksaven.files import file_digest
from ksaven.modules.resnet import fold_batch_norm, resnet18
from ksaven.transforms.arguments import key_list

KINDS = ("audio_classifier", "vision_classifier")


def load_classifier(checkpoint: str | os.PathLike) -> tuple[torch.nn.Module, dict]:
    """The frozen network of a classifier checkpoint and its ``model_config``."""
    data = load_checkpoint(checkpoint)
    if data.get("kind") not in KINDS:
        raise ValueError(f"{checkpoint} is a {data.get('kind')!r} checkpoint; expected one of {KINDS}")
    cfg = data["model_config"]
    net = resnet18(cfg["in_channels"], cfg["num_outputs"], width=cfg["width"], stem=cfg["stem"])
    try:
        net.load_state_dict(data["model"])
    except RuntimeError as exc:
        raise ValueError(f"{checkpoint}: its weights do not fit its model_config {cfg}: {exc}") from exc
    return net.eval().requires_grad_(False), cfg


class FrozenClassifier(torch.nn.Module):
    """A classifier checkpoint's frozen network as a function: inputs ``[B, C, H, W]`` (uint8 images or float
    spectrograms) -> probabilities ``[B, num_outputs]`` (sigmoid or softmax, as the checkpoint says), computed by
    the batch-norm-folded copy. ``digest`` is the checkpoint file's content hash: what scores computed from it
    may be cached under."""

    def __init__(self, checkpoint: str | os.PathLike):
        super().__init__()
        self.net, self.model_config = load_classifier(checkpoint)
        self.inference_net = fold_batch_norm(self.net).requires_grad_(False)
        self.digest = file_digest(checkpoint)
        cfg = self.model_config
        self.sigmoid = cfg.get("output") == "sigmoid"
        mean, std = cfg.get("mean"), cfg.get("std")
        self.register_buffer(
            "mean", torch.tensor(mean if mean is not None else 0.0).reshape(-1, 1, 1), persistent=False
        )
        self.register_buffer("std", torch.tensor(std if std is not None else 1.0).reshape(-1, 1, 1), persistent=False)

    @property
    def num_outputs(self) -> int:
        return self.net.fc.out_features

    def train(self, mode: bool = True) -> FrozenClassifier:
        super().train(False)  # frozen: batch norms keep their statistics whatever the caller's mode
        return self

    def _prepare(self, x: torch.Tensor) -> torch.Tensor:
        if x.dtype == torch.uint8:
            x = x.float() / 255.0
        x = x[..., : self.net.in_channels, :, :] if x.shape[-3] != self.net.in_channels else x
        return (x.float() - self.mean) / self.std

    @torch.no_grad()
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = self.inference_net(self._prepare(x))
        return torch.sigmoid(out) if self.sigmoid else torch.softmax(out, dim=-1)


class ClassifierScores(Transform):
    """Write a frozen classifier's probabilities of ``in_keys[0]`` to ``out_keys[0]``.

    Args:
        checkpoint: a classifier checkpoint written by ``recipes/pretrain_audio.py`` or ``pretrain_vision.py``.
        in_keys: ``[input]``, a spectrogram or rgb key (a single key is accepted; nested keys allowed).
        out_keys: ``[scores]``, where the probabilities go, float32 [..., num_outputs].
        cache_size: scores kept for repeated inputs on the CPU (0: no cache; inputs on another device are
            scored as they come, without moving them).
        in_key, out_key: single-key aliases of the above.
    """

    def __init__(
        self,
        checkpoint: str | os.PathLike,
        in_keys: NestedKey | Sequence[NestedKey] | None = None,
        out_keys: NestedKey | Sequence[NestedKey] | None = None,
        cache_size: int = 100_000,
        *,
        in_key: NestedKey | None = None,
        out_key: NestedKey | None = None,
    ):
        name = type(self).__name__
        super().__init__(
            in_keys=key_list(name, "in_keys", in_keys, [in_key], None),
            out_keys=key_list(name, "out_keys", out_keys, [out_key], None),
        )
        self.classifier = FrozenClassifier(checkpoint)
        self.cache_size = int(cache_size)
        self._cache: OrderedDict[bytes, torch.Tensor] = OrderedDict()

    @property
    def net(self) -> torch.nn.Module:
        return self.classifier.net

    @property
    def model_config(self) -> dict:
        return self.classifier.model_config

    @property
    def mean(self) -> torch.Tensor:
        return self.classifier.mean

    @property
    def std(self) -> torch.Tensor:
        return self.classifier.std

    def _scores(self, x: torch.Tensor) -> torch.Tensor:
        return self.classifier(x.reshape(-1, *x.shape[-3:])).reshape(*x.shape[:-3], -1)

    def _apply_transform(self, x: torch.Tensor) -> torch.Tensor:
        if not self.cache_size or x.device.type != "cpu":  # hashing would copy device inputs to the host
            return self._scores(x)
        flat = x.reshape(-1, *x.shape[-3:]).contiguous().cpu()
        keys = [hashlib.blake2b(row.numpy().tobytes(), digest_size=16).digest() for row in flat]
        missing = [i for i, k in enumerate(keys) if k not in self._cache]
        if missing:
            fresh = self._scores(flat[missing])
            for i, row in zip(missing, fresh):
                self._cache[keys[i]] = row
            while len(self._cache) > self.cache_size:
                self._cache.popitem(last=False)
        for k in keys:
            self._cache.move_to_end(k)
        return torch.stack([self._cache[k] for k in keys]).reshape(*x.shape[:-3], -1)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)

    def cache_state(self) -> dict[str, torch.Tensor]:
        """The score cache as tensors, oldest first: ``digests`` uint8 [n, 16] and ``scores`` [n, K]. Scores a
        network computed in a batch differ from the same inputs' in another batch by float rounding, so a run
        that resumes exactly restores its cache with :meth:`load_cache_state`."""
        if not self._cache:
            return {
                "digests": torch.zeros(0, 16, dtype=torch.uint8),
                "scores": torch.zeros(0, self.classifier.num_outputs),
            }
        digests = torch.frombuffer(bytearray(b"".join(self._cache)), dtype=torch.uint8).reshape(-1, 16)
        return {"digests": digests, "scores": torch.stack(list(self._cache.values()))}

    def load_cache_state(self, state: dict[str, torch.Tensor]) -> None:
        """Replace the cache by one :meth:`cache_state` returned."""
        self._cache = OrderedDict((bytes(d.tolist()), s.clone()) for d, s in zip(state["digests"], state["scores"]))

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        source = observation_spec[self.in_keys[0]]
        channels = source.shape[-3]
        if channels < self.net.in_channels:
            raise ValueError(
                f"{self.in_keys[0]!r} has {channels} channels ({list(source.shape)}) but the checkpoint's network "
                f"takes {self.net.in_channels} ({self.model_config}); use a checkpoint trained on this input"
            )
        observation_spec[self.out_keys[0]] = Unbounded(
            shape=(*source.shape[:-3], self.net.fc.out_features), dtype=torch.float32, device=source.device
        )
        return observation_spec
