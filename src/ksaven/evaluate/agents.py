"""Reference agents: the paper's random walk and the oracle, as TorchRL policies on the env's tensordicts.

Both read privileged keys and say so: they are yardsticks, not learners. Each lists the sensors it
reads in ``sensors``; the evaluator builds its env with exactly those (neither listens or looks, so
neither pays for audio or vision).
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from ksaven import keys
from ksaven.sensors import EpisodeIdSensor, OracleSensor, PoseSensor, Sensor
from ksaven.world.navigation import MOVE_FORWARD, STOP, TURN_LEFT, TURN_RIGHT

STOP_PROBABILITY = 0.01
MOVE_PROBABILITY = 0.33  # each of MoveForward, TurnLeft, TurnRight

_MASK64 = (1 << 64) - 1


def counter_uniform(seed: int, episode_id: np.ndarray, t: np.ndarray) -> np.ndarray:
    """float64 [B] in [0, 1): a draw that depends only on (seed, episode id, step).

    SplitMix64 (Steele, Lea and Flood 2014) over the three integers. Written by hand because numpy has
    no vectorised counter-based generator; it makes the random walk of an episode independent of which
    batch slot ran it, with no per-slot state to keep in sync.
    """
    with np.errstate(over="ignore"):  # arithmetic modulo 2**64 is the point
        x = (
            (np.uint64(seed & _MASK64) * np.uint64(0x9E3779B97F4A7C15))
            ^ (episode_id.astype(np.uint64) * np.uint64(0xBF58476D1CE4E5B9))
            ^ (t.astype(np.uint64) * np.uint64(0x94D049BB133111EB))
        )
        x = x + np.uint64(0x9E3779B97F4A7C15)
        x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        x = x ^ (x >> np.uint64(31))
    return (x >> np.uint64(11)).astype(np.float64) / float(1 << 53)


class RandomWalkAgent(TensorDictModuleBase):
    """The paper's random walk: MoveForward, TurnLeft and TurnRight with probability 0.33 each and Stop with
    0.01; Stop is executed for it once it stands on a viewpoint (read from the privileged ``at_viewpoint``).

    Its draws depend on ``(seed, episode_id, t)`` only, so an episode gives the same walk in any slot.

    Examples:
        >>> agent = RandomWalkAgent(seed=0)
        >>> agent.in_keys
        ['at_viewpoint', 'episode_id', 'pose']
    """

    sensors: tuple[type[Sensor], ...] = (PoseSensor, EpisodeIdSensor, OracleSensor)

    def __init__(self, seed: int = 0):
        super().__init__()
        self.seed = int(seed)
        self.in_keys = [keys.AT_VIEWPOINT, keys.EPISODE_ID, keys.POSE]
        self.out_keys = [keys.ACTION]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        episode = tensordict.get(keys.EPISODE_ID).reshape(-1).cpu().numpy()
        t = tensordict.get(keys.POSE)[..., 3].reshape(-1).cpu().numpy().astype(np.int64)
        u = counter_uniform(self.seed, episode, t)
        action = np.where(
            u < STOP_PROBABILITY,
            STOP,
            np.where(
                u < STOP_PROBABILITY + MOVE_PROBABILITY,
                MOVE_FORWARD,
                np.where(u < STOP_PROBABILITY + 2 * MOVE_PROBABILITY, TURN_LEFT, TURN_RIGHT),
            ),
        )
        at_viewpoint = tensordict.get(keys.AT_VIEWPOINT).reshape(-1).cpu().numpy()
        action = np.where(at_viewpoint, STOP, action)
        shape = tensordict.get(keys.EPISODE_ID).shape[:-1]
        return tensordict.set(keys.ACTION, torch.as_tensor(action, device=tensordict.device).reshape(shape))


class OracleAgent(TensorDictModuleBase):
    """Follows the plan behind n*: a shortest path to a nearest viewpoint with the fewest turns, then Stop.
    Reads the privileged ``oracle_action``; it scores SR = SPL = SNA = 1 on every episode."""

    sensors: tuple[type[Sensor], ...] = (PoseSensor, EpisodeIdSensor, OracleSensor)

    def __init__(self):
        super().__init__()
        self.in_keys = [keys.ORACLE_ACTION]
        self.out_keys = [keys.ACTION]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict.set(keys.ACTION, tensordict.get(keys.ORACLE_ACTION).clone())


REFERENCE_AGENTS = {"random": RandomWalkAgent, "oracle": OracleAgent}


def make_agent(name: str, seed: int = 0) -> TensorDictModuleBase:
    """A reference agent by name: ``random`` or ``oracle``."""
    if name not in REFERENCE_AGENTS:
        raise ValueError(f"unknown agent {name!r}; expected one of {tuple(REFERENCE_AGENTS)}")
    return RandomWalkAgent(seed=seed) if name == "random" else OracleAgent()
