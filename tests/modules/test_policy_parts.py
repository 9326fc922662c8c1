"""The policy's parts: encoders, the location predictor and belief, the Scene Memory Transformer."""

import pytest
import torch

from ksaven.modules.encoders import (
    SIDE_GAIN,
    START_ACTION,
    ActionEmbedding,
    AudioEncoder,
    EarChannels,
    VisionEncoder,
    area_resize,
    centre_crop,
    mid_side,
)
from ksaven.modules.location import LocationPredictor, location_belief, reexpress
from ksaven.modules.smt import SceneMemoryTransformer


@pytest.mark.parametrize("kind", ["cnn", "resnet"])
def test_encoders_shapes_batches_and_gradients(kind):
    torch.manual_seed(0)
    vision, audio = VisionEncoder(kind=kind, width=8), AudioEncoder(kind=kind, width=8)
    rgb = torch.randint(0, 256, (2, 3, 3, 128, 128), dtype=torch.uint8)
    depth = torch.rand(2, 3, 1, 128, 128)
    out = vision(rgb, depth)
    assert out.shape == (2, 3, 128)
    # the batch dims are only flattened: row (1, 2) is encoded alone the same (eval: no batch-norm statistics)
    vision.eval()
    torch.testing.assert_close(vision(rgb, depth)[1, 2], vision(rgb[1, 2], depth[1, 2]))
    spec = torch.randn(4, 3, 65, 26, requires_grad=True)
    audio(spec).sum().backward()
    assert audio(spec).shape == (4, 64) and spec.grad.abs().sum() > 0


def test_vision_sees_the_whole_view_resized_or_with_view_crop_the_centre_only():
    rgb = torch.zeros(1, 3, 128, 128, dtype=torch.uint8)
    depth = torch.zeros(1, 1, 128, 128)
    edited = rgb.clone()
    edited[..., :32, :] = 255  # outside the central 64 x 64
    torch.manual_seed(0)
    crop = VisionEncoder(view="crop").eval()
    torch.testing.assert_close(crop(rgb, depth), crop(edited, depth))
    torch.manual_seed(0)
    resize = VisionEncoder().eval()
    assert resize.view == "resize" and not torch.equal(resize(rgb, depth), resize(edited, depth))
    edited[..., 64, 64] = 255
    assert not torch.equal(crop(rgb, depth), crop(edited, depth))
    # the resize is a 2 x 2 mean, and a 64 x 64 input (an env that shrank it already) is read as it is
    x = torch.arange(16.0).reshape(1, 4, 4)
    assert area_resize(x, 2).tolist() == [[[2.5, 4.5], [10.5, 12.5]]]
    small = area_resize(rgb, 64).round().to(torch.uint8)
    torch.testing.assert_close(resize(small, area_resize(depth, 64)), resize(rgb, depth))
    with pytest.raises(ValueError, match="unknown view 'zoom'"):
        VisionEncoder(view="zoom")
    assert centre_crop(torch.arange(16.0).reshape(4, 4), 2).tolist() == [[5.0, 6.0], [9.0, 10.0]]
    with pytest.raises(ValueError, match="cannot crop 64"):
        centre_crop(torch.zeros(3, 32, 32))
    with pytest.raises(ValueError, match=r"expected input \[..., 3, 65, 26\]"):
        AudioEncoder()(torch.zeros(2, 2, 65, 26))


def test_mid_side_is_the_mean_and_the_scaled_difference_of_the_ears():
    torch.manual_seed(0)
    x = torch.randn(2, 5, 3, 65, 26)
    y = mid_side(x)
    torch.testing.assert_close(y[..., 0, :, :], (x[..., 0, :, :] + x[..., 1, :, :]) / 2)
    torch.testing.assert_close(y[..., 1, :, :], SIDE_GAIN * (x[..., 0, :, :] - x[..., 1, :, :]))
    torch.testing.assert_close(y[..., 2, :, :], x[..., 2, :, :])  # GCC-PHAT as it is
    mid, side = y[..., 0, :, :], y[..., 1, :, :] / (2 * SIDE_GAIN)
    left, right = mid + side, mid - side
    torch.testing.assert_close(torch.stack([left, right], -3), x[..., :2, :, :])  # invertible: nothing is lost
    # a sound louder in the left ear than in the right shows in the side channel only
    louder_left = torch.zeros(1, 3, 65, 26)
    louder_left[:, 0] = 1.0
    assert mid_side(louder_left)[:, 1].min() == SIDE_GAIN
    assert mid_side(louder_left[:, [1, 0, 2]])[:, 1].max() == -SIDE_GAIN  # louder on the right
    with pytest.raises(ValueError, match="left, right"):
        mid_side(torch.zeros(1, 65, 26))


