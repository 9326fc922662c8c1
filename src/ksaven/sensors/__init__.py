"""Sensors: what the agent observes (and the privileged ground truth), plugged into the task by key.

This issue's sensors are the pose, the goal category, the episode id and the privileged goal and oracle
sensors; vision and audio plug in through the same :class:`~ksaven.sensors.base.Sensor` interface.
"""

from ksaven.sensors.base import Field, Sensor
from ksaven.sensors.privileged import GoalSensor, OracleSensor
from ksaven.sensors.state import CategorySensor, EpisodeIdSensor, PoseSensor


def default_sensors() -> list[Sensor]:
    """The sensors of the default env: pose, category, episode id, and the privileged goal sensor."""
    return [PoseSensor(), CategorySensor(), EpisodeIdSensor(), GoalSensor()]


__all__ = [
    "CategorySensor",
    "EpisodeIdSensor",
    "Field",
    "GoalSensor",
    "OracleSensor",
    "PoseSensor",
    "Sensor",
    "default_sensors",
]
