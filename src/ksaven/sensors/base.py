"""The sensor interface: how observations plug into the navigation task without changing the env.

A sensor declares its :class:`Field` s (key, shape, dtype, bounds, whether privileged) and fills them
for the rows of the batch it is asked about. The env turns fields into TorchRL specs or gymnasium spaces;
sensors know neither framework.

The task calls ``on_reset(task, rows)`` when rows start new episodes (set up per-episode state there),
then ``observe(task, rows)`` after every reset and step; ``rows`` is an int64 array of batch indices.
A sensor reads the task's public state: ``task.house(row)``, ``task.episodes[row]``, ``task.node``,
``task.heading``, ``task.t``, ``task.rng[row]`` (the episode's generator) and so on.
"""

from __future__ import annotations

import abc
import dataclasses
from typing import Protocol, runtime_checkable

import numpy as np


@dataclasses.dataclass(frozen=True)
class Field:
    """One observation entry of a sensor, per environment (no batch dimension).

    Args:
        key: the TensorDict key (from ``ksaven.keys``).
        shape: its shape per environment.
        dtype: a numpy dtype.
        low, high: bounds, when the value is bounded.
        categories: for a discrete value, how many values it takes (then low/high are ignored).
        privileged: ground truth only losses, metrics and reference agents may read.
    """

    key: str
    shape: tuple[int, ...]
    dtype: np.dtype
    low: float | None = None
    high: float | None = None
    categories: int | None = None
    privileged: bool = False

    def zeros(self, batch: int) -> np.ndarray:
        return np.zeros((batch, *self.shape), dtype=self.dtype)


class Sensor(abc.ABC):
    """Base class of sensors; see the module docstring for the contract."""

    fields: tuple[Field, ...] = ()

    def on_reset(self, task, rows: np.ndarray) -> None:  # noqa: B027 - optional hook
        """Rows ``rows`` start new episodes."""

    @abc.abstractmethod
    def observe(self, task, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Values of every field for the given rows: ``{key: array [len(rows), *shape]}``.

        The arrays must be new (not views of state the sensor keeps): the task adopts them as they are.
        """

    def state_dict(self) -> dict:
        """Whatever the sensor needs to resume exactly (per-episode state), as plain data."""
        return {}

    def load_state_dict(self, state: dict) -> None:  # noqa: B027 - stateless sensors need nothing
        """Restore what :meth:`state_dict` returned."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f.key for f in self.fields)})"


@runtime_checkable
class SensorWorld(Protocol):
    """A world that brings its own default sensors (a SoundSpaces root, ``ksaven.soundspaces``: its views and audio
    come from files, not from ksaven's renderer and acoustic model)."""

    def default_sensors(self, families: str = "default") -> list[Sensor]: ...
