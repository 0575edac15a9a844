"""Plain reference implementations of darepro's compiled kernels, for the tests.

Each function computes the same thing as a kernel, the slow and obvious way, with shapely
geometry or scikit-image: rasterisation by box-segment intersection, the lidar by clipping
walls to each beam's sector polygon, free-cell certification by intersecting each cell with
each sector, path lengths by scikit-image's minimum-cost path, the robot's path search by
Python's heapq. They are far too slow for episodes and are not used by them.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import shapely
import shapely.ops
from numpy.typing import NDArray
from skimage.graph import MCP_Geometric

from darepro.grid import FREE, NEIGHBOURS_8, OCCUPIED, GridFrame
from darepro.sim.lidar import Scan
from darepro.sim.mapping import GROW_M, HIT_EPS_M, SLACK_M, Footprint, patch_radius
from darepro.world.truth import TOUCH_EPS_M


def rasterize_reference(segments: NDArray[np.float64], frame: GridFrame) -> NDArray[np.bool_]:
    """Occupied cells by shapely: the cell's closed square grown by TOUCH_EPS_M meets a wall."""
    out = np.zeros(frame.shape, dtype=bool)
    s = frame.cell_size
    lines = shapely.linestrings(np.asarray(segments).reshape(-1, 2, 2))
    tree = shapely.STRtree(lines)
    rr, cc = np.mgrid[0 : frame.shape[0], 0 : frame.shape[1]]
    x0 = frame.origin_xy[0] + cc.ravel() * s - TOUCH_EPS_M
    y0 = frame.origin_xy[1] + rr.ravel() * s - TOUCH_EPS_M
    boxes = shapely.box(x0, y0, x0 + s + 2 * TOUCH_EPS_M, y0 + s + 2 * TOUCH_EPS_M)
    hits = tree.query(boxes, predicate="intersects")
    out.ravel()[np.unique(hits[0])] = True
    return out


def _sector(ox: float, oy: float, a: float, b: float, radius: float) -> shapely.Polygon:
    """Return the closed sector between angles a < b (b - a < pi) as a polygon to `radius`.

    The far edge is an arc approximated from outside, so the polygon contains the true
    sector up to `radius`.
    """
    k = max(2, math.ceil((b - a) / 0.01))
    angles = np.linspace(a, b, k + 1)
    r = radius / math.cos((b - a) / (2 * k))
    pts = [(ox, oy)] + [(ox + r * math.cos(t), oy + r * math.sin(t)) for t in angles]
    return shapely.Polygon(pts)


def scan_reference(
    segments: NDArray[np.float64],
    origin_xy: NDArray[np.float64],
    theta0: float,
    n: int,
    max_range: float,
) -> Scan:
    """Scan by clipping every wall to every beam's sector polygon (shapely)."""
    ox, oy = float(origin_xy[0]), float(origin_xy[1])
    delta = 2 * math.pi / n
    lines = shapely.linestrings(np.asarray(segments).reshape(-1, 2, 2))
    origin = shapely.Point(ox, oy)
    ranges = np.full(n, max_range)
    hit = np.zeros(n, dtype=bool)
    hit_xy = np.full((n, 2), np.nan)
    near = lines[shapely.distance(lines, origin) < max_range]
    for j in range(n):
        a = theta0 + (j - 0.5) * delta
        sec = _sector(ox, oy, a, a + delta, 2 * max_range)
        parts = shapely.intersection(near, sec)
        parts = parts[~shapely.is_empty(parts)]
        if len(parts) == 0:
            continue
        d = shapely.distance(parts, origin)
        k = int(np.argmin(d))
        if d[k] < max_range:
            ranges[j] = d[k]
            hit[j] = True
            p = shapely.ops.nearest_points(origin, parts[k])[1]
            hit_xy[j] = (p.x, p.y)
    return Scan(np.array([ox, oy]), theta0, ranges, hit, hit_xy, max_range)


