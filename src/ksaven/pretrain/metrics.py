"""Classifier metrics as pure tensor functions: accuracy, confusion, family mass, exact match, Hamming loss.

The audio classifier is scored like the paper (accuracy = correct / total) and, under the ``strict``
protocol, by where its probability goes for sounds of objects it never heard: :func:`family_mass` is the
mean probability on the objects of the sound's acoustic family (``ksaven.sensors.sounds.FAMILIES``). The
vision classifier is scored like the paper's appendix: the exact-match ratio (EMR, every label of a group
right) for objects and for regions, and the Hamming loss of each class, beside two baselines that use no
image: always the most frequent label set of the training set, and always negative.

Examples:
    >>> import torch
    >>> logits = torch.tensor([[2.0, 0.0], [0.0, 1.0], [3.0, 0.0]])
    >>> accuracy(logits, torch.tensor([0, 1, 1]))
    0.6666666666666666
    >>> confusion_matrix(logits.argmax(1), torch.tensor([0, 1, 1]), 2).tolist()
    [[1, 0], [1, 1]]
    >>> exact_match(torch.tensor([[1, 0], [1, 1]]), torch.tensor([[1, 0], [0, 1]]))
    0.5
"""

from __future__ import annotations

import torch


def accuracy(logits: torch.Tensor, targets: torch.Tensor) -> float:
    """Share of rows whose arg-max is the target. ``logits [N, K]``, ``targets int [N]``."""
    if len(targets) == 0:
        return float("nan")
    return (logits.argmax(-1) == targets).double().mean().item()


def confusion_matrix(predicted: torch.Tensor, targets: torch.Tensor, num_classes: int) -> torch.Tensor:
    """int64 [K, K]: row = true class, column = predicted class."""
    index = targets.long() * num_classes + predicted.long()
    return torch.bincount(index, minlength=num_classes * num_classes).reshape(num_classes, num_classes)


def per_class_accuracy(confusion: torch.Tensor) -> torch.Tensor:
    """float64 [K]: the diagonal over each row's total (NaN for a class with no sample)."""
    totals = confusion.sum(1).double()
    return torch.where(totals > 0, confusion.diagonal().double() / totals.clamp_min(1), torch.nan)


def family_mass(probabilities: torch.Tensor, targets: torch.Tensor, family_of: torch.Tensor) -> torch.Tensor:
    """float [N]: each row's probability on the classes of its target's family.

    Args:
        probabilities: [N, K], rows summing to 1.
        targets: int [N], the true class.
        family_of: int [K], the family index of every class.
    """
    same = family_of[targets.long()].unsqueeze(-1) == family_of.unsqueeze(0)  # [N, K]
    return (probabilities * same).sum(-1)


def exact_match(predicted: torch.Tensor, targets: torch.Tensor) -> float:
    """Share of rows whose every label is right (the paper's EMR). ``[N, L]`` of {0, 1}."""
    if len(targets) == 0:
        return float("nan")
    return (predicted.bool() == targets.bool()).all(-1).double().mean().item()


def hamming_loss(predicted: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
    """float64 [L]: per class, the share of rows where the label is wrong (the paper's HL, per class)."""
    return (predicted.bool() != targets.bool()).double().mean(0)


def most_frequent_label_set(targets: torch.Tensor) -> torch.Tensor:
    """The label set ``[L]`` that occurs most often in ``targets [N, L]`` (ties: the first in sorted order)."""
    sets, counts = torch.unique(targets.bool().to(torch.uint8), dim=0, return_counts=True)
    return sets[counts.argmax()]
