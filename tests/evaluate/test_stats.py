"""Bootstrap intervals: they match the normal approximation where it holds, and pairing cancels shared noise."""

import numpy as np
import pytest

from ksaven.evaluate.stats import mean_interval, paired_difference


def test_interval_of_a_success_rate_matches_the_normal_approximation():
    rng = np.random.default_rng(0)
    success = (rng.random(1000) < 0.3).astype(float)
    ci = mean_interval(success)
    half = 1.96 * np.sqrt(ci.mean * (1 - ci.mean) / len(success))
    assert ci.low == pytest.approx(ci.mean - half, abs=0.004) and ci.high == pytest.approx(ci.mean + half, abs=0.004)
    assert mean_interval(success) == ci  # seeded
    assert mean_interval(success, 0.5).high - mean_interval(success, 0.5).low < ci.high - ci.low


def test_pairing_cancels_what_two_agents_share():
    rng = np.random.default_rng(1)
    difficulty = rng.normal(0, 5, 400)  # per-episode noise both agents see
    a, b = difficulty + 1.0 + rng.normal(0, 0.1, 400), difficulty + rng.normal(0, 0.1, 400)
    paired = paired_difference(a, b)
    assert paired.low > 0.9 and paired.high < 1.1
    unpaired_width = mean_interval(a).high - mean_interval(a).low
    assert paired.high - paired.low < unpaired_width / 10


def test_bad_values_are_named():
    with pytest.raises(ValueError, match="no values"):
        mean_interval([])
    with pytest.raises(ValueError, match="pair the same episodes"):
        paired_difference([1, 0], [1])
    with pytest.raises(ValueError, match="finite"):
        mean_interval([1.0, float("nan")])
