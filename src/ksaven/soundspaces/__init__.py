"""SoundSpaces 1 data roots (Matterport3D, Replica) as ksaven worlds, read without habitat or habitat-sim.

:class:`SoundSpacesWorld` plugs a root into ksaven's env, transforms, evaluator and tables
(``ksaven evaluate --data soundspaces:ROOT``); docs/soundspaces.md says what a root holds. One module a job:
``layout`` (paths), ``unpickle`` (the restricted unpickler), ``metadata`` (graph and pose conventions),
``scene`` (one scene as a house), ``observations`` (cached views), ``audio`` (what the agent hears), ``episodes``,
``world``, ``house_file`` (Matterport3D's ``.house`` semantics), ``labels`` (per-view object and region labels from
them, for the vision classifier), and ``fixture`` (a tiny root in the exact formats).
"""

from ksaven.soundspaces.audio import SoundSpacesAudioSensor
from ksaven.soundspaces.episodes import SoundSpacesEpisode
from ksaven.soundspaces.fixture import write_fixture
from ksaven.soundspaces.layout import Layout
from ksaven.soundspaces.scene import SoundSpacesScene
from ksaven.soundspaces.unpickle import UnsafePickleError, load_pickle
from ksaven.soundspaces.world import SoundSpacesWorld, open_data, parse_data

__all__ = [
    "Layout",
    "SoundSpacesAudioSensor",
    "SoundSpacesEpisode",
    "SoundSpacesScene",
    "SoundSpacesWorld",
    "UnsafePickleError",
    "load_pickle",
    "open_data",
    "parse_data",
    "write_fixture",
]
