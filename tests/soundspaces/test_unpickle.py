"""The restricted unpickler: numpy, dicts, networkx graphs and habitat Observations, and nothing else runs."""

import io
import pickle
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest

from ksaven.soundspaces import SoundSpacesWorld, UnsafePickleError, load_pickle
from ksaven.soundspaces.unpickle import CachedObservations, PickledRecord


class _Touch:
    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (Path.touch, (Path(self.path),))


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_arrays_dicts_and_graphs_round_trip(tmp_path, protocol):
    import networkx

    graph = networkx.Graph()
    graph.add_edge(3, 5)
    graph.nodes[3]["point"] = (np.float64(1.0), 0.0, -2.0)
    _ = graph.nodes, graph.adj
    value = {(3, 90): {"depth": np.arange(6, dtype=np.float32).reshape(2, 3)}, "graph": graph}
    path = tmp_path / "x.pkl"
    path.write_bytes(pickle.dumps(value, protocol=protocol))
    out = load_pickle(path)
    assert np.array_equal(out[3, 90]["depth"], value[3, 90]["depth"])
    assert isinstance(out["graph"], PickledRecord) and out["graph"].state["_adj"] == {3: {5: {}}, 5: {3: {}}}


def test_a_pickle_of_any_other_class_is_refused_and_nothing_runs(tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / "evil.pkl"
    path.write_bytes(pickle.dumps({"rgb": _Touch(marker)}))
    with pytest.raises(UnsafePickleError, match=r"evil\.pkl.*pathlib.*touch"):
        load_pickle(path)
    assert not marker.exists()
    path.write_bytes(pickle.dumps(OrderedDict(a=1)))
    with pytest.raises(UnsafePickleError, match=r"collections\.OrderedDict"):
        load_pickle(path)


def test_habitat_observations_read_as_a_dict(ss_root):
    data = load_pickle(ss_root / "scene_observations" / "mp3d" / "scene_b.pkl")
    assert all(type(v) is CachedObservations for v in data.values())
    data = load_pickle(ss_root / "scene_observations" / "mp3d" / "scene_a.pkl")
    assert all(type(v) is dict for v in data.values())


def test_a_graph_file_holding_another_class_names_the_file(fresh_root):
    graph = fresh_root / "metadata" / "mp3d" / "scene_a" / "graph.pkl"
    graph.write_bytes(pickle.dumps(io.BytesIO(b"")))
    world = SoundSpacesWorld(fresh_root)
    with pytest.raises(UnsafePickleError, match=r"scene_a/graph\.pkl.*_io\.BytesIO"):
        world.house(0)
