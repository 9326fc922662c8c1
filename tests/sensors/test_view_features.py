import shutil
import types
import warnings

import numpy as np
import pytest
import torch

from ksaven import keys
from ksaven.sensors.view_features import ViewFeatureSensor
from ksaven.sensors.vision import ViewCache
from ksaven.transforms import ClassifierScores, FrozenClassifier
from ksaven.world.house import generate_house


@pytest.fixture(scope="module")
def house():
    return generate_house(11, "tiny", size_class="small")


@pytest.fixture(scope="module")
def views(tmp_path_factory):
    return ViewCache(tmp_path_factory.mktemp("views"))


class ChannelMeans:
    """A cheap feature of a view that counts its calls."""

    def __init__(self):
        self.calls = 0

    def __call__(self, rgb):
        self.calls += 1
        return rgb.float().mean(dim=(-1, -2)) / 255.0


def task_at(house, nodes, headings):
    n = len(nodes)
    return types.SimpleNamespace(
        house_index=np.zeros(n, dtype=np.int64),
        house=lambda row: house,
        node=np.asarray(nodes),
        heading=np.asarray(headings),
    )


def test_the_sensor_serves_each_views_feature(house, views):
    feature = ChannelMeans()
    sensor = ViewFeatureSensor(keys.VISION_SCORES, feature, 3, "means-v1", cache=views, batch_size=7)
    nodes, headings = [0, 3, 3, house.nav.num_nodes - 1], [0, 1, 3, 2]
    out = sensor.observe(task_at(house, nodes, headings), np.arange(4))[keys.VISION_SCORES]
    rgb = views.views(house).rgb
    expected = rgb[nodes, headings].astype(np.float32).mean(axis=(-1, -2)) / 255.0
    np.testing.assert_allclose(out, expected, rtol=1e-6)
    assert out.dtype == np.float32 and out.shape == (4, 3)
    assert feature.calls == -(-house.nav.num_nodes * 4 // 7)  # the house's table, in batches of 7 views


def test_a_table_is_computed_once_and_read_back_from_disk(house, views):
    first = ChannelMeans()
    sensor = ViewFeatureSensor(keys.VISION_SCORES, first, 3, "means-disk", cache=views)
    table = sensor.table(house)
    assert sensor.path(house).exists() and first.calls > 0
    calls = first.calls
    sensor.table(house)
    assert first.calls == calls  # from memory
    second = ChannelMeans()
    again = ViewFeatureSensor(keys.VISION_SCORES, second, 3, "means-disk", cache=views).table(house)
    assert second.calls == 0  # from disk
    np.testing.assert_array_equal(again, table)
    other = ChannelMeans()
    ViewFeatureSensor(keys.VISION_SCORES, other, 3, "means-other", cache=views).table(house)
    assert other.calls > 0  # another digest never reads this table


def test_a_corrupt_table_is_recomputed_with_a_warning(house, views):
    sensor = ViewFeatureSensor(keys.VISION_SCORES, ChannelMeans(), 3, "means-corrupt", cache=views)
    table = sensor.table(house)
    sensor.path(house).write_bytes(b"not a table")
    fresh = ChannelMeans()
    with pytest.warns(UserWarning, match="recomputing"):
        again = ViewFeatureSensor(keys.VISION_SCORES, fresh, 3, "means-corrupt", cache=views).table(house)
    assert fresh.calls > 0
    np.testing.assert_array_equal(again, table)
    np.save(sensor.path(house), np.zeros((2, 4, 3), dtype=np.float32))  # a table of another house's shape
    with pytest.warns(UserWarning, match="expected float32"):
        ViewFeatureSensor(keys.VISION_SCORES, ChannelMeans(), 3, "means-corrupt", cache=views).table(house)


class Doubled:
    """A feature of another feature (as GEN^v's embedding is of the scores) that counts its calls."""

    def __init__(self):
        self.calls = 0

    def __call__(self, values):
        self.calls += 1
        assert values.dtype == torch.float32 and values.shape[-1] == 3  # the source's rows, not views
        return torch.cat([values, 2 * values], dim=-1)


def test_a_sensor_with_a_source_computes_its_table_from_the_sources(house, views):
    means = ChannelMeans()
    source = ViewFeatureSensor(keys.VISION_SCORES, means, 3, "means-source", cache=views)
    doubled = Doubled()
    derived = ViewFeatureSensor(keys.VISION_GEN, doubled, 6, "doubled", source=source, batch_size=9)
    assert derived.cache is views
    table = derived.table(house)
    scores = source.table(house)
    np.testing.assert_array_equal(table, np.concatenate([scores, 2 * scores], axis=-1))
    assert doubled.calls == -(-house.nav.num_nodes * 4 // 9) and means.calls > 0
    out = derived.observe(task_at(house, [1, 2], [3, 0]), np.arange(2))[keys.VISION_GEN]
    np.testing.assert_array_equal(out, table[[1, 2], [3, 0]])
    # its disk key names both functions: another source (or another function of the same one) is another table
    other_source = ViewFeatureSensor(keys.VISION_SCORES, ChannelMeans(), 3, "means-source-2", cache=views)
    paths = {
        derived.path(house),
        ViewFeatureSensor(keys.VISION_GEN, Doubled(), 6, "doubled", source=other_source).path(house),
        ViewFeatureSensor(keys.VISION_GEN, Doubled(), 6, "tripled", source=source).path(house),
        ViewFeatureSensor(keys.VISION_GEN, Doubled(), 6, "doubled", cache=views).path(house),
    }
    assert len(paths) == 4
    again = Doubled()
    ViewFeatureSensor(keys.VISION_GEN, again, 6, "doubled", source=source).table(house)
    assert again.calls == 0  # the same two functions: read back from disk


def test_a_feature_of_the_wrong_size_is_named(house, views):
    sensor = ViewFeatureSensor(keys.VISION_SCORES, ChannelMeans(), 5, "means-size", cache=views)
    with pytest.raises(ValueError, match=r"vision_scores.*returned shape \(64, 3\).*expected \(64, 5\)"):
        sensor.table(house)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="batch_size=0"):
        ViewFeatureSensor(keys.VISION_SCORES, ChannelMeans(), 3, "x", batch_size=0)
    with pytest.raises(ValueError, match="digest is empty"):
        ViewFeatureSensor(keys.VISION_SCORES, ChannelMeans(), 3, "")


def test_an_unwritable_cache_keeps_the_table_in_memory(house, views, monkeypatch):
    def refuse(path, write):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr("ksaven.sensors.view_features.atomic_write", refuse)
    sensor = ViewFeatureSensor(keys.VISION_SCORES, ChannelMeans(), 3, "means-ro", cache=views)
    with pytest.warns(UserWarning, match="kept in memory only"):
        table = sensor.table(house)
    assert table.shape == (house.nav.num_nodes, 4, 3) and not sensor.path(house).exists()
    assert sensor.table(house) is table


def test_a_classifiers_view_table_equals_its_per_step_scores(house, views, fake_checkpoints):
    """The per-view path serves the numbers the per-step transform computes, to float rounding."""
    vision = fake_checkpoints[1]
    classifier = FrozenClassifier(vision)
    sensor = ViewFeatureSensor(keys.VISION_SCORES, classifier, classifier.num_outputs, classifier.digest, cache=views)
    table = sensor.table(house)
    rgb = torch.from_numpy(np.array(views.views(house).rgb))
    per_step = ClassifierScores(vision, keys.RGB, keys.VISION_SCORES, cache_size=0)
    for node in range(0, house.nav.num_nodes, max(1, house.nav.num_nodes // 5)):
        scores = per_step._apply_transform(rgb[node])  # one node's four views, as a step might see them
        torch.testing.assert_close(torch.from_numpy(table[node]), scores, rtol=0, atol=1e-5)
    assert ((table >= 0) & (table <= 1)).all()


def test_the_checkpoint_digest_changes_with_its_content(fake_checkpoints, tmp_path):
    copy = tmp_path / "copy.pt"
    shutil.copy(fake_checkpoints[1], copy)
    assert FrozenClassifier(copy).digest == FrozenClassifier(fake_checkpoints[1]).digest
    assert FrozenClassifier(fake_checkpoints[0]).digest != FrozenClassifier(fake_checkpoints[1]).digest


def test_warnings_are_not_raised_on_the_clean_path(house, views):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ViewFeatureSensor(keys.VISION_SCORES, ChannelMeans(), 3, "means-clean", cache=views).table(house)
