"""Geometry shared by the environment generators and by clutter.

A map file holds wall segments only, so a *solid* region (the rock between cave passages,
a thick maze wall, a clutter triangle) is written as its outline plus *hatch* lines: straight
segments across it, one every :data:`HATCH_SPACING_M`. Every grid cell of that size or larger
lying inside the solid then touches a segment, so the ground truth marks it occupied instead
of counting it as enclosed free space (interior), and the lidar, which never sees past the
outline, is unaffected.

Coordinates written to map files are rounded to :data:`DECIMALS` places; :func:`quantize`
applies the same rounding in memory, so a generated map and the file written from it give
the same :class:`~darepro.world.truth.World`.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import MultiPolygon, Polygon, box
from shapely.geometry.base import BaseGeometry

from darepro.config import GridConfig
from darepro.errors import ConfigError
from darepro.world.mapfile import WallMap, format_segments, segments_from_geometry
from darepro.world.truth import build_world

DECIMALS = 3
"""Decimal places of coordinates in generated map files (millimetres)."""

HATCH_SPACING_M = 0.25
"""Distance between the hatch lines that fill a solid region, metres (one grid cell)."""

MAX_SEED = 2**63 - 1
"""Largest seed accepted by the generators and by clutter."""


def check_seed(seed: object, what: str = "seed") -> int:
    """Return ``seed`` as an int if it is an integer in ``[0, 2**63 - 1]``, else raise.

    >>> check_seed(7)
    7
    >>> check_seed(-1)
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: seed: -1 is out of range; expected an integer 0 <= seed <= 9223372036854775807

    """  # noqa: E501
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ConfigError(f"{what}: expected an integer, got {seed!r}")
    if not 0 <= int(seed) <= MAX_SEED:
        raise ConfigError(
            f"{what}: {seed} is out of range; expected an integer 0 <= {what} <= {MAX_SEED}"
        )
    return int(seed)


def quantize(segments: NDArray[np.float64], decimals: int = DECIMALS) -> NDArray[np.float64]:
    """Round segments exactly as the map file writes them, dropping zero-length ones.

    Parameters
    ----------
    segments : ndarray of shape (N, 4), float64
        ``x0, y0, x1, y1``, metres.
    decimals : int
        Decimal places.

    Returns
    -------
    ndarray of shape (M, 4), float64, M <= N
        The values a reader of the written file gets back.

    Examples
    --------
    >>> quantize(np.array([[0.12345, 0.0, 1.0, 2.0], [1.0, 1.0, 1.0001, 1.0]])).tolist()
    [[0.123, 0.0, 1.0, 2.0]]

    """
    text = format_segments(segments, decimals)
    seg = np.array(
        [[float(v) for v in line.split(",")] for line in text.splitlines()], dtype=np.float64
    ).reshape(-1, 4)
    keep = (seg[:, 0] != seg[:, 2]) | (seg[:, 1] != seg[:, 3])
    return np.ascontiguousarray(seg[keep])


def hatch_segments(
    solid: BaseGeometry, spacing: float = HATCH_SPACING_M, offset: float = 0.125
) -> NDArray[np.float64]:
    """Return horizontal segments filling a solid region.

    The lines are ``y = offset + k * spacing`` (every integer ``k``), clipped to ``solid``.
    Any closed cell square of side ``>= spacing`` inside ``solid`` meets one of them.

    Parameters
    ----------
    solid : shapely Polygon or MultiPolygon
        The region, metres.
    spacing : float
        Distance between lines, metres.
    offset : float
        Height of the line ``k = 0``, metres.

    Returns
    -------
    ndarray of shape (N, 4), float64
        ``x0, y0, x1, y1`` per segment, bottom to top, left to right.

    Examples
    --------
    >>> hatch_segments(box(0, 0, 1, 0.5)).tolist()
    [[0.0, 0.125, 1.0, 0.125], [0.0, 0.375, 1.0, 0.375]]

    """
    if solid.is_empty:
        return np.zeros((0, 4), dtype=np.float64)
    xmin, ymin, xmax, ymax = solid.bounds
    k0 = math.ceil((ymin - offset) / spacing)
    k1 = math.floor((ymax - offset) / spacing)
    ys = offset + np.arange(k0, k1 + 1) * spacing
    if ys.size == 0:
        return np.zeros((0, 4), dtype=np.float64)
    lines = shapely.linestrings(
        np.stack(
            [
                np.stack([np.full_like(ys, xmin - 1), ys], 1),
                np.stack([np.full_like(ys, xmax + 1), ys], 1),
            ],
            axis=1,
        )
    )
    pieces = shapely.intersection(lines, solid)
    segs = [segments_from_geometry(p) for p in pieces if not p.is_empty]
    out = np.concatenate(segs) if segs else np.zeros((0, 4), dtype=np.float64)
    # Left to right, one direction, sorted: independent of GEOS's part order.
    x0 = np.minimum(out[:, 0], out[:, 2])
    x1 = np.maximum(out[:, 0], out[:, 2])
    out = np.stack([x0, out[:, 1], x1, out[:, 3]], axis=1)
    order = np.lexsort((out[:, 0], out[:, 1]))
    return np.ascontiguousarray(out[order])


def free_space_walls(
    free: Polygon | MultiPolygon, name: str, grid: GridConfig | None = None
) -> WallMap:
    """Return the walls of a free-space region whose complement is solid.

    The walls are the outline of ``free`` (its exterior and hole rings). Holes (solid
    islands) are hatched; so is any other solid part that would enclose free grid cells:
    after rasterising the outline on ``grid``, every interior component but the largest lies
    inside the solid and the solid around it is hatched, until one component is left.

    Parameters
    ----------
    free : shapely Polygon or MultiPolygon
        The free space, metres; valid.
    name : str
        Name of the returned map.
    grid : GridConfig, optional
        Raster used for the check (default: the paper's 0.25 m cells).

    Returns
    -------
    WallMap
        Quantized segments: outline first, then hatching.

    """
    grid = grid if grid is not None else GridConfig()
    outline = quantize(segments_from_geometry(free))
    polys = list(free.geoms) if isinstance(free, MultiPolygon) else [free]
    holes = [Polygon(r) for p in polys for r in p.interiors]
    parts = [outline]
    if holes:
        parts.append(quantize(hatch_segments(shapely.union_all(holes))))
    solid = box(*free.bounds).buffer(2.0, join_style="mitre").difference(free)
    for _ in range(4):
        walls = WallMap(np.concatenate(parts), name=name)
        world = build_world(walls, grid, reach_m=0.0)
        labels = _components(world.interior)
        if labels.max() <= 1:
            return walls
        stray = (labels > 1).nonzero()
        centres = world.frame.center_of(np.stack(stray, axis=1))
        half = world.frame.cell_size
        cells = shapely.union_all(
            shapely.box(
                centres[:, 0] - half,
                centres[:, 1] - half,
                centres[:, 0] + half,
                centres[:, 1] + half,
            )
        )
        parts.append(quantize(hatch_segments(solid.intersection(cells))))
    return WallMap(np.concatenate(parts), name=name)


def _components(interior: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Label 8-connected components, the largest as 1 (ties: lowest first label)."""
    from skimage.measure import label

    lab = label(interior, connectivity=2)
    if lab.max() == 0:
        return lab
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    order = np.argsort(-sizes, kind="stable")
    remap = np.zeros(sizes.size, dtype=np.int64)
    remap[order[: lab.max()]] = np.arange(1, lab.max() + 1)
    return remap[lab]
