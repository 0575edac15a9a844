"""Clutter: small solid triangles scattered over the reachable interior (paper, VII-B, Fig. 6).

The paper clutters the office with "polygons, roughly 1 m, randomly placed in the reachable
environment", never so that "a section of the environment gets disconnected from the rest".
The same clutter is used for every method, a different one for each start location, and
independent ones for the true environment and for the predictions. darepro derives the
random stream of one clutter set from ``numpy.random.SeedSequence([base_seed, k, role_id])``
(``k`` the start index, ``role_id`` 0 for ``"truth"`` and 1 for ``"prediction"``), so the
three requirements hold by construction and no Python ``hash`` is involved.

A triangle is drawn around a centre chosen uniformly over the interior cells of the clean
map's reachable component: its corners lie at ``size_m / sqrt(3)`` (the circumradius of an
equilateral triangle of side ``size_m``) times a factor in ``1 +- size_jitter`` from the
centre, at angles ``phi + 2 pi i / 3 +- angle_jitter`` for a uniform orientation ``phi``.
It is rejected, and another one drawn, if it

* crosses a wall or lies partly outside the interior cells,
* comes closer than ``start_clearance_m`` to any start location of the map, or
* after rasterisation leaves the interior in more than one piece or breaks the passage rule
  of :func:`darepro.world.mapinfo.passage_report` (a 2 x 2-cell square must still reach
  every part of it), so the conservative map can still pass everywhere.

A triangle is written as its three edges plus hatch lines
(:func:`darepro.world.generators.geometry.hatch_segments`), so no free cell hides inside it.
Triangles lie inside the interior, so the cluttered map has the clean map's bounding box and
rasterises on the same frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Polygon
from skimage.measure import label

from darepro.config import EpisodeConfig, spec
from darepro.errors import ConfigError, UnknownNameError
from darepro.outputs import write_files
from darepro.world import load_world
from darepro.world.generators.geometry import check_seed, hatch_segments, quantize
from darepro.world.mapfile import WallMap, format_segments
from darepro.world.mapinfo import passage_report
from darepro.world.starts import start_cells, starts_path_for, starts_text
from darepro.world.truth import World, interior_mask, rasterize_segments

ROLES = {"truth": 0, "prediction": 1}
"""Clutter roles and their ids in the seed sequence."""


@dataclass(frozen=True)
class ClutterConfig:
    """How much clutter, and of what size."""

    density_per_100m2: float = field(
        default=2.5,
        metadata=spec("triangles per 100 m2 of interior", unit="1/100 m2", ge=0.0, le=50.0),
    )
    size_m: float = field(
        default=1.0,
        metadata=spec("side of the equilateral base triangle", unit="m", gt=0.1, le=5.0),
    )
    size_jitter: float = field(
        default=0.2, metadata=spec("relative spread of the corner distances", ge=0.0, lt=1.0)
    )
    angle_jitter_rad: float = field(
        default=0.35, metadata=spec("spread of the corner angles", unit="rad", ge=0.0, le=1.0)
    )
    start_clearance_m: float = field(
        default=1.0,
        metadata=spec("no triangle comes closer to a start location", unit="m", ge=0.0),
    )
    tries_per_triangle: int = field(
        default=30, metadata=spec("draws allowed per triangle before giving up", ge=1)
    )


def clutter_rng(base_seed: int, k: int, role: str) -> np.random.Generator:
    """Return the random generator of the clutter set for start ``k`` and ``role``."""
    if role not in ROLES:
        raise UnknownNameError("clutter role", role, ROLES)
    seq = np.random.SeedSequence([check_seed(base_seed, "clutter seed"), int(k), ROLES[role]])
    return np.random.default_rng(seq)


def sample_clutter(
    world: World,
    starts: NDArray[np.int64],
    k: int,
    role: str,
    base_seed: int,
    config: ClutterConfig | None = None,
) -> NDArray[np.float64]:
    """Draw the clutter triangles of one (map, start, role) (see the module docstring).

    Parameters
    ----------
    world : World
        The clean map.
    starts : ndarray of shape (S, 2), int64
        All start cells ``(row, col)`` of the map; none is covered.
    k : int
        Index of the start location this clutter set belongs to, ``0 <= k < S``.
    role : {"truth", "prediction"}
    base_seed : int
    config : ClutterConfig, optional

    Returns
    -------
    ndarray of shape (M, 3, 2), float64
        Triangle corners ``(x, y)``, metres, rounded as the map file writes them;
        ``M = round(density_per_100m2 * interior_area_m2 / 100)``.

    Raises
    ------
    ConfigError
        For ``k`` out of range, or when the triangles do not fit (density too high).
    UnknownNameError
        For an unknown role.

    """
    cfg = config if config is not None else ClutterConfig()
    if not 0 <= int(k) < len(starts):
        raise ConfigError(f"start: {k} is out of range; expected 0 <= k < {len(starts)}")
    rng = clutter_rng(base_seed, int(k), role)
    n = round(cfg.density_per_100m2 * world.interior_area_m2 / 100.0)
    lab = label(world.interior, connectivity=2)
    reach = lab == lab[int(starts[k][0]), int(starts[k][1])]
    cells = np.argwhere(reach)
    start_pts = shapely.points(world.frame.center_of(starts))
    walls = shapely.STRtree(shapely.linestrings(world.walls.segments.reshape(-1, 2, 2)))
    occupied = np.array(world.occupied)
    interior = reach.copy()
    out: list[NDArray[np.float64]] = []
    tries = 0
    while len(out) < n:
        if tries >= cfg.tries_per_triangle * max(n, 1):
            raise ConfigError(
                f"clutter: placed only {len(out)} of {n} triangles on {world.walls.name} in "
                f"{tries} draws; expected density_per_100m2 = {cfg.density_per_100m2} to fit, "
                "try a lower density"
            )
        tries += 1
        centre = world.frame.center_of(cells[rng.integers(len(cells))])
        centre = centre + rng.uniform(-0.5, 0.5, 2) * world.frame.cell_size
        tri = _triangle(centre, cfg, rng)
        poly = Polygon(tri)
        if walls.query(poly, predicate="intersects").size:
            continue
        if float(shapely.distance(start_pts, poly).min()) < cfg.start_clearance_m:
            continue
        corner_cells = world.frame.cell_of(tri)
        if not (world.frame.contains(corner_cells).all() and reach[tuple(corner_cells.T)].all()):
            continue
        new_occ = occupied | rasterize_segments(triangle_segments(tri[None]), world.frame)
        new_interior = interior_mask(new_occ) & reach
        lost = int(interior.sum() - new_interior.sum())
        if lost != int((interior & new_occ).sum()):
            continue  # some free cells were cut off (enclosed) by the triangle
        if label(new_interior, connectivity=2).max() != 1 or not passage_report(new_interior).ok:
            continue
        occupied, interior = new_occ, new_interior
        out.append(tri)
    return np.array(out, dtype=np.float64).reshape(-1, 3, 2)


def _triangle(
    centre: NDArray[np.float64], cfg: ClutterConfig, rng: np.random.Generator
) -> NDArray[np.float64]:
    """Corners, shape (3, 2), metres, counter-clockwise, rounded for the map file."""
    phi = rng.uniform(0.0, 2.0 * math.pi)
    ang = phi + 2.0 * math.pi * np.arange(3) / 3 + rng.uniform(-1, 1, 3) * cfg.angle_jitter_rad
    rad = cfg.size_m / math.sqrt(3.0) * (1.0 + rng.uniform(-1, 1, 3) * cfg.size_jitter)
    xy = centre + rad[:, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    seg = quantize(np.concatenate([xy, np.roll(xy, -1, axis=0)], axis=1), 3)
    return np.ascontiguousarray(seg[:, :2])


def triangle_segments(triangles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the wall segments of solid triangles: edges, then hatching.

    Parameters
    ----------
    triangles : ndarray of shape (M, 3, 2), float64
        Corners, metres.

    Returns
    -------
    ndarray of shape (N, 4), float64
        ``x0, y0, x1, y1`` per segment, metres, rounded for the map file.

    """
    tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 2)
    if tri.shape[0] == 0:
        return np.zeros((0, 4), dtype=np.float64)
    edges = np.concatenate([tri, np.roll(tri, -1, axis=1)], axis=2).reshape(-1, 4)
    hatch = [hatch_segments(Polygon(t)) for t in tri]
    return quantize(np.concatenate([edges, *hatch]))


