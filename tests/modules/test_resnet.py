import copy

import pytest
import torch

from ksaven.modules.resnet import fold_batch_norm, resnet18


@pytest.mark.parametrize(
    "stem, shape", [("small", (2, 3, 65, 26)), ("image", (2, 3, 128, 128)), ("image", (2, 4, 64, 64))]
)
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


def test_folding_the_batch_norms_keeps_the_function():
    torch.manual_seed(0)
    net = resnet18(3, 21, width=8)
    for m in net.modules():  # trained-looking statistics and affines, so that folding has something to fold
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.normal_()
            m.running_var.uniform_(0.5, 2.0)
            m.weight.data.uniform_(0.5, 1.5)
            m.bias.data.normal_()
    net.eval()
    folded = fold_batch_norm(net)
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in folded.modules())
    assert any(isinstance(m, torch.nn.BatchNorm2d) for m in net.modules())  # a copy: the original is untouched
    x = torch.randn(3, 3, 65, 26)
    with torch.no_grad():
        torch.testing.assert_close(folded(x), net(x), rtol=1e-4, atol=1e-4)
    grouped = resnet18(3, 21, width=8, norm="group").eval()
    kept = sum(isinstance(m, torch.nn.GroupNorm) for m in fold_batch_norm(grouped).modules())
    assert kept == sum(isinstance(m, torch.nn.GroupNorm) for m in grouped.modules()) == 20  # group norms stay


def test_a_training_group_norm_network_has_the_gradients_of_float64():
    # the channels-last path (see the module docstring) must not change what the policy's ResNets learn
    torch.manual_seed(0)
    net = resnet18(3, 7, width=4, stem="image", norm="group")
    x = torch.randn(16, 3, 65, 26)
    reference = copy.deepcopy(net).double()
    net(x).square().sum().backward()
    reference(x.double()).square().sum().backward()
    for p, q in zip(net.parameters(), reference.parameters()):
        torch.testing.assert_close(p.grad.double(), q.grad, rtol=1e-4, atol=1e-4 * float(q.grad.abs().max()))
