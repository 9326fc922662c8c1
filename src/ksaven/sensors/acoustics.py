"""Binaural room impulse responses from a house's geometry, and their direct-to-reverberant ratio.

The model (a geometric-acoustics sketch, not a wave simulation):

* **Paths.** Sound goes from the source (the goal object's centre) to the receiver (the agent's head,
  :data:`EAR_HEIGHT` above its node) along two kinds of path, each arriving after its length / c. The
  *portal path* is the shortest route through door openings (rooms are convex, so within a room the route
  is straight; between rooms it bends at the middle of each opening); every opening acts as a secondary
  source that re-radiates the intensity reaching it through its area into a half space (``A / 2πr²``),
  after spherical spreading (``1 / 4πr²``) from the source to the first opening. The *wall path* is the
  straight line, spreading spherically and losing :data:`WALL_LOSS_DB` per wall it crosses. In one room
  the two coincide: the direct sound.
* **Early reflections.** First-order image sources of the apparent source (the source itself, or the last
  opening of the portal path) in the receiver's room's four walls, floor and ceiling, each keeping
  ``1 - α`` of the energy.
* **Late reverberation.** A tail of decaying noise building up over 5 ms after the first sound, its energy
  falling 60 dB in the receiver's room's Sabine time ``RT60 = 0.161 V / (S α)``. Its level is the diffuse
  field of the source's room, ``4 (1 - α) / (S α)``, carried room by room along the portal path as steady
  energy flow through each opening: ``E_next = E · A_door / (A_next + A_door)``, with ``A = S α`` a room's
  absorption area and a 1 m x 2 m door; near the last opening, the reverberant field behind it adds
  ``E_behind · A_door / 2πr²``. The two ears get independent noise of the same envelope (a diffuse field
  is decorrelated).
* **Binaural cues.** Each path arrives from a direction relative to the agent's heading; a spherical-head
  approximation gives an interaural time difference (Woodworth: ``a/c (φ + sin φ)``, up to 0.66 ms) and a
  broadband level difference (up to :data:`ILD_MAX_DB`), the nearer ear first and louder. The model is
  left-right symmetric with no front-back cue, so turning 180° swaps the ears exactly.
* **Absorption** comes from the region type of the room (tiled bathrooms ring, carpeted bedrooms are dull,
  outdoor spaces barely reverberate); :data:`ABSORPTION`.

What it leaves out: diffraction other than the openings' re-radiation, transmission through floors, frequency
dependence of absorption, of wall loss and of the head shadow (all broadband), higher-order reflections
(the tail stands for them), reflections from furniture, and any pinna cue (so no front-back or elevation
cue). Distances are in metres, times in samples at 16 kHz.

DRR (the paper's definition): the energy of the impulse response in the first 10 ms after its peak over
its total energy, in [0, 1]; for the two ears, each from its own peak, energies summed. The audio sensor
reports 0 while the source is silent.

Examples:
    >>> from ksaven.world.house import generate_house
    >>> from ksaven.sensors.acoustics import AcousticModel, drr
    >>> house = generate_house(3, "h3")
    >>> model = AcousticModel(house)
    >>> rir = model.rir(obj=0, node=5, heading=1)
    >>> rir.shape, rir.dtype
    ((2, 8192), dtype('float32'))
    >>> 0.0 <= drr(rir) <= 1.0
    True
"""

from __future__ import annotations

import dataclasses
import heapq
import math
from collections import OrderedDict

import numpy as np

from ksaven.world import camera
from ksaven.world.house import HouseWorld
from ksaven.world.navigation import HEADING_ANGLES