def cluttered_walls(walls: WallMap, triangles: NDArray[np.float64], name: str) -> WallMap:
    """Return ``walls`` with the triangles' segments appended."""
    return WallMap(np.concatenate([walls.segments, triangle_segments(triangles)]), name=name)


def make_clutter(
    map_path: str | Path,
    k: int,
    role: str,
    base_seed: int,
    out: str | Path,
    config: ClutterConfig | None = None,
    episode: EpisodeConfig | None = None,
) -> int:
    """Write the cluttered map of (map file, start ``k``, role, seed) to ``out``.

    The file holds the map's walls exactly as read, then the triangles' segments, after a
    ``#`` comment naming how it was made. The map's start locations are copied beside it
    (``OUT.starts.csv``, see :func:`~darepro.world.starts.starts_path_for`), so that
    ``darepro episode --map OUT --start K`` starts where it does on the clean map.
    Returns the number of triangles.
    """
    cfg = config if config is not None else ClutterConfig()
    cfg_e = episode if episode is not None else EpisodeConfig()
    world = load_world(map_path, cfg_e.grid, cfg_e.sensor.max_range_m)
    starts = start_cells(world, map_path)
    tri = sample_clutter(world, starts, k, role, base_seed, cfg)
    seg = triangle_segments(tri)
    header = (
        f"# darepro make-clutter --map {Path(map_path).name} --start {k} --role {role} "
        f"--seed {base_seed}: {len(tri)} triangles, "
        f"density_per_100m2={cfg.density_per_100m2}, size_m={cfg.size_m}\n"
    )
    body = format_segments(np.concatenate([world.walls.segments, seg]))
    write_files(  # the map and its start locations, both or neither
        [
            (out, (header + body).encode("utf-8")),
            (starts_path_for(out), starts_text(world, starts).encode("utf-8")),
        ]
    )
    return len(tri)
