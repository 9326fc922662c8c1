"""Sensors: what the agent observes (and the privileged ground truth), plugged into the task by key.

Shipped: the pose, the goal category, the episode id, vision (rgb and depth rendered with pybullet, cached
per house), hearing (binaural audio from the procedural sound library through the house's acoustics),
and the privileged goal and oracle sensors, all through the same :class:`~ksaven.sensors.base.Sensor`
interface.
"""

from ksaven.sensors.audio import AudioSensor
from ksaven.sensors.base import Field, Sensor, SensorWorld
from ksaven.sensors.privileged import GoalSensor, OracleSensor
from ksaven.sensors.sounds import SoundLibrary
from ksaven.sensors.state import CategorySensor, EpisodeIdSensor, PoseSensor
from ksaven.sensors.vision import ViewCache, VisionSensor


def default_sensors(families: str = "default", world=None) -> list[Sensor]:
    """The sensors of the default env: pose, category, episode id, vision, audio, and the privileged goal.

    ``families`` is the procedural sound library's (:class:`~ksaven.sensors.sounds.SoundLibrary`):
    ``"default"``, or ``"shuffled"`` for the sound-family control. A ``world`` that brings its own sensors
    (:class:`~ksaven.sensors.base.SensorWorld`, a SoundSpaces root) gives those instead."""
    if isinstance(world, SensorWorld):
        return world.default_sensors(families)
    audio = AudioSensor(SoundLibrary(families=families))
    return [PoseSensor(), CategorySensor(), EpisodeIdSensor(), VisionSensor(), audio, GoalSensor()]


__all__ = [
    "AudioSensor",
    "CategorySensor",
    "EpisodeIdSensor",
    "Field",
    "GoalSensor",
    "OracleSensor",
    "PoseSensor",
    "Sensor",
    "SensorWorld",
    "ViewCache",
    "VisionSensor",
    "default_sensors",
]
