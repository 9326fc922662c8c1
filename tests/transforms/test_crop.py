"""CentreCrop: the policy's crop, moved in front of the rollout storage."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.modules.encoders import VisionEncoder
from ksaven.sensors import default_sensors
from ksaven.transforms import CentreCrop
from ksaven.world import World


def test_the_crop_is_the_central_window_and_the_encoder_reads_it_unchanged():
    rgb = torch.randint(0, 256, (2, 3, 128, 128), dtype=torch.uint8)
    depth = torch.rand(2, 1, 128, 128)
    td = CentreCrop()(TensorDict({keys.RGB: rgb, keys.DEPTH: depth}, batch_size=[2]))
    assert torch.equal(td[keys.RGB], rgb[..., 32:96, 32:96]) and torch.equal(td[keys.DEPTH], depth[..., 32:96, 32:96])
    encoder = VisionEncoder()
    assert torch.equal(encoder(td[keys.RGB], td[keys.DEPTH]), encoder(rgb, depth))


def test_specs_are_cropped_in_an_env():
    env = TransformedEnv(SemanticAudioVisualNavEnv(2, world=World(num_houses=6), sensors=default_sensors()), CentreCrop(48))
    assert env.observation_spec[keys.RGB].shape == (2, 3, 48, 48)
    assert env.observation_spec[keys.DEPTH].shape == (2, 1, 48, 48)
    check_env_specs(env, seed=0)
    assert env.reset()[keys.RGB].shape == (2, 3, 48, 48)


def test_a_crop_larger_than_the_image_is_refused():
    env = SemanticAudioVisualNavEnv(1, world=World(num_houses=6), sensors=default_sensors())
    with pytest.raises(ValueError, match="cannot crop 256 x 256"):
        TransformedEnv(env, CentreCrop(256)).observation_spec
