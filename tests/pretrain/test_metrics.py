import pytest
import torch

from ksaven.pretrain import metrics


def test_accuracy_and_confusion():
    logits = torch.tensor([[3.0, 0, 0], [0, 2.0, 0], [0, 0, 1.0], [1.0, 0, 0]])
    targets = torch.tensor([0, 1, 1, 2])
    assert metrics.accuracy(logits, targets) == pytest.approx(0.5)
    confusion = metrics.confusion_matrix(logits.argmax(1), targets, 3)
    assert confusion.tolist() == [[1, 0, 0], [0, 1, 1], [1, 0, 0]]
    per_class = metrics.per_class_accuracy(confusion)
    assert per_class.tolist() == [1.0, 0.5, 0.0]
    assert torch.isnan(metrics.per_class_accuracy(torch.zeros(2, 2, dtype=torch.long))).all()


def test_family_mass_sums_the_targets_family():
    probs = torch.tensor([[0.1, 0.2, 0.3, 0.4], [0.5, 0.0, 0.0, 0.5]])
    family_of = torch.tensor([0, 0, 1, 1])
    mass = metrics.family_mass(probs, torch.tensor([1, 3]), family_of)
    torch.testing.assert_close(mass, torch.tensor([0.3, 0.5]))


def test_exact_match_hamming_and_most_frequent_set():
    targets = torch.tensor([[1, 0, 1], [1, 0, 1], [0, 1, 0], [0, 0, 0]])
    predicted = torch.tensor([[1, 0, 1], [1, 1, 1], [0, 1, 0], [1, 0, 0]])
    assert metrics.exact_match(predicted, targets) == 0.5
    torch.testing.assert_close(
        metrics.hamming_loss(predicted, targets), torch.tensor([0.25, 0.25, 0.0], dtype=torch.float64)
    )
    assert metrics.most_frequent_label_set(targets).tolist() == [1, 0, 1]