def footprint_reference(scan: Scan, frame: GridFrame) -> Footprint:
    """Certification by intersecting each grown cell square with each beam sector (shapely).

    A cell is free iff, for every sector the grown square meets, the farthest vertex of the
    intersection polygon is closer than the sector's range minus SLACK_M; occupied iff it
    contains a hit point. Same rule as :func:`darepro.sim.mapping.footprint`.
    """
    p = patch_radius(frame, scan.max_range)
    rc = frame.cell_of(scan.origin_xy)
    row0, col0 = int(rc[0]) - p, int(rc[1]) - p
    patch = np.zeros((2 * p + 1, 2 * p + 1), dtype=np.uint8)
    ox, oy = scan.origin_xy
    n = scan.n_rays
    delta = 2 * math.pi / n
    sectors = [
        _sector(
            ox,
            oy,
            scan.theta0 + (j - 0.5) * delta,
            scan.theta0 + (j + 0.5) * delta,
            3 * scan.max_range,
        )
        for j in range(n)
    ]
    tree = shapely.STRtree(sectors)
    s = frame.cell_size
    g = GROW_M
    for i in range(patch.shape[0]):
        for k in range(patch.shape[1]):
            r, c = row0 + i, col0 + k
            if not (0 <= r < frame.shape[0] and 0 <= c < frame.shape[1]):
                continue
            x0 = frame.origin_xy[0] + c * s - g
            y0 = frame.origin_xy[1] + r * s - g
            sq = shapely.box(x0, y0, x0 + s + 2 * g, y0 + s + 2 * g)
            corners = np.array(sq.exterior.coords)
            if np.max(np.hypot(corners[:, 0] - ox, corners[:, 1] - oy)) + SLACK_M >= scan.max_range:
                continue
            ok = True
            for j in tree.query(sq, predicate="intersects"):
                inter = shapely.intersection(sq, sectors[j])
                if inter.is_empty:
                    continue
                xy = np.asarray(shapely.get_coordinates(inter))
                m = float(np.max(np.hypot(xy[:, 0] - ox, xy[:, 1] - oy)))
                if not m + SLACK_M < scan.ranges[j]:
                    ok = False
                    break
            if ok:
                patch[i, k] = FREE
    e = HIT_EPS_M
    for j in np.flatnonzero(scan.hit):
        hx, hy = scan.hit_xy[j]
        for c in range(
            math.floor((hx - frame.origin_xy[0] - e) / s),
            math.floor((hx - frame.origin_xy[0] + e) / s) + 1,
        ):
            for r in range(
                math.floor((hy - frame.origin_xy[1] - e) / s),
                math.floor((hy - frame.origin_xy[1] + e) / s) + 1,
            ):
                i, k = r - row0, c - col0
                if 0 <= i < patch.shape[0] and 0 <= k < patch.shape[1]:
                    patch[i, k] = OCCUPIED
    return Footprint(patch, row0, col0)


def path_lengths_reference(
    passable: NDArray[np.bool_], source: tuple[int, int]
) -> NDArray[np.float64]:
    """Shortest 8-connected path lengths (cells) from ``source`` by scikit-image's MCP."""
    costs = np.where(passable, 1.0, np.inf)
    mcp = MCP_Geometric(costs, fully_connected=True)
    dist, _ = mcp.find_costs([source])
    return np.asarray(dist)


