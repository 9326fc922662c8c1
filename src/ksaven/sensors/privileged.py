"""Privileged sensors: ground truth for auxiliary losses, metrics and reference agents, never for policies.

* ``GoalSensor``: ``goal_rel`` float32 [2], the goal object's centre in the agent's frame (metres ahead,
  metres to the left), and ``sound_on`` bool [1], whether the goal sounds during this observation.
* ``OracleSensor``: ``at_viewpoint`` bool [1], whether the agent stands on a viewpoint of the goal, and
  ``oracle_action`` int64 [], the next action of the plan behind n* (a shortest path to a nearest
  viewpoint with the fewest turns, then Stop), and ``oracle_optimal`` bool [4], every action that begins
  such a plan (where the plan breaks a tie, what a student may equally learn). The random-walk baseline
  reads ``at_viewpoint`` (its Stop is executed for it there, as the paper describes); the oracle agent reads
  ``oracle_action``.
  ``OracleSensor(face_goal=True)`` plans to a viewpoint *and a heading that sees the goal* instead: stage 0's
  teacher, so that the Stops a student imitates are taken where the goal is in view (the plain plan may end
  on a heading that does not see it); it can take a turn or two more than n*, so the oracle agent keeps the
  plain plan.
"""

from __future__ import annotations

import numpy as np

from ksaven import keys
from ksaven.sensors.base import Field, Sensor
from ksaven.sensors.state import POSE_LIMIT, to_frame
from ksaven.world.navigation import NUM_ACTIONS, NUM_HEADINGS, first_optimal, optimal_actions


class GoalSensor(Sensor):
    fields = (
        Field(keys.GOAL_REL, (2,), np.float32, low=-POSE_LIMIT, high=POSE_LIMIT, privileged=True),
        Field(keys.SOUND_ON, (1,), np.bool_, privileged=True),
    )

    def __init__(self):
        self._goal = np.zeros((0, 2))  # [N, 2]: each slot's goal object centre, set when its episode starts

    def on_reset(self, task, rows):
        if len(self._goal) != task.num_envs:
            self._goal = np.zeros((task.num_envs, 2))
        for row in rows:
            self._goal[row] = task.house(row).objects[task.episodes[row].goal_object].center[:2]

    def observe(self, task, rows):
        r = np.asarray(rows)
        rel = to_frame(self._goal[r] - task.positions[r, task.node[r]], task.heading[r])
        return {keys.GOAL_REL: rel.astype(np.float32), keys.SOUND_ON: task.sound_on(r)[:, None]}

    def state_dict(self):
        return {"goal": self._goal.copy()}

    def load_state_dict(self, state):
        self._goal = np.array(state["goal"], copy=True)


class OracleSensor(Sensor):
    fields = (
        Field(keys.AT_VIEWPOINT, (1,), np.bool_, privileged=True),
        Field(keys.ORACLE_ACTION, (), np.int64, categories=NUM_ACTIONS, privileged=True),
        Field(keys.ORACLE_OPTIMAL, (NUM_ACTIONS,), np.bool_, privileged=True),
    )

    def __init__(self, face_goal: bool = False):
        self.face_goal = bool(face_goal)
        self._cost = np.zeros((0, 0, NUM_HEADINGS), dtype=np.int64)

    def on_reset(self, task, rows):
        n, capacity = task.num_envs, task.neighbors.shape[1]
        if self._cost.shape[:2] != (n, capacity):
            grown = np.full((n, capacity, NUM_HEADINGS), -1, dtype=np.int64)
            grown[: self._cost.shape[0], : self._cost.shape[1]] = self._cost
            self._cost = grown
        for row in rows:
            house, episode = task.house(row), task.episodes[row]
            self._cost[row] = -1
            view_points = np.asarray(episode.view_points, dtype=np.int64)
            headings = self._goal_headings(house, episode, view_points) if self.face_goal else None
            self._cost[row, : house.nav.num_nodes] = house.nav.cost_to_go(view_points, headings)

    @staticmethod
    def _goal_headings(house, episode, view_points: np.ndarray) -> np.ndarray:
        """bool [V, 4]: the headings that see the goal from each of the episode's view points."""
        if not hasattr(house, "viewpoint_headings"):
            raise ValueError(
                f"OracleSensor(face_goal=True) needs houses that know which headings see an object; "
                f"{type(house).__name__} does not: use face_goal=False (imitation.teacher_faces_goal=false)"
            )
        nodes, headings = house.viewpoints(episode.goal_object), house.viewpoint_headings(episode.goal_object)
        index = {int(n): i for i, n in enumerate(nodes)}
        missing = [int(v) for v in view_points if int(v) not in index]
        if missing:
            raise ValueError(
                f"episode {episode.episode_id}: view points {missing[:5]} are not viewpoints of its goal object in "
                f"{house.house_id}; the episode file was built for another world: rebuild it with "
                "`ksaven episodes build --force`"
            )
        return headings[[index[int(v)] for v in view_points]]

    def observe(self, task, rows):
        r = np.asarray(rows)
        optimal = optimal_actions(self._cost[r], task.neighbors[r], task.node[r], task.heading[r])
        action = first_optimal(optimal)
        at = task.is_viewpoint[r, task.node[r]]
        return {keys.AT_VIEWPOINT: at[:, None], keys.ORACLE_ACTION: action, keys.ORACLE_OPTIMAL: optimal}

    def state_dict(self):
        return {"cost": self._cost.copy()}

    def load_state_dict(self, state):
        self._cost = np.array(state["cost"], copy=True)
