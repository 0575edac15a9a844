"""Environment generators: the paper's office, cave and maze, drawn from a seed.

The paper's own maps are not published under an open licence, so darepro generates maps of
the same character and size (paper, Fig. 3). Each generator is a pure function of its seed
(and an optional config dataclass) returning a :class:`~darepro.world.mapfile.WallMap`
whose coordinates are already rounded as the map file writes them; the same seed gives the
same file, byte for byte. Look generators up by name:

>>> environment_names()
['cave', 'maze', 'office']
>>> get_environment("office").paper_bbox_m
(132.0, 44.0)
>>> get_environment("ofice")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
darepro.errors.UnknownNameError: unknown environment 'ofice' (did you mean 'office'?); ...
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from darepro.errors import UnknownNameError
from darepro.world.generators import cave, maze, office
from darepro.world.generators.geometry import check_seed
from darepro.world.mapfile import WallMap


@dataclass(frozen=True)
class Environment:
    """A registered environment generator and the paper's figures for it.

    Parameters
    ----------
    name : str
        Registry name (``make-map NAME``).
    summary : str
        One line for listings.
    generate : callable
        ``generate(seed) -> WallMap``.
    paper_interior_m2 : float
        Interior area the paper gives (Fig. 3), square metres.
    paper_bbox_m : (float, float)
        Bounding box the paper gives, width x height, metres.

    """

    name: str
    summary: str
    generate: Callable[[int], WallMap]
    paper_interior_m2: float
    paper_bbox_m: tuple[float, float]


_ENVIRONMENTS = {
    e.name: e
    for e in (
        Environment(
            "office",
            "floor plan: looping corridors, rooms, open plan with cubicles, lecture halls",
            office.generate,
            4755.0,
            (132.0, 44.0),
        ),
        Environment(
            "cave",
            "organic rock walls: caverns, pillars, pockets and narrow passages",
            cave.generate,
            3651.0,
            (80.0, 80.0),
        ),
        Environment(
            "maze",
            "corridor maze: dead ends of every depth, a few loops",
            maze.generate,
            1300.0,
            (49.0, 49.0),
        ),
    )
}


def environment_names() -> list[str]:
    """Return the registered environment names, sorted."""
    return sorted(_ENVIRONMENTS)


def get_environment(name: str) -> Environment:
    """Return the environment registered as ``name``.

    Raises
    ------
    UnknownNameError
        Listing the valid names.

    """
    try:
        return _ENVIRONMENTS[name]
    except KeyError:
        raise UnknownNameError("environment", name, _ENVIRONMENTS) from None


def make_map(name: str, seed: int) -> WallMap:
    """Generate environment ``name`` from ``seed`` (validated: an integer in [0, 2**63))."""
    env = get_environment(name)
    return env.generate(check_seed(seed))


__all__ = ["Environment", "environment_names", "get_environment", "make_map"]