def dijkstra_reference(
    passable: NDArray[np.bool_],
    penalty: NDArray[np.int64],
    source: tuple[int, int],
    stop: NDArray[np.bool_] | None = None,
    stop_after: int = 0,
    max_length: float = math.inf,
    region: tuple[int, int, int, int] | None = None,
    connectivity: int = 8,
) -> tuple[list[int], dict[int, tuple[int, int, int, int]]]:
    """Run the robot's path search (:mod:`darepro.sim.paths`) with Python's ``heapq``.

    Labels ``(n_orth + sqrt(2) n_diag, penalty, flat index)`` are pushed on every
    improvement and stale ones skipped when popped; cells settle in increasing label order,
    neighbours relaxed in the order of :data:`~darepro.grid.NEIGHBOURS_8`.

    Returns
    -------
    settled : list of int
        Flat indices in settle order.
    labels : dict
        For each settled cell, ``(n_orth, n_diag, penalty, predecessor)``.

    """
    h, w = passable.shape
    r0, r1, c0, c1 = region if region is not None else (0, h, 0, w)
    r0, r1, c0, c1 = max(r0, 0), min(r1, h), max(c0, 0), min(c1, w)
    src = source[0] * w + source[1]
    label: dict[int, tuple[int, int, int, int]] = {src: (0, 0, 0, src)}
    heap = [(0.0, 0, src)]
    done: set[int] = set()
    settled: list[int] = []
    found = 0
    while heap:
        d, p, u = heapq.heappop(heap)
        a, b, pu, _ = label[u]
        if u in done or d != a + math.sqrt(2.0) * b or p != pu:
            continue
        if d > max_length:
            break
        done.add(u)
        settled.append(u)
        if stop is not None and stop.ravel()[u]:
            found += 1
            if 0 < stop_after <= found:
                break
        ur, uc = divmod(u, w)
        for k, (dr, dc) in enumerate(NEIGHBOURS_8[:connectivity].tolist()):
            vr, vc = ur + dr, uc + dc
            v = vr * w + vc
            if not (r0 <= vr < r1 and c0 <= vc < c1) or not passable[vr, vc] or v in done:
                continue
            na, nb = (a, b + 1) if k >= 4 else (a + 1, b)
            dv, pv = na + math.sqrt(2.0) * nb, pu + int(penalty[vr, vc])
            if v in label:
                oa, ob, op, _ = label[v]
                old = oa + math.sqrt(2.0) * ob
                if not (dv < old or (dv == old and pv < op)):
                    continue
            label[v] = (na, nb, pv, u)
            heapq.heappush(heap, (dv, pv, v))
    return settled, {u: label[u] for u in settled}


def naive_footprint_reference(
    occluders: NDArray[np.bool_],
    cell: tuple[int, int],
    p: int,
    n_rays: int,
    theta0: float,
    max_range_cells: float,
) -> NDArray[np.bool_]:
    """Cells crossed by ``n_rays`` rays from the centre of ``cell``, a plain grid traversal.

    Each ray walks from cell boundary to cell boundary (Amanatides and Woo) until it leaves
    the range, the ``(2p+1)^2`` patch or the grid, or has entered an occupied cell.

    Returns
    -------
    ndarray of shape (2p+1, 2p+1), bool

    """
    h, w = occluders.shape
    r, c = cell
    out = np.zeros((2 * p + 1, 2 * p + 1), dtype=bool)
    out[p, p] = True
    for k in range(n_rays):
        a = theta0 + 2.0 * math.pi * k / n_rays
        dx, dy = math.cos(a), math.sin(a)
        cx = cy = 0
        tx = 0.5 / abs(dx) if dx else math.inf
        ty = 0.5 / abs(dy) if dy else math.inf
        while True:
            if tx < ty:
                t, cx, tx = tx, cx + (1 if dx > 0 else -1), tx + 1.0 / abs(dx)
            else:
                t, cy, ty = ty, cy + (1 if dy > 0 else -1), ty + 1.0 / abs(dy)
            if t >= max_range_cells or abs(cx) > p or abs(cy) > p:
                break
            if not (0 <= r + cy < h and 0 <= c + cx < w):
                break
            out[cy + p, cx + p] = True
            if occluders[r + cy, c + cx]:
                break
    return out


def path_gain_reference(
    path_cells: list[tuple[int, int]],
    footprint_of: dict[tuple[int, int], NDArray[np.bool_]],
    unknown: NDArray[np.bool_],
    p: int,
    stride: int,
) -> int:
    """Return the gain of one path by plain sets.

    The gain is the number of unknown cells in the union of the footprints at every
    ``stride``-th cell after the first, and at the last, each counted once.
    """
    seen: set[tuple[int, int]] = set()
    h, w = unknown.shape
    for depth, cell in enumerate(path_cells):
        if depth == 0 or (depth % stride and depth != len(path_cells) - 1):
            continue
        fp = footprint_of[cell]
        for i, j in zip(*np.nonzero(fp), strict=True):
            rr, cc = cell[0] - p + int(i), cell[1] - p + int(j)
            if 0 <= rr < h and 0 <= cc < w and unknown[rr, cc]:
                seen.add((rr, cc))
    return len(seen)