SAMPLE_RATE = 16_000
SPEED_OF_SOUND = 343.0  # m/s
RIR_LENGTH = 8192  # samples: 0.51 s, past the -40 dB point of the most reverberant rooms
EAR_HEIGHT = camera.CAMERA_HEIGHT  # the head is where the camera is
CEILING = 2.5  # metres
HEAD_RADIUS = 0.0875  # metres
ILD_MAX_DB = 10.0  # level difference between the ears for a source straight to one side
DOOR_AREA = 2.0  # m^2 of an opening (1 m wide, 2 m high)
WALL_LOSS_DB = 25.0  # per wall the straight path crosses
DRR_WINDOW = 0.010  # seconds after the peak counted as direct sound
TAIL_ONSET = 0.005  # seconds over which the reverberant tail builds up after the first arrival
LEAD = 8  # samples before the earliest arrival, so the nearer ear's advance never falls before 0
_OPEN_AIR = ("outdoor", "porch/terrace/deck", "balcony")
_EAR_SIGNS = np.array([1.0, -1.0])  # left ear, right ear: the sign of the interaural offsets

#: Mean absorption coefficient of a room's surfaces, by region type (0.2 where not listed).
ABSORPTION = {
    "bathroom": 0.07,
    "toilet": 0.08,
    "spa/sauna": 0.07,
    "kitchen": 0.12,
    "laundryroom/mudroom": 0.1,
    "utilityroom/toolroom": 0.1,
    "hallway": 0.15,
    "entryway/foyer/lobby": 0.15,
    "stairs": 0.15,
    "dining room": 0.18,
    "bedroom": 0.32,
    "living room": 0.25,
    "familyroom/lounge": 0.27,
    "lounge": 0.27,
    "closet": 0.45,
    "office": 0.22,
    "workout/gym/exercise": 0.15,
    "outdoor": 0.95,
    "porch/terrace/deck": 0.85,
    "balcony": 0.85,
}


def drr(rir: np.ndarray, sample_rate: int = SAMPLE_RATE) -> float:
    """Energy in the first 10 ms after the peak over the total energy; 0 for silence.

    ``rir`` [T] or [ears, T]. For a binaural response each ear's window starts at that ear's own peak (its
    direct sound, which the interaural delay shifts between the ears), and the ears' energies are summed.
    """
    energy = np.square(np.asarray(rir, dtype=np.float64)).reshape(-1, np.shape(rir)[-1])
    total = energy.sum()
    if total <= 0:
        return 0.0
    window = int(round(DRR_WINDOW * sample_rate))
    early = sum(ear[peak : peak + window].sum() for ear, peak in zip(energy, energy.argmax(axis=1).tolist()))
    return float(early / total)


def _spread(distance: float) -> float:
    """Intensity of a unit source at ``distance`` (spherical spreading, clamped within 0.1 m)."""
    return 1.0 / (4.0 * math.pi * max(distance, 0.1) ** 2)


def _through_opening(distance: float) -> float:
    """Share of the intensity reaching an opening found ``distance`` beyond it: the opening's area radiates
    into a half space, A / (2 π r²), at most 1."""
    return min(1.0, DOOR_AREA / (2.0 * math.pi * distance**2))


