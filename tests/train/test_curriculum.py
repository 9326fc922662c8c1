"""The start-distance curriculum: its schedule, its bad values, and a training run that follows it."""

import doctest

import pytest

from ksaven.train import curriculum
from ksaven.train.curriculum import check_curriculum, start_distance_limit


def test_the_examples_run():
    result = doctest.testmod(curriculum)
    assert result.attempted >= 4 and result.failed == 0


def test_the_schedule_steps_at_its_fractions():
    stages = [[0.25, 6.0], [0.5, 10.0]]
    caps = [start_distance_limit(stages, f, 1000) for f in (0, 249, 250, 499, 500, 999)]
    assert caps == [6.0, 6.0, 10.0, 10.0, None, None]


@pytest.mark.parametrize(
    "bad, message",
    [
        ([[0.5]], r"curriculum\[0\] = \[0.5\]: each entry is \[until, max_geodesic\]"),
        ([[1.5, 6.0]], r"ends at 1.5 of the run; give a fraction of total_frames in \(0, 1\]"),
        ([[0.5, 6.0], [0.5, 8.0]], r"curriculum\[1\] ends at 0.5, not after curriculum\[0\]"),
        ([[0.5, 3.0]], r"caps starts at 3.0 m; episodes start more than 4.0 m"),
    ],
)
def test_bad_curricula_name_the_entry_and_the_fix(bad, message):
    with pytest.raises(ValueError, match=message):
        check_curriculum(bad)
