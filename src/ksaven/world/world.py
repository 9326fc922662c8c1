"""``World``: the set of houses a task draws from, built lazily house by house and cached on disk.

The default world is 85 houses generated from seed 0 (68 seen, 17 unseen; see ``ontology.house_split``).
House ``i`` comes from the seed ``(world_seed, i)`` alone, so any house can be built without the others
and a world of 10 houses is the first 10 houses of the world of 85.

Houses are cached as ``<cache root>/worlds/<world key>/houses/house_XXX.json.gz``. Several processes that
need the same house at once (parallel envs, collector workers, test workers) build it once: a file lock
guards the build, the file is written atomically, and a corrupt file is rebuilt with a warning.

Examples:
    >>> from ksaven.world import World
    >>> world = World(num_houses=6, cache_dir=None)  # cache_dir=None: in memory only
    >>> world.house(0).house_id, world.house_indices("unseen")
    ('house_000', (4,))
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

from filelock import FileLock
from tqdm.auto import tqdm

from ksaven import ontology
from ksaven.cache import cache_root
from ksaven.files import FileFormatError
from ksaven.world.house import GENERATOR_VERSION, HouseWorld, generate_house

DEFAULT_SEED = 0
DEFAULT_AGAINST_PRIOR_SHARE = 0.05
_DEFAULT = object()


class World:
    """A seeded collection of houses.

    Args:
        seed: the world seed; house ``i`` is generated from ``(seed, i)``.
        num_houses: how many houses (85 in the paper's setting).
        against_prior_share: share of objects placed against the priors (see ``world.furnishing``).
        cache_dir: where house files go. The default is ``<cache root>/worlds/<key>``; ``None`` keeps the
            houses in memory only.
    """

    def __init__(
        self,
        seed: int = DEFAULT_SEED,
        num_houses: int = ontology.NUM_HOUSES,
        *,
        against_prior_share: float = DEFAULT_AGAINST_PRIOR_SHARE,
        cache_dir: str | os.PathLike | None = _DEFAULT,  # type: ignore[assignment]
    ):
        if int(num_houses) < 1:
            raise ValueError(f"num_houses must be at least 1, got {num_houses}")
        if not 0.0 <= against_prior_share <= 1.0:
            raise ValueError(f"against_prior_share must lie in [0, 1], got {against_prior_share}")
        self.seed = int(seed)
        self.num_houses = int(num_houses)
        self.against_prior_share = float(against_prior_share)
        if cache_dir is _DEFAULT:
            cache_dir = cache_root() / "worlds" / self.key
        self.directory = None if cache_dir is None else Path(cache_dir)
        self._houses: dict[int, HouseWorld] = {}

    @property
    def key(self) -> str:
        """Names this world's generated content: seed, generator version and any non-default setting."""
        key = f"seed{self.seed}-gen{GENERATOR_VERSION}"
        if self.against_prior_share != DEFAULT_AGAINST_PRIOR_SHARE:
            key += f"-odd{self.against_prior_share:g}"
        return key

    def describe(self) -> dict:
        """What identifies this world, as stored in episode files."""
        return {
            "seed": self.seed,
            "num_houses": self.num_houses,
            "generator_version": GENERATOR_VERSION,
            "against_prior_share": self.against_prior_share,
        }

    def __len__(self) -> int:
        return self.num_houses

    def __repr__(self) -> str:
        return f"World(seed={self.seed}, num_houses={self.num_houses}, directory={self.directory})"

    @staticmethod
    def house_id(index: int) -> str:
        return f"house_{index:03d}"

    def house_indices(self, split: str = "all") -> tuple[int, ...]:
        """Indices of the houses in ``split`` (``seen``, ``unseen`` or ``all``)."""
        return ontology.house_split(split, self.num_houses)

    def house_path(self, index: int) -> Path | None:
        return None if self.directory is None else self.directory / "houses" / f"{self.house_id(index)}.json.gz"

    def _check_index(self, index: int) -> int:
        if not 0 <= int(index) < self.num_houses:
            raise IndexError(f"house index {index} is out of range for a world of {self.num_houses} houses")
        return int(index)

    def _generate(self, index: int) -> HouseWorld:
        return generate_house((self.seed, index), self.house_id(index), against_prior_share=self.against_prior_share)

    def house(self, index: int) -> HouseWorld:
        """House ``index``: from memory, else from its file, else generated (and written)."""
        index = self._check_index(index)
        if index not in self._houses:
            self._houses[index] = self._load_or_build(index)
        return self._houses[index]

    def _load_or_build(self, index: int, force: bool = False) -> HouseWorld:
        path = self.house_path(index)
        if path is None:
            return self._generate(index)
        if not force and path.exists():
            house = self._try_load(path, index)
            if house is not None:
                return house
        path.parent.mkdir(parents=True, exist_ok=True)
        with FileLock(str(path) + ".lock"):
            if not force and path.exists():  # another process built it while we waited
                house = self._try_load(path, index)
                if house is not None:
                    return house
            house = self._generate(index)
            house.save(path)
        return house

    def _try_load(self, path: Path, index: int) -> HouseWorld | None:
        try:
            house = HouseWorld.load(path)
        except FileFormatError as exc:
            warnings.warn(f"rebuilding {path}: {exc}", stacklevel=3)
            return None
        if house.generator_version != GENERATOR_VERSION:
            warnings.warn(f"rebuilding {path}: written by generator version {house.generator_version}", stacklevel=3)
            return None
        expected = (self.house_id(index), (self.seed, index))
        if (house.house_id, tuple(house.seed)) != expected:  # another house's file put in its place
            warnings.warn(
                f"rebuilding {path}: it holds {house.house_id} of seed {list(house.seed)}, not "
                f"{expected[0]} of seed {list(expected[1])}",
                stacklevel=3,
            )
            return None
        return house

    def build(self, indices=None, *, force: bool = False, progress: bool = True) -> list[HouseWorld]:
        """Build (or load) the given houses, all by default; ``force`` regenerates them."""
        indices = range(self.num_houses) if indices is None else [self._check_index(i) for i in indices]
        houses = []
        for index in tqdm(indices, desc="houses", unit="house", disable=not progress, leave=False):
            if force or index not in self._houses:
                self._houses[index] = self._load_or_build(index, force=force)
            houses.append(self._houses[index])
        return houses
