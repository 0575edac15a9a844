"""The ground truth: a map's walls rasterised into occupied and interior cells.

A cell is *occupied* iff its closed square touches a wall (intersects a segment); all other
cells are free. The *interior* is the free space enclosed by walls: the 8-connected free
components that do not touch the grid border (a margin of free cells surrounds the walls'
bounding box, so the outside is one such component). Start locations must be interior.

"Touches" is decided with a tolerance of :data:`TOUCH_EPS_M` (one nanometre): a square
grown by it that meets a wall counts as touching. The robot's mapping certifies free cells
with a larger margin, so a cell the map calls free is free here too, whatever the rounding.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from skimage.measure import label

from darepro.config import GridConfig
from darepro.errors import MapFileError, StartLocationError
from darepro.grid import GridFrame
from darepro.world.lines import CellWalls, cell_walls, label_free_space, line_raster, public_frame
from darepro.world.lines import to_cell_units as _to_cell_units
from darepro.world.mapfile import MAX_COORDINATE_M, WallMap

TOUCH_EPS_M = 1e-9
"""Tolerance, metres, within which a wall counts as touching a cell."""


@dataclass(frozen=True, eq=False)
class SegmentIndex:
    """Uniform bucket grid over the map: for each bucket, the walls within sensor range.

    A lidar scan from any point of bucket ``b`` only needs the segments
    ``items[starts[b]:starts[b + 1]]``, so its cost does not grow with the map.

    Parameters
    ----------
    segments : ndarray of shape (N, 4), float64
        All wall segments, metres.
    origin_xy : tuple of float
        Lower-left corner of bucket ``(0, 0)``, metres.
    bucket_m : float
        Side of a bucket, metres.
    shape : tuple of int
        ``(rows, cols)`` of buckets.
    starts : ndarray of shape (rows * cols + 1,), int64
        CSR offsets into ``items``.
    items : ndarray of shape (K,), int64
        Segment indices.
    reach_m : float
        Every segment within this distance of a bucket is listed for it.

    """

    segments: NDArray[np.float64]
    origin_xy: tuple[float, float]
    bucket_m: float
    shape: tuple[int, int]
    starts: NDArray[np.int64]
    items: NDArray[np.int64]
    reach_m: float

    def candidates(self, x: float, y: float) -> NDArray[np.int64]:
        """Return indices of segments that may lie within ``reach_m`` of point ``(x, y)``."""
        col = int(math.floor((x - self.origin_xy[0]) / self.bucket_m))
        row = int(math.floor((y - self.origin_xy[1]) / self.bucket_m))
        if not (0 <= row < self.shape[0] and 0 <= col < self.shape[1]):
            return np.arange(len(self.segments), dtype=np.int64)
        b = row * self.shape[1] + col
        return self.items[self.starts[b] : self.starts[b + 1]]


def build_segment_index(
    segments: NDArray[np.float64], frame: GridFrame, reach_m: float, bucket_m: float = 1.0
) -> SegmentIndex:
    """Build the :class:`SegmentIndex` of ``segments`` over ``frame``.

    Bucket ``b`` lists every segment whose distance to the bucket's closed square is at most
    ``reach_m``: the pairs of shapely's ``STRtree.query(boxes, "dwithin", reach_m)``
    (:func:`segment_index_reference`), found without a tree query of every bucket:

    1. *Grid walk*: for each segment and each column of buckets its x range (grown by
       ``reach_m``) spans, the segment's y range over that column strip, grown by
       ``reach_m``, gives the candidate rows (a band around the segment).
    2. Each candidate's distance is computed in float64 (0 where the segment crosses the
       square, else the least of its end points' distances to the square and the square's
       corners' distances to the segment); pairs farther than :data:`INDEX_TIE_M` from
       ``reach_m`` are decided by it, and the few within it (walls exactly ``reach_m``
       from a bucket edge, common on maps drawn on a grid) by GEOS itself, as the tree
       query decides them, so the index is the same array for array.

    Parameters
    ----------
    segments : ndarray of shape (N, 4), float64
        ``x0, y0, x1, y1``, metres.
    frame : GridFrame
        The buckets cover its extent.
    reach_m : float
        Metres.
    bucket_m : float
        Side of a bucket, metres.

    """
    x0, x1, y0, y1 = frame.extent_xy
    cols = max(1, math.ceil((x1 - x0) / bucket_m))
    rows = max(1, math.ceil((y1 - y0) / bucket_m))
    seg = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
    # a few segments at a time (by their candidate pairs), so that the candidates of a
    # map of many segments never sit in memory at once; the pairs are the same
    ks, bs = [], []
    for lo, hi in _chunks(index_candidates(seg, bucket_m, reach_m), INDEX_CHUNK_CANDIDATES):
        k, b = _index_pairs(seg[lo:hi], float(x0), float(y0), bucket_m, rows, cols, reach_m)
        ks.append((k + lo).astype(np.int32 if len(seg) < 2**31 else np.int64))
        bs.append(b.astype(np.int32 if rows * cols < 2**31 else np.int64))
    k = np.concatenate(ks) if ks else np.zeros(0, np.int64)
    b = np.concatenate(bs) if bs else np.zeros(0, np.int64)
    del ks, bs
    order = np.argsort(b, kind="stable")  # by bucket; chunks come in segment order
    b = b[order]
    k = k[order].astype(np.int64)
    del order
    counts = np.bincount(b, minlength=rows * cols)
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return SegmentIndex(
        segments=segments,
        origin_xy=(float(x0), float(y0)),
        bucket_m=bucket_m,
        shape=(rows, cols),
        starts=starts,
        items=k.astype(np.int64),
        reach_m=reach_m,
    )


INDEX_CHUNK_CANDIDATES = 500_000
"""Candidate (segment, bucket) pairs examined at a time when the index is built."""

INDEX_BYTES_PER_ITEM = 44
"""Memory, bytes, per entry of :func:`index_candidates`'s estimate that building the index
takes at its peak (the pairs of every chunk, their sort and the final array), the figure a
map is checked against under a memory limit: a room of 100,000 short segments peaked at
42 bytes per entry."""

MAX_INDEX_ITEMS = 25_000_000
"""Most (segment, bucket) entries a segment index may hold (about 1 GB while it is built):
a map of 100,000 short segments in one room needs 8 million, the paper's cave 0.5 million.
Estimated before the index is built (:func:`index_candidates`)."""


def index_candidates(
    segments: NDArray[np.float64], bucket_m: float, reach_m: float
) -> NDArray[np.float64]:
    """Return, per segment, about how many buckets its index lists it in (a little more).

    A bucket is listed when its square comes within ``reach_m`` of the segment, that is
    when its centre lies in the Minkowski sum of the segment, the disc of radius ``reach_m``
    and the bucket's square: of area ``pi r^2 + 4 r b + b^2 + L (2 r + b (|cos| + |sin|))``
    for a segment of length ``L`` at angle ``theta``. Its area in buckets, plus a tenth.

    >>> index_candidates(np.array([[0.0, 0.0, 10.0, 0.0]]), 1.0, 4.5).round(1).tolist()
    [200.9]
    """
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    dx, dy = np.abs(seg[:, 2] - seg[:, 0]), np.abs(seg[:, 3] - seg[:, 1])
    r, b = reach_m, bucket_m
    area = math.pi * r * r + 4 * r * b + b * b + 2 * r * np.hypot(dx, dy) + b * (dx + dy)
    return 1.1 * area / (b * b)


def _chunks(weights: NDArray[np.float64], most: float) -> list[tuple[int, int]]:
    """Split ``range(len(weights))`` into runs whose weights sum to at most ``most`` each."""
    out, lo, total = [], 0, 0.0
    for i, w in enumerate(weights.tolist()):
        if total + w > most and i > lo:
            out.append((lo, i))
            lo, total = i, 0.0
        total += w
    if lo < len(weights):
        out.append((lo, len(weights)))
    return out


def check_index_size(walls: WallMap, reach_m: float, bucket_m: float = 1.0) -> None:
    """Refuse, before it is built, a segment index over :data:`MAX_INDEX_ITEMS` or the memory left.

    Raises
    ------
    MapFileError
        With the numbers: the segments, the entries they need (an upper bound), the budget
        or the memory the limit leaves (:func:`darepro.address_space.room_left_mb`).

    """
    from darepro.address_space import limit_text, room_left_mb

    items = float(index_candidates(walls.segments, bucket_m, reach_m).sum())
    need = items * INDEX_BYTES_PER_ITEM / 2**20
    left = room_left_mb()
    what = (
        f"{len(walls)} wall segments need about {items / 1e6:.1f} million entries in the "
        f"lidar's segment index (each segment in every {bucket_m:g} m bucket within "
        f"{reach_m:g} m of it), about {need:.0f} MB while it is built"
    )
    if items > MAX_INDEX_ITEMS:
        raise MapFileError(
            walls.name,
            None,
            f"{what}; expected at most {MAX_INDEX_ITEMS / 1e6:g} million (fewer or shorter "
            "segments: a wall drawn as many pieces, or dust, can be merged or removed)",
        )
    if left is not None and need > left:
        raise MapFileError(
            walls.name,
            None,
            f"{what}, and the limit {limit_text()} leaves {left:.0f} MB; raise the limit or "
            "use fewer or shorter segments (docs/workflow.md, Memory limits)",
        )


INDEX_TIE_M = 1e-6
"""Distances within this of the reach are left to GEOS (:func:`build_segment_index`); the
float64 distance of coordinates within 100 km of the origin errs by far less."""


def _index_pairs(
    seg: NDArray[np.float64],
    x0: float,
    y0: float,
    bucket_m: float,
    rows: int,
    cols: int,
    reach_m: float,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Return ``(segment, bucket)`` of every pair within reach, sorted by bucket, segment."""
    if len(seg) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    ax, ay, bx, by = seg[:, 0], seg[:, 1], seg[:, 2], seg[:, 3]
    xmin, xmax = np.minimum(ax, bx), np.maximum(ax, bx)
    # 1. columns of buckets within reach of the segment's x range, then in each column
    # strip the rows within reach of the segment's y range there
    c_lo = np.clip(np.floor((xmin - reach_m - x0) / bucket_m).astype(np.int64) - 1, 0, cols - 1)
    c_hi = np.clip(np.floor((xmax + reach_m - x0) / bucket_m).astype(np.int64) + 1, 0, cols - 1)
    k, c = _runs(c_lo, c_hi - c_lo + 1)
    sx0 = x0 + c * bucket_m - reach_m  # the column strip, grown by the reach
    sx1 = x0 + (c + 1) * bucket_m + reach_m
    lo = np.maximum(xmin[k], sx0)
    hi = np.minimum(xmax[k], sx1)
    keep = lo <= hi
    k, c, lo, hi = k[keep], c[keep], lo[keep], hi[keep]
    kax, kay, kbx, kby = ax[k], ay[k], bx[k], by[k]
    dx = kbx - kax
    vertical = dx == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        ya = kay + (lo - kax) * (kby - kay) / dx
        yb = kay + (hi - kax) * (kby - kay) / dx
    ylo = np.where(vertical, np.minimum(kay, kby), np.minimum(ya, yb))
    yhi = np.where(vertical, np.maximum(kay, kby), np.maximum(ya, yb))
    r_lo = np.clip(np.floor((ylo - reach_m - y0) / bucket_m).astype(np.int64) - 1, 0, rows - 1)
    r_hi = np.clip(np.floor((yhi + reach_m - y0) / bucket_m).astype(np.int64) + 1, 0, rows - 1)
    pair, r = _runs(r_lo, np.maximum(r_hi - r_lo + 1, 0))
    k, c = k[pair], c[pair]
    # 2. the distance of each candidate to its bucket's square: at most the distance to
    # its centre, at least that less half the diagonal; computed in full between the two
    bx0 = (x0 + c * bucket_m).astype(np.float64)
    by0 = (y0 + r * bucket_m).astype(np.float64)
    half = 0.5 * bucket_m
    d = _point_segment_distance(seg, k, bx0 + half, by0 + half)
    ring = np.flatnonzero(
        (d > reach_m - INDEX_TIE_M) & (d <= reach_m + math.sqrt(2.0) * half + INDEX_TIE_M)
    )
    d[ring] = _segment_box_distance(
        seg[k[ring]], bx0[ring], by0[ring], bx0[ring] + bucket_m, by0[ring] + bucket_m
    )
    near = d <= reach_m - INDEX_TIE_M
    # zero-length segments too: GEOS's prepared test finds a point only where it lies in
    # the box (a map file drops them; a WallMap built in code may hold some)
    point = (ax == bx) & (ay == by)
    tie = np.flatnonzero((~near & (d <= reach_m + INDEX_TIE_M)) | point[k])
    if tie.size:
        bxs = x0 + c[tie] * bucket_m
        bys = y0 + r[tie] * bucket_m
        boxes = shapely.box(bxs, bys, bxs + bucket_m, bys + bucket_m)
        shapely.prepare(boxes)  # the tree query tests prepared query geometries
        lines = shapely.linestrings(seg[k[tie]].reshape(-1, 2, 2))
        near[tie] = shapely.dwithin(boxes, lines, reach_m)
    b = r[near] * cols + c[near]
    k = k[near]
    order = np.lexsort((k, b))
    return k[order], b[order]