def interaural(lateral: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ITD (seconds, left ear earlier when positive) and ILD (dB, left louder) for ``lateral`` = sin(azimuth)."""
    phi = np.arcsin(np.clip(lateral, -1.0, 1.0))
    return HEAD_RADIUS / SPEED_OF_SOUND * (phi + np.sin(phi)), ILD_MAX_DB * lateral


@dataclasses.dataclass(frozen=True)
class Taps:
    """Arrivals at a node: delay (s), amplitude, the world angle each comes from, and the tail's energy."""

    delay: np.ndarray  # [K]
    amplitude: np.ndarray  # [K]
    angle: np.ndarray  # [K] radians, world frame: the direction from the receiver towards the arrival
    tail_energy: float
    room: int


@dataclasses.dataclass(frozen=True)
class _Room:
    x0: float
    y0: float
    x1: float
    y1: float
    alpha: float
    rt60: float
    open_air: bool

    @property
    def absorption_area(self) -> float:
        """A = S α, square metres."""
        w, d = self.x1 - self.x0, self.y1 - self.y0
        return (2 * w * d + 2 * (w + d) * CEILING) * self.alpha

    @property
    def reverb_level(self) -> float:
        """Diffuse-field energy of a unit source in this room (Sabine): 4 (1 - α) / (S α)."""
        return 4.0 * (1.0 - self.alpha) / self.absorption_area


class AcousticModel:
    """The acoustics of one house (see the module docstring). Portal geometry is built once per house,
    source paths once per object, taps once per (object, node); impulse responses are rendered on call.

    Args:
        house: the house.
        seed: seeds the tails' noise (with the house's own seed), so responses are reproducible.
    """

    def __init__(self, house: HouseWorld, seed: int = 0):
        self.house = house
        self.rooms = [self._room(r) for r in house.rooms]
        self._sight = house.sight_boundaries
        portals, sides = [], []
        for ax, ay, bx, by in house.doors:  # the middle of each opening, and the two rooms it joins
            portals.append(((ax + bx + 1) / 2.0, (ay + by + 1) / 2.0))
            sides.append((int(house.room_map[ay, ax]), int(house.room_map[by, bx])))
        self.portals = np.array(portals, dtype=np.float64).reshape(-1, 2)
        self.portal_rooms = sides
        self._by_room: dict[int, list[int]] = {}
        for i, (a, b) in enumerate(sides):
            self._by_room.setdefault(a, []).append(i)
            self._by_room.setdefault(b, []).append(i)
        self.seed = int(seed)
        self._noise: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._sources: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._taps: dict[tuple[int, int], Taps] = {}

    @staticmethod
    def _room(room) -> _Room:
        alpha = ABSORPTION.get(room.region, 0.2)
        w, d = room.x1 - room.x0, room.y1 - room.y0
        volume = w * d * CEILING
        surface = 2 * w * d + 2 * (w + d) * CEILING
        rt60 = 0.161 * volume / (surface * alpha)
        return _Room(room.x0, room.y0, room.x1, room.y1, alpha, rt60, room.region in _OPEN_AIR)

    def room_of(self, point) -> int:
        x, y = int(math.floor(point[0])), int(math.floor(point[1]))
        return int(self.house.room_map[y, x])

    # ------------------------------------------------------------------ paths
    def _source_paths(self, obj: int) -> tuple[np.ndarray, np.ndarray]:
        """Shortest route lengths from the source to every portal [P], and the portal before each [P]."""
        if obj not in self._sources:
            source = np.array(self.house.objects[obj].center[:2])
            n = len(self.portals)
            dist, prev = np.full(n, np.inf), np.full(n, -1)
            heap = [
                (float(np.hypot(*(self.portals[p] - source))), p, -1)
                for p in self._by_room.get(self.house.objects[obj].room, [])
            ]
            heapq.heapify(heap)
            while heap:
                d, p, before = heapq.heappop(heap)
                if np.isfinite(dist[p]):
                    continue
                dist[p], prev[p] = d, before
                for room in self.portal_rooms[p]:
                    for q in self._by_room.get(room, []):
                        if not np.isfinite(dist[q]):
                            heapq.heappush(heap, (d + float(np.hypot(*(self.portals[q] - self.portals[p]))), q, p))
            self._sources[obj] = (dist, prev)
        return self._sources[obj]

    def _walls_crossed(self, a, b) -> int:
        """How many closed cell boundaries the straight segment from a to b crosses."""
        length = float(np.hypot(b[0] - a[0], b[1] - a[1]))
        steps = max(2, int(math.ceil(length / 0.05)) + 1)
        t = np.linspace(0.0, 1.0, steps)
        cells = np.floor(np.stack([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t], axis=1)).astype(np.int64)
        open_x, open_y = self._sight
        # consecutive samples in unequal cells cross a boundary; only those index open_x [H, W-1], open_y [H-1, W]
        (x0, y0), (x1, y1) = cells[:-1].T, cells[1:].T
        across_x, across_y = np.nonzero(x0 != x1)[0], np.nonzero(y0 != y1)[0]
        blocked_x = ~open_x[y0[across_x], np.minimum(x0, x1)[across_x]]
        blocked_y = ~open_y[np.minimum(y0, y1)[across_y], x1[across_y]]
        return int(np.count_nonzero(blocked_x) + np.count_nonzero(blocked_y))

    def _route(self, obj: int, last: int) -> tuple[float, float, float, float]:
        """Along the source's shortest route to portal ``last``: (length before it, intensity reaching it,
        reverberant energy of the room behind it, reverberant energy carried into the room it opens into)."""
        _, prev = self._source_paths(obj)
        route = [last]
        while prev[route[-1]] >= 0:
            route.append(int(prev[route[-1]]))
        route.reverse()
        point = np.array(self.house.objects[obj].center[:2])
        room = self.house.objects[obj].room
        energy = self.rooms[room].reverb_level
        length, intensity, behind = 0.0, None, energy
        for p in route:
            r = float(np.hypot(*(self.portals[p] - point)))
            length += r
            intensity = _spread(r) if intensity is None else intensity * _through_opening(r)
            a, b = self.portal_rooms[p]
            room = b if a == room else a
            behind = energy
            energy *= DOOR_AREA / (self.rooms[room].absorption_area + DOOR_AREA)
            point = self.portals[p]
        return length, float(intensity), behind, energy

    def taps(self, obj: int, node: int) -> Taps:
        """The arrivals at ``node`` from object ``obj``'s sound (heading-free; cached)."""
        key = (obj, node)
        if key in self._taps:
            return self._taps[key]
        house = self.house
        center = house.objects[obj].center
        source = np.array(center[:2])
        receiver = house.nav.positions[node].astype(np.float64)
        room_index = int(house.room_of_node(np.array([node]))[0])
        room = self.rooms[room_index]
        beta2 = 1.0 - room.alpha  # energy kept by one reflection
        delays, energies, angles = [], [], []

        def arrive(length: float, energy: float, towards) -> None:
            delays.append(length / SPEED_OF_SOUND)
            energies.append(energy)
            angles.append(math.atan2(towards[1] - receiver[1], towards[0] - receiver[0]))

        def mirrored(point) -> list[tuple[float, float]]:
            if room.open_air:
                return []
            return [
                (2 * room.x0 - point[0], point[1]),
                (2 * room.x1 - point[0], point[1]),
                (point[0], 2 * room.y0 - point[1]),
                (point[0], 2 * room.y1 - point[1]),
            ]

        def heights(z: float) -> list[float]:  # vertical offsets of the direct path and the floor, ceiling images
            return [EAR_HEIGHT - z, EAR_HEIGHT + z] + ([] if room.open_air else [2 * CEILING - z - EAR_HEIGHT])

        if house.objects[obj].room == room_index:  # one room: direct sound and its images
            for k, dz in enumerate(heights(center[2])):
                d = math.hypot(float(np.hypot(*(receiver - source))), dz)
                arrive(d, _spread(d) * (beta2 if k else 1.0), source)
            for image in mirrored(source):
                d = math.hypot(float(np.hypot(*(receiver - np.array(image)))), EAR_HEIGHT - center[2])
                arrive(d, _spread(d) * beta2, image)
            reverb = room.reverb_level
        else:  # through the walls, and through the openings of the shortest route
            walls = self._walls_crossed(source, receiver)
            d = math.hypot(float(np.hypot(*(receiver - source))), EAR_HEIGHT - center[2])
            arrive(d, _spread(d) * 10 ** (-WALL_LOSS_DB * walls / 10), source)
            dist, _ = self._source_paths(obj)
            entries = [p for p in self._by_room.get(room_index, []) if np.isfinite(dist[p])]
            reverb = room.reverb_level * 10 ** (-WALL_LOSS_DB * walls / 10)
            if entries:
                best = min(entries, key=lambda p: dist[p] + float(np.hypot(*(receiver - self.portals[p]))))
                before, at_door, behind, reverb = self._route(obj, best)
                door = self.portals[best]
                # the opening also radiates the reverberant field behind it, strongest close to it
                reverb += behind * _through_opening(float(np.hypot(*(receiver - door))))
                # the opening re-radiates what reaches it; its images in this room's walls and floor too
                for k, dz in enumerate(heights(EAR_HEIGHT)):
                    r = math.hypot(float(np.hypot(*(receiver - door))), dz)
                    if k or walls:  # with no wall in the way the straight path above already is this one
                        arrive(before + r, at_door * _through_opening(r) * (beta2 if k else 1.0), door)
                for image in mirrored(door):
                    r = float(np.hypot(*(receiver - np.array(image))))
                    arrive(before + r, at_door * _through_opening(r) * beta2, image)
        out = Taps(np.array(delays), np.sqrt(np.array(energies)), np.array(angles), float(reverb), room_index)
        self._taps[key] = out
        return out

    # ------------------------------------------------------------------ responses
    def unit_tail(self, room: int) -> tuple[np.ndarray, np.ndarray]:
        """The room's reverberant tail from its onset, before scaling: float64 [2, RIR_LENGTH] (independent
        noise per ear under the room's envelope), and the cumulative energy of one ear's envelope [RIR_LENGTH].
        Made on first use."""
        if room not in self._noise:
            rng = np.random.default_rng(np.random.SeedSequence([self.seed, *self.house.seed, room]))
            n = np.arange(RIR_LENGTH)
            decay = 6.9078 / (self.rooms[room].rt60 * SAMPLE_RATE)  # amplitude falls 60 dB in RT60
            envelope = np.exp(-decay * n) * np.minimum(1.0, n / (TAIL_ONSET * SAMPLE_RATE))
            self._noise[room] = (envelope * rng.standard_normal((2, RIR_LENGTH)), np.cumsum(envelope**2))
        return self._noise[room]

    def rir(self, obj: int, node: int, heading: int) -> np.ndarray:
        """float32 [2, RIR_LENGTH]: the binaural impulse response, left ear first.

        Headings 2 and 3 are the ear-swapped responses of headings 0 and 1: the head model has no
        front-back cue, so turning 180 degrees swaps the ears, exactly.
        """
        if heading >= 2:
            return self.rir(obj, node, heading - 2)[::-1].copy()
        taps = self.taps(obj, node)
        lateral = np.sin(taps.angle - HEADING_ANGLES[heading])  # > 0: the sound comes from the left
        itd, ild = interaural(lateral)
        out = np.zeros((2, RIR_LENGTH), dtype=np.float64)
        sign = _EAR_SIGNS[:, None]  # both ears at once, left first: the same arithmetic, one add.at
        when = np.round((taps.delay - sign * itd / 2) * SAMPLE_RATE).astype(np.int64) + LEAD  # [2, K]
        keep = when < RIR_LENGTH
        offsets = np.arange(2)[:, None] * RIR_LENGTH
        np.add.at(out.reshape(-1), (when + offsets)[keep], (taps.amplitude * 10 ** (sign * ild / 40))[keep])
        start = round(float(taps.delay.min()) * SAMPLE_RATE) + LEAD
        n = RIR_LENGTH - start
        if n > 0 and taps.tail_energy > 0:
            tail, energy = self.unit_tail(taps.room)
            out[:, start:] += math.sqrt(taps.tail_energy / energy[n - 1]) * tail[:, :n]
        return out.astype(np.float32)


class SpectrumCache:
    """A least-recently-used cache bounded by bytes (for impulse-response and clip spectra)."""

    def __init__(self, max_bytes: int):
        self.max_bytes = int(max_bytes)
        self._items: OrderedDict = OrderedDict()
        self.bytes = 0
        self.hits = self.misses = 0

    def get(self, key):
        item = self._items.get(key)
        if item is None:
            self.misses += 1
            return None
        self.hits += 1
        self._items.move_to_end(key)
        return item[0]

    def put(self, key, value, nbytes: int) -> None:
        if key in self._items:
            return
        self._items[key] = (value, nbytes)
        self.bytes += nbytes
        while self.bytes > self.max_bytes and len(self._items) > 1:
            _, (_, size) = self._items.popitem(last=False)
            self.bytes -= size

    def __len__(self) -> int:
        return len(self._items)
