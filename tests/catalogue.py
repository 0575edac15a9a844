"""A catalogue of small named maps, run through every operation and every planner.

Each entry is (walls, start point in metres). Walls are built from shapely geometry or raw
segments; all maps are small enough for exact tests and reference implementations.
"""

from __future__ import annotations

import numpy as np
from shapely.geometry import Polygon, box

from darepro.config import EpisodeConfig
from darepro.world.mapfile import WallMap, segments_from_geometry
from darepro.world.truth import World, build_world


def _walls(*parts, name: str) -> WallMap:
    segs = []
    for p in parts:
        if isinstance(p, np.ndarray | list | tuple) and not hasattr(p, "geom_type"):
            segs.append(np.asarray(p, dtype=float).reshape(-1, 4))
        else:
            segs.append(segments_from_geometry(p))
    return WallMap(np.concatenate(segs), name=name)


def small_room() -> tuple[WallMap, tuple[float, float]]:
    """A 4 x 3 m room."""
    return _walls(box(0, 0, 4, 3), name="small_room"), (1.1, 1.1)


def corridor() -> tuple[WallMap, tuple[float, float]]:
    """A 30 m long, 2 m wide corridor, closed at both ends."""
    return _walls(box(0, 0, 30, 2), name="corridor"), (1.1, 1.1)


def l_room_with_door() -> tuple[WallMap, tuple[float, float]]:
    """An L-shaped room (12 x 8 with a 6 x 4 notch) and a side room behind a 1 m door."""
    l_shape = Polygon([(0, 0), (12, 0), (12, 4), (6, 4), (6, 8), (0, 8)])
    segs = segments_from_geometry(l_shape)
    # side room to the right of the lower leg: x in [12, 16], y in [0, 4], door at y in [1.5, 2.5]
    segs = segs[~((segs[:, 0] == 12) & (segs[:, 2] == 12))]  # drop the wall x = 12
    extra = [
        (12, 0, 12, 1.5),
        (12, 2.5, 12, 4),
        (12, 0, 16, 0),
        (16, 0, 16, 4),
        (16, 4, 12, 4),
    ]
    return _walls(segs, extra, name="l_room_with_door"), (1.1, 1.1)


def pillared_hall() -> tuple[WallMap, tuple[float, float]]:
    """A 14 x 10 m hall with four pillars and a diagonal wall piece."""
    parts = [box(0, 0, 14, 10)]
    parts += [
        box(3 + 4 * i, 3 + 4 * j, 3.5 + 4 * i, 3.5 + 4 * j) for i in range(3) for j in range(2)
    ]
    return _walls(*parts, [(9.3, 1.2, 11.7, 2.9)], name="pillared_hall"), (1.1, 1.1)


def two_rooms_loop() -> tuple[WallMap, tuple[float, float]]:
    """Two rooms joined by two doors (a loop), with thin walls seen end-on from the start."""
    segs = [
        (0, 0, 16, 0),
        (16, 0, 16, 8),
        (16, 8, 0, 8),
        (0, 8, 0, 0),
        (8, 0, 8, 2.5),
        (8, 3.7, 8, 5.0),
        (8, 6.2, 8, 8),
        (2.125, 4.125, 6.0, 4.125),  # a free-standing thin wall pointing at the start
    ]
    return _walls(segs, name="two_rooms_loop"), (1.125, 4.125)


CATALOGUE = {
    f.__name__: f for f in (small_room, corridor, l_room_with_door, pillared_hall, two_rooms_loop)
}


def world_of(name: str, config: EpisodeConfig | None = None) -> tuple[World, tuple[int, int]]:
    """Return the catalogue map ``name`` rasterised, and its start cell."""
    cfg = config or EpisodeConfig()
    walls, start_xy = CATALOGUE[name]()
    w = build_world(walls, cfg.grid, cfg.sensor.max_range_m)
    cell = tuple(int(v) for v in w.frame.cell_of(start_xy))
    return w, (cell[0], cell[1])


def random_walls(rng: np.random.Generator, size: float = 12.0) -> WallMap:
    """A random closed room with random clutter: segments (some radial), boxes, triangles."""
    parts: list = [box(0, 0, size, size)]
    segs = []
    for _ in range(rng.integers(3, 12)):
        kind = rng.integers(3)
        cx, cy = rng.uniform(1, size - 1, 2)
        if kind == 0:
            ang = rng.uniform(0, 2 * np.pi)
            length = rng.uniform(0.2, 4)
            segs.append((cx, cy, cx + length * np.cos(ang), cy + length * np.sin(ang)))
        elif kind == 1:
            w, h = rng.uniform(0.05, 1.5, 2)
            parts.append(box(cx, cy, cx + w, cy + h))
        else:
            pts = rng.uniform(-0.8, 0.8, (3, 2)) + (cx, cy)
            poly = Polygon(pts)
            if poly.area > 1e-3:
                parts.append(poly)
    segs_arr = np.clip(np.array(segs, dtype=float).reshape(-1, 4), 0.0, size)
    return _walls(*parts, segs_arr, name="random")
