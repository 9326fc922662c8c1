"""CentreCrop and AreaResize: the policy's view of the frames, moved in front of the rollout storage."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from ksaven import keys
from ksaven.envs import SemanticAudioVisualNavEnv
from ksaven.modules.encoders import VisionEncoder
from ksaven.sensors import default_sensors
from ksaven.transforms import AreaResize, CentreCrop
from ksaven.world import World


def test_the_crop_is_the_central_window_and_the_encoder_reads_it_unchanged():
    rgb = torch.randint(0, 256, (2, 3, 128, 128), dtype=torch.uint8)
    depth = torch.rand(2, 1, 128, 128)
    td = CentreCrop()(TensorDict({keys.RGB: rgb, keys.DEPTH: depth}, batch_size=[2]))
    assert torch.equal(td[keys.RGB], rgb[..., 32:96, 32:96]) and torch.equal(td[keys.DEPTH], depth[..., 32:96, 32:96])
    encoder = VisionEncoder(view="crop")
    assert torch.equal(encoder(td[keys.RGB], td[keys.DEPTH]), encoder(rgb, depth))


@pytest.mark.parametrize("batch", [[], [2], [2, 3]])
def test_the_resize_is_the_2x2_mean_in_the_images_dtype_and_the_encoder_reads_it(batch):
    rgb = torch.randint(0, 256, (*batch, 3, 128, 128), dtype=torch.uint8)
    depth = torch.rand(*batch, 1, 128, 128)
    td = AreaResize()(TensorDict({keys.RGB: rgb, keys.DEPTH: depth}, batch_size=batch))
    mean = rgb.float().unflatten(-1, (64, 2)).unflatten(-3, (64, 2)).mean((-1, -3))
    assert td[keys.RGB].dtype == torch.uint8 and torch.equal(td[keys.RGB], mean.round().to(torch.uint8))
    torch.testing.assert_close(td[keys.DEPTH], depth.unflatten(-1, (64, 2)).unflatten(-3, (64, 2)).mean((-1, -3)))
    encoder = VisionEncoder()  # resizing itself, it reads the same but for the uint8 rounding of rgb
    torch.testing.assert_close(encoder(td[keys.RGB], td[keys.DEPTH]), encoder(rgb, depth), atol=2e-3, rtol=1e-3)


@pytest.mark.parametrize("transform", [CentreCrop, AreaResize])
def test_specs_are_shrunk_in_an_env(transform):
    env = TransformedEnv(
        SemanticAudioVisualNavEnv(2, world=World(num_houses=6), sensors=default_sensors()), transform(32)
    )
    assert env.observation_spec[keys.RGB].shape == (2, 3, 32, 32)
    assert env.observation_spec[keys.DEPTH].shape == (2, 1, 32, 32)
    check_env_specs(env, seed=0)
    assert env.reset()[keys.RGB].shape == (2, 3, 32, 32)


def test_a_size_larger_than_the_image_is_refused():
    env = SemanticAudioVisualNavEnv(1, world=World(num_houses=6), sensors=default_sensors())
    with pytest.raises(ValueError, match="cannot shrink it to 256 x 256"):
        _ = TransformedEnv(env, AreaResize(256)).observation_spec
