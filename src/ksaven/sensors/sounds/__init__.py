"""The sounds the goal objects make: a procedural library of 21 categories x 24 looping clips at 16 kHz,
and a loader for a folder of the user's own WAV clips. Both are :class:`SoundSource` s.

The map, in the order each module builds on the last:

* ``loops`` -- what every clip is, whichever source made it: the sample rate, whole seconds that loop
  through an equal-power crossfade, RMS-normalised to :data:`TARGET_RMS` under a soft peak limit;
* ``excitations`` -- the seven kinds of raw sound (bubbly, stick-slip, fibre, clicks, padded, crackle,
  voiced) that drive a family's events;
* ``blocks`` -- the building blocks of signatures: modes, resonances, envelopes, event timing, and the
  material that moves a category's frequencies and rings under another family's traits;
* ``signatures`` -- what each of the 21 categories does: its event pattern, rhythm, resonances and pitch;
* ``families`` -- which categories share traits (:data:`FAMILIES`), each family's traits
  (:data:`FAMILY_TRAITS`), and the shuffled control (:func:`family_assignment`);
* ``sources`` -- the :class:`SoundSource` interface, and what both sources share: the clip cache, looping
  by the second, the argument checks;
* ``procedural`` -- :class:`SoundLibrary`: a clip is a category's signature through its family's traits,
  the same seed giving the same samples bit for bit;
* ``folder`` -- the user's clips: :func:`load_clip_folder`, :func:`read_wav`, :class:`FolderSoundLibrary`.

What is left out: no recorded sound anywhere. These are sketches of each object's signature, enough to
make sound -> object -> region reasoning learnable and testable, and not a substitute for SoundSpaces'
freesound clips (load those with :func:`load_clip_folder`). No room acoustics (the audio sensor convolves
the dry clip with a room impulse response), no loudness differences between categories (every clip has
the same RMS), mono only.

Examples:
    >>> from ksaven.sensors.sounds import FAMILIES, SoundLibrary
    >>> FAMILIES["water"]
    ('sink', 'toilet', 'shower', 'bathtub')
    >>> library = SoundLibrary()
    >>> library.clip("sink", 0).shape, library.clip_seconds("sink", 0)
    ((64000,), 4)
    >>> library.second("sink", 0, 61).shape   # second 61 of a 4 s loop is its second 1
    (16000,)
"""

from ksaven.sensors.sounds.families import DEFAULT_FAMILY, FAMILIES, FAMILY_MODES, FAMILY_TRAITS, family_assignment
from ksaven.sensors.sounds.folder import FolderSoundLibrary, load_clip_folder, read_wav
from ksaven.sensors.sounds.loops import SAMPLE_RATE, TARGET_RMS
from ksaven.sensors.sounds.procedural import CLIP_SECONDS, SoundLibrary
from ksaven.sensors.sounds.sources import SoundSource

__all__ = [
    "CLIP_SECONDS",
    "DEFAULT_FAMILY",
    "FAMILIES",
    "FAMILY_MODES",
    "FAMILY_TRAITS",
    "SAMPLE_RATE",
    "TARGET_RMS",
    "FolderSoundLibrary",
    "SoundLibrary",
    "SoundSource",
    "family_assignment",
    "load_clip_folder",
    "read_wav",
]