def test_the_ears_reading_is_part_of_the_weights():
    torch.testing.assert_close(EarChannels("left-right")(torch.ones(1, 3, 4, 4)), torch.ones(1, 3, 4, 4))
    with pytest.raises(ValueError, match="unknown ears 'stereo'.*mid-side"):
        AudioEncoder(ears="stereo")
    # a checkpoint of one reading does not load into a network of the other (the shapes alone would)
    with pytest.raises(RuntimeError, match="side_gain"):
        AudioEncoder(ears="left-right").load_state_dict(AudioEncoder(ears="mid-side").state_dict())
    with pytest.raises(RuntimeError, match="side_gain"):
        LocationPredictor(width=4).load_state_dict(LocationPredictor(width=4, ears="left-right").state_dict())
    torch.manual_seed(0)
    encoder = AudioEncoder(ears="mid-side")
    reads_the_ears = AudioEncoder(ears="left-right")
    reads_the_ears.load_state_dict({k: v for k, v in encoder.state_dict().items() if k != "ears.side_gain"})
    x = torch.randn(3, 3, 65, 26)
    torch.testing.assert_close(encoder(x), reads_the_ears(mid_side(x)))


def test_action_embedding_has_a_start_token_and_refuses_others():
    emb = ActionEmbedding()
    assert emb(torch.tensor([[0, START_ACTION]])).shape == (1, 2, 16)
    with pytest.raises(ValueError, match="0..4"):
        emb(torch.tensor([5]))


def test_reexpress_agrees_with_the_world_frame():
    torch.manual_seed(0)
    before, now = torch.randn(64, 4), torch.randn(64, 4)
    target = torch.randn(64, 2) * 5  # a fixed point in the episode-start frame

    def seen_from(pose):
        d = target - pose[:, :2]
        c, s = torch.cos(pose[:, 2]), torch.sin(pose[:, 2])
        return torch.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], -1)

    torch.testing.assert_close(reexpress(seen_from(before), before, now), seen_from(now), atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(reexpress(seen_from(before), before, before), seen_from(before))


def test_location_belief_mixes_holds_and_starts():
    pose = torch.zeros(3, 4)
    previous = torch.tensor([[2.0, 0.0], [2.0, 0.0], [2.0, 0.0]])
    predicted = torch.tensor([[4.0, 2.0], [4.0, 2.0], [4.0, 2.0]])
    silent = torch.tensor([[False], [True], [False]])
    first = torch.tensor([[False], [False], [True]])
    out = location_belief(previous, predicted, pose, pose, silent, 0.5, first)
    assert out.tolist() == [[3.0, 1.0], [2.0, 0.0], [4.0, 2.0]]
    delta = torch.tensor([[0.25], [0.25], [0.25]])  # the "+ δ_t" ablation: the predicted DRR weighs the new estimate
    assert location_belief(previous, predicted, pose, pose, silent, delta)[0].tolist() == [2.5, 0.5]


def test_location_predictor_outputs():
    loc, drr = LocationPredictor(width=4)(torch.randn(2, 5, 3, 65, 26))
    assert loc.shape == (2, 5, 2) and drr.shape == (2, 5, 1) and ((drr > 0) & (drr < 1)).all()


def test_the_predictor_runs_on_the_sounding_rows_only():
    torch.manual_seed(0)
    net = LocationPredictor(width=4)
    x = torch.randn(2, 3, 3, 65, 26, requires_grad=True)
    silent = torch.tensor([[[True], [False], [False]], [[True], [True], [False]]])
    location, drr = net.sounding(x, silent)
    full_location, full_drr = net(x)
    assert location.shape == (2, 3, 2) and drr.shape == (2, 3, 1)
    heard = ~silent.squeeze(-1)
    torch.testing.assert_close(location[heard], full_location[heard], rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(drr[heard], full_drr[heard], rtol=1e-5, atol=1e-6)
    assert (location[~heard] == 0).all() and (drr[~heard] == 0).all()
    (location.sum() + drr.sum()).backward()
    assert (x.grad[~heard] == 0).all() and (x.grad[heard] != 0).any()
    assert net.sounding(x, torch.ones(2, 3, 1, dtype=torch.bool))[0].abs().sum() == 0  # all silent: no pass


def test_smt_ignores_masked_entries_and_survives_an_empty_memory():
    torch.manual_seed(0)
    smt = SceneMemoryTransformer(entry_dim=10, query_dim=6, d_model=16, heads=4).eval()
    memory, query = torch.randn(3, 7, 10), torch.randn(3, 6)
    mask = torch.zeros(3, 7, dtype=torch.bool)
    mask[:, :3] = True
    out = smt(memory, mask, query)
    scrambled = memory.clone()
    scrambled[:, 3:] = torch.randn(3, 4, 10) * 100  # what is masked does not matter
    torch.testing.assert_close(smt(scrambled, mask, query), out)
    changed = memory.clone()
    changed[:, 0] += 1.0
    assert not torch.allclose(smt(changed, mask, query), out)
    # the order of entries does not matter (no positional encoding; pose is in the entry)
    perm = torch.tensor([2, 0, 1, 3, 4, 5, 6])
    torch.testing.assert_close(smt(memory[:, perm], mask[:, perm], query), out, atol=1e-5, rtol=1e-5)
    empty = smt(memory, torch.zeros(3, 7, dtype=torch.bool), query)
    assert torch.isfinite(empty).all()
    assert smt(
        memory[None].expand(2, -1, -1, -1), mask[None].expand(2, -1, -1), query[None].expand(2, -1, -1)
    ).shape == (2, 3, 16)
    with pytest.raises(ValueError, match=r"memory \[..., S, 10\]"):
        smt(torch.randn(3, 7, 9), mask, query)
    with pytest.raises(ValueError, match="multiple of heads"):
        SceneMemoryTransformer(10, 6, d_model=10, heads=4)
