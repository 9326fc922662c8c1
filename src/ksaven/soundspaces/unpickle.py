"""Reading SoundSpaces' pickles without habitat or networkx, and without running anything they name.

SoundSpaces pickles two kinds of file: ``graph.pkl``, a ``networkx.Graph``, and ``scene_observations/{scene}.pkl``,
a dict of observations (the newer writer's values are ``habitat.core.simulator.Observations``, a dict subclass).
:func:`load_pickle` reads them through a :class:`pickle.Unpickler` whose ``find_class`` knows a closed list of
names: numpy's array and scalar reconstructors, ``Observations`` (read as :class:`CachedObservations`, a plain
dict subclass), ``networkx.Graph`` and the networkx view classes a graph pickle may hold (read as
:class:`PickledRecord`, which only keeps the state the pickle gives it). Every other global raises
:class:`UnsafePickleError` naming the file and the class, so nothing a pickle names is imported or called.
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import numpy as np

from ksaven.files import FileFormatError


class UnsafePickleError(FileFormatError):
    """A pickle names a class or function outside the list :func:`load_pickle` accepts."""


class CachedObservations(dict):
    """One observation of the newer ``cache_observations.py`` writer: habitat's ``Observations`` read as a dict."""


class PickledRecord:
    """A networkx object read as data: ``state`` is what the pickle stored for it (its ``__dict__``)."""

    def __init__(self, *args):
        self.state: dict = {}

    def __setstate__(self, state):
        if isinstance(state, tuple) and len(state) == 2:  # (dict state, slot state)
            state = {**(state[0] or {}), **(state[1] or {})}
        self.state = dict(state) if isinstance(state, dict) else {"value": state}


def _numpy_names() -> dict[tuple[str, str], object]:
    """numpy's reconstructors under both module paths (``numpy.core`` before numpy 2, ``numpy._core`` since)."""
    multiarray = np._core.multiarray if hasattr(np, "_core") else np.core.multiarray
    numeric = np._core.numeric if hasattr(np, "_core") else np.core.numeric
    out = {}
    for package in ("numpy.core", "numpy._core"):
        out[f"{package}.multiarray", "_reconstruct"] = multiarray._reconstruct
        out[f"{package}.multiarray", "scalar"] = multiarray.scalar
        out[f"{package}.numeric", "_frombuffer"] = numeric._frombuffer
    out["numpy", "ndarray"] = np.ndarray
    out["numpy", "dtype"] = np.dtype
    for name in ("Float64DType", "Float32DType", "Float16DType", "Int64DType", "Int32DType", "UInt8DType", "BoolDType"):
        if hasattr(np.dtypes, name):
            out["numpy.dtypes", name] = getattr(np.dtypes, name)
    return out


#: networkx classes a graph pickle may hold: the graph, and the views networkx 2 caches in a graph's ``__dict__``.
NETWORKX_CLASSES = {
    ("networkx.classes.graph", "Graph"),
    *(
        ("networkx.classes.reportviews", name)
        for name in ("NodeView", "NodeDataView", "EdgeView", "EdgeDataView", "DegreeView")
    ),
    *(("networkx.classes.coreviews", name) for name in ("AtlasView", "AdjacencyView")),
}
HABITAT_OBSERVATIONS = ("habitat.core.simulator", "Observations")
_PYTHON2_MODULES = {"copy_reg": "copyreg", "__builtin__": "builtins"}


def _reconstructor(cls, base, state):
    """``copyreg._reconstructor`` (protocols 0 and 1) restricted to the classes ``find_class`` returned."""
    if cls is CachedObservations and base is dict:
        return CachedObservations(state or {})
    if cls is PickledRecord:
        return PickledRecord()
    raise pickle.UnpicklingError(f"copyreg._reconstructor of {cls!r} on {base!r} is not accepted")


def _latin1_bytes(text, encoding="latin1"):
    """``_codecs.encode`` as protocols 0-2 use it for bytes (numpy's buffers): latin-1 text to bytes, nothing else."""
    if not isinstance(text, str) or encoding not in ("latin1", "latin-1"):
        raise pickle.UnpicklingError(f"_codecs.encode of {type(text).__name__} as {encoding!r} is not accepted")
    return text.encode("latin1")


class _RestrictedUnpickler(pickle.Unpickler):
    def __init__(self, file, path: Path):
        super().__init__(file)
        self.path = path
        self.allowed = _numpy_names()

    def find_class(self, module: str, name: str):
        module = _PYTHON2_MODULES.get(module, module)  # protocols 0-2 name copyreg and builtins as Python 2 did
        if (module, name) == HABITAT_OBSERVATIONS:
            return CachedObservations
        if (module, name) in NETWORKX_CLASSES:
            return PickledRecord
        if (module, name) in self.allowed:
            return self.allowed[module, name]
        if (module, name) == ("_codecs", "encode"):
            return _latin1_bytes
        if (module, name) == ("copyreg", "_reconstructor"):
            return _reconstructor
        if (module, name) == ("builtins", "dict"):
            return dict
        if (module, name) == ("builtins", "object"):
            return object
        raise UnsafePickleError(
            f"{self.path} holds an object of class {module}.{name}, which ksaven does not read from a pickle "
            f"(it reads only numpy arrays, dicts, networkx graphs and habitat Observations, and never runs code "
            f"from a pickle); replace the file with one written by SoundSpaces' own scripts"
        )


def load_pickle(path: str | os.PathLike):
    """The object pickled in ``path``, read by the restricted unpickler (see the module docstring).

    Raises :class:`UnsafePickleError` for a pickle naming any other class, ``FileNotFoundError`` for a missing
    file and :class:`~ksaven.files.FileFormatError` for a file that is not a pickle.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing")
    with path.open("rb") as f:
        try:
            return _RestrictedUnpickler(f, path).load()
        except UnsafePickleError:
            raise
        except (pickle.UnpicklingError, EOFError, AttributeError, TypeError, ValueError, IndexError) as exc:
            raise FileFormatError(f"{path} is not a readable pickle: {exc}") from exc


__all__ = ["CachedObservations", "PickledRecord", "UnsafePickleError", "load_pickle"]
