"""Sensors of the agent's own state and of the task: pose, goal category, episode id.

* ``PoseSensor``: ``pose`` float32 [4] = (x, y, heading, t) in the episode-start frame: x metres ahead of
  where the agent started, y metres to its left, heading in radians (-pi, pi] relative to the start
  heading, t the number of actions taken.
* ``CategorySensor``: ``category`` float32 [21], the one-hot goal category (AudioObjectGoal reads it).
* ``EpisodeIdSensor``: ``episode_id`` int64 [1]; it seeds per-episode randomness of agents (the random
  walk), it carries no hint about the goal.
"""

from __future__ import annotations

import numpy as np

from ksaven import keys, ontology
from ksaven.sensors.base import Field, Sensor
from ksaven.world.navigation import HEADING_ANGLES, NUM_HEADINGS

_EPISODE_ID_LIMIT = float(2**62)
#: Bound on any coordinate in metres (houses are tens of metres across) and on t (500 steps at most).
POSE_LIMIT = 1000.0


def to_frame(delta: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """float [R, 2]: world-frame vectors ``delta`` [R, 2] seen from frames facing ``heading`` [R]: (ahead, left)."""
    angle = HEADING_ANGLES[heading]
    cos, sin = np.cos(angle), np.sin(angle)
    return np.stack([delta[:, 0] * cos + delta[:, 1] * sin, -delta[:, 0] * sin + delta[:, 1] * cos], axis=1)


class PoseSensor(Sensor):
    fields = (Field(keys.POSE, (4,), np.float32, low=-POSE_LIMIT, high=POSE_LIMIT),)

    def observe(self, task, rows):
        r = np.asarray(rows)
        position = task.positions[r, task.node[r]]
        start = task.positions[r, task.start_node[r]]
        xy = to_frame(position - start, task.start_heading[r])
        heading = HEADING_ANGLES[(task.heading[r] - task.start_heading[r]) % NUM_HEADINGS]
        pose = np.concatenate([xy, heading[:, None], task.t[r, None]], axis=1)
        return {keys.POSE: pose.astype(np.float32)}


class CategorySensor(Sensor):
    fields = (Field(keys.CATEGORY, (ontology.NUM_OBJECTS,), np.float32, low=0.0, high=1.0),)

    def __init__(self):
        self._one_hot = np.zeros((0, ontology.NUM_OBJECTS), dtype=np.float32)  # [N, 21], set per episode

    def on_reset(self, task, rows):
        if len(self._one_hot) != task.num_envs:
            self._one_hot = np.zeros((task.num_envs, ontology.NUM_OBJECTS), dtype=np.float32)
        for row in rows:
            self._one_hot[row] = 0.0
            self._one_hot[row, ontology.OBJECT_INDEX[task.episodes[row].object_category]] = 1.0

    def observe(self, task, rows):
        return {keys.CATEGORY: self._one_hot[np.asarray(rows)]}

    def state_dict(self):
        return {"one_hot": self._one_hot.copy()}

    def load_state_dict(self, state):
        self._one_hot = np.array(state["one_hot"], copy=True)


class EpisodeIdSensor(Sensor):
    fields = (Field(keys.EPISODE_ID, (1,), np.int64, low=0.0, high=_EPISODE_ID_LIMIT),)

    def observe(self, task, rows):
        return {keys.EPISODE_ID: task.episode_ids[np.asarray(rows), None]}
