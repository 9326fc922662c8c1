"""A curriculum of start distances: training episodes start near the goal early in a run, farther later.

``curriculum`` is a list of ``[until, max_geodesic]`` pairs: while the frames trained so far are below
``until * total_frames``, training episodes start at most ``max_geodesic`` metres (geodesic, to the goal's
nearest viewpoint) from the goal; after the last pair, anywhere the paper's sampler allows (more than 4 m). The
episodes keep every other rule of the paper's sampler, and evaluation episodes are never capped.

Why: an agent that hears the goal must also learn to Stop on a viewpoint by itself, and from the paper's
starts (median 9 m here) a young policy almost never reaches one, so the +10 of a success is almost never
seen. Starts within 6 m make successes common early (the random walk's automatic-Stop success on them is ~3x
its rate from the paper's starts), and the approach learned there carries over as the cap is lifted
(docs/training.md has what it measured).

Examples:
    >>> start_distance_limit([[0.25, 6.0], [0.5, 10.0]], frames=0, total_frames=1000)
    6.0
    >>> start_distance_limit([[0.25, 6.0], [0.5, 10.0]], frames=250, total_frames=1000)
    10.0
    >>> start_distance_limit([[0.25, 6.0], [0.5, 10.0]], frames=500, total_frames=1000) is None
    True
    >>> start_distance_limit([], frames=0, total_frames=1000) is None
    True
"""

from __future__ import annotations

from ksaven.world.episodes import MIN_GEODESIC


def check_curriculum(curriculum) -> list[tuple[float, float]]:
    """``curriculum`` as ``(until, max_geodesic)`` pairs, or a ValueError naming what is wrong and the fix."""
    pairs = []
    for i, pair in enumerate(curriculum or ()):
        if len(pair) != 2:
            raise ValueError(
                f"curriculum[{i}] = {list(pair)}: each entry is [until, max_geodesic] (a fraction of "
                "total_frames, a distance in metres), e.g. curriculum=[[0.33,6.0],[0.67,10.0]]"
            )
        until, distance = float(pair[0]), float(pair[1])
        if not 0.0 < until <= 1.0:
            raise ValueError(f"curriculum[{i}] ends at {until} of the run; give a fraction of total_frames in (0, 1]")
        if pairs and until <= pairs[-1][0]:
            raise ValueError(
                f"curriculum[{i}] ends at {until}, not after curriculum[{i - 1}] ({pairs[-1][0]}); "
                "list the stages in order"
            )
        if not distance > MIN_GEODESIC:
            raise ValueError(
                f"curriculum[{i}] caps starts at {distance} m; episodes start more than {MIN_GEODESIC} m "
                "from the goal, so give a cap above that"
            )
        pairs.append((until, distance))
    return pairs


def start_distance_limit(curriculum, frames: int, total_frames: int) -> float | None:
    """The start-distance cap (metres) for episodes begun after ``frames`` of ``total_frames``; None: no cap."""
    for until, distance in check_curriculum(curriculum):
        if frames < until * total_frames:
            return distance
    return None
