import pytest
import torch

from ksaven.modules.resnet import resnet18


@pytest.mark.parametrize("stem, shape", [("small", (2, 3, 65, 26)), ("image", (2, 3, 128, 128)), ("image", (2, 4, 64, 64))])
def test_shapes(stem, shape):
    net = resnet18(shape[1], 21, width=16, stem=stem)
    assert net(torch.zeros(shape)).shape == (2, 21)
    assert resnet18(shape[1], None, width=16, stem=stem)(torch.zeros(shape)).shape == (2, 128)
    assert sum(len(stage) for stage in (net.layer1, net.layer2, net.layer3, net.layer4)) == 8  # [2, 2, 2, 2]


def test_weights_file_loads_what_fits(tmp_path):
    source = resnet18(3, 10, width=16)
    torch.save(source.state_dict(), tmp_path / "w.pt")
    with pytest.warns(UserWarning, match="not loaded"):
        target = resnet18(2, 21, width=16, weights=tmp_path / "w.pt")  # other input channels, other head
    torch.testing.assert_close(target.layer3[0].conv1.weight, source.layer3[0].conv1.weight)
    torch.testing.assert_close(target.conv1.weight, source.conv1.weight.mean(1, keepdim=True).expand(-1, 2, -1, -1))


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="expected 3 input channels"):
        resnet18(3, 5, width=8)(torch.zeros(1, 2, 32, 32))
    with pytest.raises(ValueError, match="unknown stem 'tiny'"):
        resnet18(3, 5, stem="tiny")


def test_group_norm_makes_each_sample_independent_of_its_batch():
    import torch

    from ksaven.modules.resnet import resnet18

    torch.manual_seed(0)
    x = torch.randn(6, 3, 65, 26)
    for norm, independent in (("group", True), ("batch", False)):
        net = resnet18(3, 5, width=8, stem="image", norm=norm).train()
        alone = net(x[:1])
        together = net(x)[:1]
        assert torch.allclose(alone, together, atol=1e-5) == independent
    import pytest

    with pytest.raises(ValueError, match="unknown norm 'layer'"):
        resnet18(3, 5, norm="layer")