def _point_segment_distance(
    seg: NDArray[np.float64], k: NDArray[np.int64], px: NDArray[np.float64], py: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Distance of each point ``(px[i], py[i])`` to segment ``seg[k[i]]``, metres."""
    ax, ay = seg[k, 0], seg[k, 1]
    dx, dy = seg[k, 2] - ax, seg[k, 3] - ay
    ll = dx * dx + dy * dy
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    return np.hypot(ax + t * dx - px, ay + t * dy - py)


def _segment_box_distance(
    seg: NDArray[np.float64],
    bx0: NDArray[np.float64],
    by0: NDArray[np.float64],
    bx1: NDArray[np.float64],
    by1: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Distance of each segment ``seg[i]`` to the closed box ``[bx0, bx1] x [by0, by1]``.

    Zero where the segment meets the box; otherwise the segment and the box are disjoint
    convex sets, whose distance is reached at a vertex of one of them: the least of the end
    points' distances to the box and the corners' distances to the segment.

    >>> s = np.array([[3.0, -1.0, 3.0, 5.0], [-1.0, -1.0, 2.0, 2.0]])
    >>> z, o = np.zeros(2), np.ones(2)
    >>> _segment_box_distance(s, z, z, o, o).tolist()
    [2.0, 0.0]
    """
    ax, ay, bx, by = seg[:, 0], seg[:, 1], seg[:, 2], seg[:, 3]

    def to_box(px: NDArray[np.float64], py: NDArray[np.float64]) -> NDArray[np.float64]:
        ex = np.maximum(np.maximum(bx0 - px, px - bx1), 0.0)
        ey = np.maximum(np.maximum(by0 - py, py - by1), 0.0)
        return np.hypot(ex, ey)

    dx, dy = bx - ax, by - ay
    ll = dx * dx + dy * dy
    safe = np.where(ll > 0, ll, 1.0)

    def to_segment(px: NDArray[np.float64], py: NDArray[np.float64]) -> NDArray[np.float64]:
        t = np.clip(((px - ax) * dx + (py - ay) * dy) / safe, 0.0, 1.0)
        return np.hypot(ax + t * dx - px, ay + t * dy - py)

    d = np.minimum(to_box(ax, ay), to_box(bx, by))
    side = []
    for px, py in ((bx0, by0), (bx1, by0), (bx1, by1), (bx0, by1)):
        d = np.minimum(d, to_segment(px, py))
        side.append(np.sign(dx * (py - ay) - dy * (px - ax)))
    overlap = (
        (np.minimum(ax, bx) <= bx1)
        & (np.maximum(ax, bx) >= bx0)
        & (np.minimum(ay, by) <= by1)
        & (np.maximum(ay, by) >= by0)
    )
    s = np.stack(side)
    straddles = ~((s > 0).all(axis=0) | (s < 0).all(axis=0))
    return np.where(overlap & straddles, 0.0, d)


@dataclass(frozen=True, eq=False)
class World:
    """A map's walls and their ground-truth raster.

    Parameters
    ----------
    walls : WallMap
        The wall segments, metres.
    frame : GridFrame
        Placement of the raster.
    occupied : ndarray of shape (H, W), bool
        True where the cell's closed square touches a wall.
    interior : ndarray of shape (H, W), bool
        True for free cells enclosed by walls.
    index : SegmentIndex
        Walls near each point, for the lidar.
    sealed : ndarray of shape (H, W), bool, or None
        Under the public code's raster (``protocol.walls = "line"``,
        :mod:`darepro.world.lines`): free cells that are neither the interior nor the
        outside; the predictor treats them as unknown, never as free. None otherwise.

    """

    walls: WallMap
    frame: GridFrame
    occupied: NDArray[np.bool_]
    interior: NDArray[np.bool_]
    index: SegmentIndex
    sealed: NDArray[np.bool_] | None = None

    @functools.cached_property
    def not_predicted_free(self) -> NDArray[np.bool_]:
        """Cells the oracle predictor never predicts free: the walls, and the sealed cells."""
        if self.sealed is None:
            return self.occupied
        out = self.occupied | self.sealed
        out.setflags(write=False)
        return out

    def cell_walls(self, reach_cells: float) -> CellWalls:
        """Return the walls in cell units, indexed for rays up to ``reach_cells`` (cached)."""
        cache = self.__dict__.setdefault("_cell_walls", {})
        if reach_cells not in cache:
            cache[reach_cells] = cell_walls(self.walls.segments, self.frame, reach_cells)
        walls: CellWalls = cache[reach_cells]
        return walls

    @property
    def interior_area_m2(self) -> float:
        """Area of the interior, square metres."""
        return float(self.interior.sum()) * self.frame.cell_area

    def check_start(self, cell: tuple[int, int], what: str = "start") -> tuple[int, int]:
        """Return ``cell`` if it is an interior cell, else raise :class:`StartLocationError`."""
        r, c = int(cell[0]), int(cell[1])
        x, y = self.frame.center_of((r, c)).tolist()
        if not bool(self.frame.contains((r, c))):
            raise StartLocationError(
                f"{what} cell ({r}, {c}) at x={x:.3f}, y={y:.3f} m is outside the grid of "
                f"{self.walls.name} (shape {self.frame.shape}); expected an interior cell"
            )
        if self.occupied[r, c]:
            raise StartLocationError(
                f"{what} cell ({r}, {c}) at x={x:.3f}, y={y:.3f} m touches a wall of "
                f"{self.walls.name}; expected a free interior cell"
            )
        if not self.interior[r, c]:
            raise StartLocationError(
                f"{what} cell ({r}, {c}) at x={x:.3f}, y={y:.3f} m is outside the walls of "
                f"{self.walls.name}; expected a free interior cell"
            )
        return (r, c)


def frame_for(walls: WallMap, grid: GridConfig, public: bool = False) -> GridFrame:
    """Return the grid frame covering the walls' bounding box plus ``grid.margin_m``.

    The origin is snapped to a multiple of the cell size, and at least one cell of margin
    is kept so that the outside of the walls is connected around them. With ``public``,
    the public code's frame instead (:func:`darepro.world.lines.public_frame`: the origin
    at the walls' minimum less the margin, not snapped).

    Raises
    ------
    MapFileError
        Before anything is allocated, when the grid would have more than
        ``grid.max_cells`` cells or a coordinate lies beyond
        :data:`~darepro.world.mapfile.MAX_COORDINATE_M`; the message names the file, the
        extent and the segment farthest from the rest of the walls (usually a typo).

    """
    s = grid.cell_size_m
    seg = walls.segments
    big = np.flatnonzero(np.abs(seg).max(axis=1) > MAX_COORDINATE_M)
    if big.size:
        k = int(big[0])
        raise MapFileError(
            walls.name,
            None,
            f"segment {_segment_text(walls, k)} lies beyond +-{MAX_COORDINATE_M:g} m; "
            "expected map coordinates within 100 km of the origin",
        )
    xmin, ymin, xmax, ymax = walls.bbox
    rows, cols, x0, y0 = _grid_size((xmin, ymin, xmax, ymax), grid)
    if public:
        # (public_frame allocates nothing: the budget below is checked before any grid)
        pf = public_frame(_with_points(walls), grid.margin_m, s)
        rows, cols = pf.shape
        (x0, y0), s = pf.origin_xy, pf.cell_size
    if rows * cols > grid.max_cells:
        raise MapFileError(
            walls.name,
            None,
            f"the walls span x {xmin:g} to {xmax:g}, y {ymin:g} to {ymax:g} m, a grid of "
            f"{rows} x {cols} = {rows * cols:.3g} cells of {s:g} m with a margin of "
            f"{grid.margin_m:g} m, over the cell budget of {grid.max_cells} cells "
            f"(grid.max_cells); {_culprit(walls, grid)}",
        )
    return GridFrame((x0, y0), s, (rows, cols))


def _grid_size(
    bbox: tuple[float, float, float, float], grid: GridConfig
) -> tuple[int, int, float, float]:
    """Return ``rows, cols, x0, y0`` of the frame around ``bbox`` (no allocation)."""
    s = grid.cell_size_m
    xmin, ymin, xmax, ymax = bbox
    margin = max(grid.margin_m, s)
    x0 = math.floor((xmin - margin) / s) * s
    y0 = math.floor((ymin - margin) / s) * s
    cols = math.ceil((xmax + margin - x0) / s)
    rows = math.ceil((ymax + margin - y0) / s)
    return rows, cols, x0, y0


def _culprit(walls: WallMap, grid: GridConfig) -> str:
    """Say what makes the grid too large: one stray segment, or the grid settings."""
    seg = walls.segments
    if len(seg) > 1:
        k = outlier_segment(seg)
        rest = np.delete(seg, k, axis=0)
        xs, ys = rest[:, 0::2], rest[:, 1::2]
        rows, cols, _, _ = _grid_size((xs.min(), ys.min(), xs.max(), ys.max()), grid)
        if rows * cols <= grid.max_cells:
            return (
                f"without segment {_segment_text(walls, k)} it would fit (a mistyped coordinate?)"
            )
    return "expected a larger grid.cell_size_m, a smaller grid.margin_m or a larger budget"


def outlier_segment(segments: NDArray[np.float64]) -> int:
    """Return the index of the segment farthest from the median of all end points.

    The distance is the larger of the two end points' Chebyshev distances, so one stray
    end point (a mistyped coordinate) makes its segment the outlier.

    >>> outlier_segment(np.array([[0, 0, 5, 0], [5, 0, 5, 5], [5, 5, 4999, 5.0]]))
    2
    """
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    pts = seg.reshape(-1, 2)
    centre = np.median(pts, axis=0)
    d = np.abs(pts - centre).max(axis=1).reshape(-1, 2).max(axis=1)
    return int(np.argmax(d))


def _segment_text(walls: WallMap, k: int) -> str:
    x0, y0, x1, y1 = walls.segments[k].tolist()
    return f"{walls.where(k)} ({x0:g},{y0:g},{x1:g},{y1:g})"


def build_world(
    walls: WallMap,
    grid: GridConfig,
    reach_m: float,
    frame: GridFrame | None = None,
    rasterizer: str = "touch",
) -> World:
    """Rasterise ``walls`` into a :class:`World`.

    Parameters
    ----------
    walls : WallMap
    grid : GridConfig
        Cell size and margin.
    reach_m : float
        Sensor range the segment index must cover, metres.
    frame : GridFrame, optional
        Rasterise on this frame instead of the walls' own (prediction environments share
        the frame of the true environment).
    rasterizer : str
        ``"touch"`` (:func:`rasterize_segments`, the paper protocol) or ``"line"`` (the
        authors' public code, :mod:`darepro.world.lines`: its frame, unless ``frame`` is
        given, its lines of cells, its interior and sealed cells).

    """
    if rasterizer not in ("touch", "line"):
        raise ValueError(f"unknown wall rasterizer {rasterizer!r}; expected touch or line")
    check_index_size(walls, reach_m)  # before anything is allocated
    if frame is None:
        frame = frame_for(walls, grid, public=rasterizer == "line")
    else:
        _check_overlap(walls, frame)
    sealed = None
    if rasterizer == "touch":
        occupied = rasterize_segments(walls.segments, frame)
        interior = interior_mask(occupied)
    else:
        occupied = line_raster(_to_cell_units(_with_points(walls), frame), frame.shape)
        interior, sealed = label_free_space(occupied, walls.name)
        sealed.setflags(write=False)
    index = build_segment_index(walls.segments, frame, reach_m)
    occupied.setflags(write=False)
    interior.setflags(write=False)
    return World(
        walls=walls, frame=frame, occupied=occupied, interior=interior, index=index, sealed=sealed
    )


def _with_points(walls: WallMap) -> NDArray[np.float64]:
    """Return the segments and the zero-length ones, ``(N, 4)``, as the public code reads."""
    assert walls.points is not None
    pts = walls.points
    return np.concatenate([walls.segments, np.concatenate([pts, pts], axis=1)])


def _check_overlap(walls: WallMap, frame: GridFrame) -> None:
    """Refuse walls that miss ``frame`` entirely (a prediction map of another place)."""
    fx0, fx1, fy0, fy1 = frame.extent_xy
    xmin, ymin, xmax, ymax = walls.bbox
    if xmax < fx0 or xmin > fx1 or ymax < fy0 or ymin > fy1:
        raise MapFileError(
            walls.name,
            None,
            f"the walls (x {xmin:g} to {xmax:g}, y {ymin:g} to {ymax:g} m) do not overlap the "
            f"grid of the true map (x {fx0:g} to {fx1:g}, y {fy0:g} to {fy1:g} m); expected a "
            "prediction map in the true map's coordinates",
        )


def interior_mask(occupied: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Return free cells that are not 8-connected to the grid border.

    Parameters
    ----------
    occupied : ndarray of shape (H, W), bool

    Returns
    -------
    ndarray of shape (H, W), bool

    Examples
    --------
    >>> occ = np.zeros((5, 5), bool); occ[1, 1:4] = occ[3, 1:4] = occ[1:4, 1] = occ[1:4, 3] = True
    >>> interior_mask(occ).astype(int)[1:4, 1:4].tolist()
    [[0, 0, 0], [0, 1, 0], [0, 0, 0]]

    """
    labels = label(~occupied, connectivity=2)
    border = np.unique(np.concatenate([labels[0, :], labels[-1, :], labels[:, 0], labels[:, -1]]))
    return (labels > 0) & ~np.isin(labels, border)


def rasterize_segments(segments: NDArray[np.float64], frame: GridFrame) -> NDArray[np.bool_]:
    """Return the cells whose closed square touches any segment.

    Parameters
    ----------
    segments : ndarray of shape (N, 4), float64
        ``x0, y0, x1, y1``, metres.
    frame : GridFrame

    Returns
    -------
    ndarray of shape frame.shape, bool
        True where the cell's square, grown by :data:`TOUCH_EPS_M`, meets a segment.

    Examples
    --------
    A segment along the grid line x = 1 touches the cells on both sides of it:

    >>> f = GridFrame((0.0, 0.0), 1.0, (2, 3))
    >>> rasterize_segments(np.array([[1.0, 0.2, 1.0, 0.8]]), f).astype(int).tolist()
    [[1, 1, 0], [0, 0, 0]]

    """
    out = np.zeros(frame.shape, dtype=np.bool_)
    seg = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
    _rasterize_cells(
        seg,
        frame.origin_xy[0],
        frame.origin_xy[1],
        frame.cell_size,
        TOUCH_EPS_M / frame.cell_size,
        out,
    )
    return out


def _rasterize_cells(
    seg: NDArray[np.float64], ox: float, oy: float, s: float, e: float, out: NDArray[np.bool_]
) -> None:
    """Set the cells each segment's grown squares meet (NumPy, all segments at once).

    For every segment and every column its x range (grown by ``e`` cells) spans, the
    segment's y range over that column strip gives the rows, with the arithmetic of a loop
    over segments and columns, operation for operation (``tests/test_truth.py`` compares it
    with such a loop, compiled, bit for bit). NumPy keeps ``map-info`` and every tool that
    only rasterises free of numba's import.
    """
    rows, cols = out.shape
    u0 = (seg[:, 0] - ox) / s
    v0 = (seg[:, 1] - oy) / s
    u1 = (seg[:, 2] - ox) / s
    v1 = (seg[:, 3] - oy) / s
    umin = np.minimum(u0, u1)
    umax = np.maximum(u0, u1)
    c_lo = np.maximum(0, np.floor(umin - e).astype(np.int64) - 1)
    c_hi = np.minimum(cols - 1, np.floor(umax + e).astype(np.int64) + 1)
    k, c = _runs(c_lo, np.maximum(c_hi - c_lo + 1, 0))  # (segment, column) pairs
    a = np.maximum(umin[k], c - e)
    b = np.minimum(umax[k], c + 1 + e)
    keep = a <= b
    k, c, a, b = k[keep], c[keep], a[keep], b[keep]
    su0, sv0, su1, sv1 = u0[k], v0[k], u1[k], v1[k]
    vertical = su1 == su0
    with np.errstate(divide="ignore", invalid="ignore"):
        va = sv0 + (a - su0) * (sv1 - sv0) / (su1 - su0)
        vb = sv0 + (b - su0) * (sv1 - sv0) / (su1 - su0)
    vlo = np.where(vertical, np.minimum(sv0, sv1), np.minimum(va, vb))
    vhi = np.where(vertical, np.maximum(sv0, sv1), np.maximum(va, vb))
    r_lo = np.maximum(0, np.ceil(vlo - 1 - e).astype(np.int64))
    r_hi = np.minimum(rows - 1, np.floor(vhi + e).astype(np.int64))
    pair, r = _runs(r_lo, np.maximum(r_hi - r_lo + 1, 0))
    out[r, c[pair]] = True


def _runs(first: NDArray[np.int64], n: NDArray[np.int64]) -> tuple[NDArray[np.int64], ...]:
    """``(owner, value)`` of the runs ``first[i], first[i] + 1, ...`` of ``n[i]`` values each."""
    owner = np.repeat(np.arange(len(n)), n)
    starts = np.cumsum(n) - n
    return owner, first[owner] + (np.arange(int(n.sum())) - starts[owner])
