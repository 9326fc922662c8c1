"""The task's per-episode metrics, as pure functions on arrays (one entry per episode).

* success: the agent executed Stop on a viewpoint of the goal object.
* SPL = S * d0 / max(d0, p): d0 the geodesic distance from the start to the nearest viewpoint, p the
  path length walked (metres moved; collisions and turns move nothing).
* SNA = S * n* / max(n*, n): n every action taken (turns, collisions and the final Stop included), n* the
  fewest actions of a plan that walks a shortest path to a nearest viewpoint (Stop included).
* DTG: geodesic distance from where the agent ended to the nearest viewpoint.
* SWS: success in an episode whose sound had ended: the observation on which the agent chose its last
  action was silent, i.e. ``n - 1 >= duration`` (SoundSpaces' ``step_count > duration``).

The oracle, which walks the plan behind n*, scores SPL = SNA = 1 by construction.
"""

from __future__ import annotations

import numpy as np


def spl(success, d0, path_length) -> np.ndarray:
    """S * d0 / max(d0, p); an episode that starts on a viewpoint (d0 = 0, which ksaven's sampler and SoundSpaces'
    files never draw) and is won without a step scores S, the limit of a shortest path."""
    success, d0, path_length = (np.asarray(a, dtype=np.float64) for a in (success, d0, path_length))
    longest = np.maximum(d0, path_length)
    return np.where(longest > 0, success * d0 / np.maximum(longest, 1e-9), success)


def sna(success, n_star, num_actions) -> np.ndarray:
    success, n_star, num_actions = (np.asarray(a, dtype=np.float64) for a in (success, n_star, num_actions))
    return success * n_star / np.maximum(np.maximum(n_star, num_actions), 1e-9)


def sound_ended(num_actions, duration) -> np.ndarray:
    """Whether the last action was chosen on a silent observation (observation ``t`` sounds iff t < duration)."""
    return np.asarray(num_actions) - 1 >= np.asarray(duration)


def sws(success, num_actions, duration) -> np.ndarray:
    return np.asarray(success, dtype=np.float64) * sound_ended(num_actions, duration)
