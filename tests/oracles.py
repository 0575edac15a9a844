"""Plain reference implementations of darepro's compiled kernels: the tests' oracles.

Each function computes the same thing as a kernel of ``src/darepro``, the slow and obvious
way, with shapely geometry, scikit-image, SciPy or NumPy masks: rasterisation by box-segment
intersection, the lidar by clipping walls to each beam's sector polygon, free-cell
certification by intersecting each cell with each sector, path lengths by scikit-image's
minimum-cost path, the robot's path search by Python's heapq, predictions and map updates
by masks, distance advantage by searching every candidate. They are far too slow for
episodes, and no code of the package calls them: the tests compare the kernels with them
(``benchmarks/bench_world_build.py`` times the segment index against its reference).
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import shapely
import shapely.ops
from numpy.typing import NDArray
from scipy import ndimage
from skimage.graph import MCP_Geometric

from darepro.grid import FREE, NEIGHBOURS_8, OCCUPIED, UNKNOWN, GridFrame
from darepro.sim.distances import WindowGraph, distance_field
from darepro.sim.frontiers import frontier_mask, raw_frontier_mask
from darepro.sim.lidar import Scan
from darepro.sim.mapping import GROW_M, HIT_EPS_M, SLACK_M, Footprint, patch_radius
from darepro.sim.paths import clearance, wall_penalty
from darepro.sim.planners.distance_advantage import BOUND_SLACK
from darepro.sim.planners.local import LocalView, passable_window
from darepro.sim.predictions import Window
from darepro.sim.robot_map import RobotMap
from darepro.world.truth import TOUCH_EPS_M, SegmentIndex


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


# The plain reference of src/darepro/sim/predictions.py
def predict_plain(
    grid: NDArray[np.uint8],
    prediction_occupied: NDArray[np.bool_],
    window: Window,
    c_p: float,
) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
    """:func:`predict` with NumPy masks (the reference of its compiled loop, for tests)."""
    sl = window.slices()
    out = grid[sl].copy()
    unknown = out == UNKNOWN
    if c_p <= 0.0 or not unknown.any():
        return out, np.zeros(out.shape, dtype=np.bool_)
    mask = unknown if math.isinf(c_p) else within_range_of_known_plain(grid, window, c_p) & unknown
    occ = prediction_occupied[sl]
    out[mask & occ] = OCCUPIED
    out[mask & ~occ] = FREE
    return out, mask


# The plain reference of src/darepro/sim/predictions.py
def within_range_of_known_plain(
    grid: NDArray[np.uint8], window: Window, c_p: float
) -> NDArray[np.bool_]:
    """:func:`_within_range_of_known` by SciPy's Euclidean distance transform (reference)."""
    er0, er1, ec0, ec1 = _grown(window, c_p, grid.shape)
    unknown = grid[er0:er1, ec0:ec1] == UNKNOWN
    if unknown.all():
        return np.zeros(window.shape, dtype=np.bool_)
    d = ndimage.distance_transform_edt(unknown)
    inner = d[window.r0 - er0 : window.r1 - er0, window.c0 - ec0 : window.c1 - ec0]
    return np.asarray(inner <= c_p)


# The plain reference of src/darepro/sim/mapping.py
def integrate_plain(
    grid: NDArray[np.uint8], fp: Footprint
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """:func:`integrate` with NumPy masks (the reference of its compiled loop, for tests)."""
    h, w = grid.shape
    p = fp.patch
    r0, c0 = max(fp.row0, 0), max(fp.col0, 0)
    r1, c1 = min(fp.row0 + p.shape[0], h), min(fp.col0 + p.shape[1], w)
    if r0 >= r1 or c0 >= c1:
        empty = np.zeros((0, 2), dtype=np.int64)
        return empty, empty.copy()
    sub = grid[r0:r1, c0:c1]
    ps = p[r0 - fp.row0 : r1 - fp.row0, c0 - fp.col0 : c1 - fp.col0]
    unknown = sub == UNKNOWN
    new_free = unknown & (ps == FREE)
    new_occ = unknown & (ps == OCCUPIED)
    sub[new_free] = FREE
    sub[new_occ] = OCCUPIED
    offset = np.array([r0, c0], dtype=np.int64)
    return np.argwhere(new_free) + offset, np.argwhere(new_occ) + offset


# The plain reference of src/darepro/sim/frontiers.py
def update_frontiers_plain(
    frontier: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    box: tuple[int, int, int, int],
    rule: str = "adjacent8",
) -> int:
    """Do :func:`update_frontiers` in NumPy, through :func:`frontier_mask` of the whole grid.

    The reference of the tests for both rules.
    """
    h, w = grid.shape
    r0, r1, c0, c1 = box
    # a change reaches one cell further (adjacency), and decimation one more
    m = 1 if rule == "adjacent8" else 2
    a0, a1, b0, b1 = max(0, r0 - m), min(h, r1 + m), max(0, c0 - m), min(w, c1 + m)
    new = frontier_mask(grid, unobservable, rule)[a0:a1, b0:b1]
    old = frontier[a0:a1, b0:b1]
    delta = int(np.count_nonzero(new)) - int(np.count_nonzero(old))
    frontier[a0:a1, b0:b1] = new
    return delta


# The plain reference of src/darepro/sim/gain.py
def pack_rows_plain(mask: NDArray[np.bool_]) -> NDArray[np.uint64]:
    """:func:`pack_rows` in NumPy (``np.packbits``), the reference of a test."""
    rows, cols = mask.shape
    words = (cols + 63) // 64
    padded = np.zeros((rows, words * 64), dtype=np.bool_)
    padded[:, :cols] = mask
    packed = np.packbits(padded, axis=1, bitorder="little")
    return packed.view("<u8").astype(np.uint64).reshape(rows, words)


# The plain reference of src/darepro/world/truth.py
def segment_index_reference(
    segments: NDArray[np.float64], frame: GridFrame, reach_m: float, bucket_m: float = 1.0
) -> SegmentIndex:
    """:func:`build_segment_index` by a shapely STRtree query of every bucket (the reference).

    Slower (about 10 s for the 12637 segments of a 1700 x 1000 pixel image map); the tests
    and ``benchmarks/bench_world_build.py`` check that both give the same index.
    """
    x0, x1, y0, y1 = frame.extent_xy
    cols = max(1, math.ceil((x1 - x0) / bucket_m))
    rows = max(1, math.ceil((y1 - y0) / bucket_m))
    bx = x0 + np.arange(cols) * bucket_m
    by = y0 + np.arange(rows) * bucket_m
    gx, gy = np.meshgrid(bx, by)  # (rows, cols)
    boxes = shapely.box(gx.ravel(), gy.ravel(), gx.ravel() + bucket_m, gy.ravel() + bucket_m)
    lines = shapely.linestrings(segments.reshape(-1, 2, 2))
    tree = shapely.STRtree(lines)
    pairs = tree.query(boxes, predicate="dwithin", distance=reach_m)
    bucket_ids, seg_ids = pairs[0], pairs[1]
    order = np.lexsort((seg_ids, bucket_ids))
    bucket_ids, seg_ids = bucket_ids[order], seg_ids[order]
    counts = np.bincount(bucket_ids, minlength=rows * cols)
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return SegmentIndex(
        segments=segments,
        origin_xy=(float(x0), float(y0)),
        bucket_m=bucket_m,
        shape=(rows, cols),
        starts=starts,
        items=seg_ids.astype(np.int64),
        reach_m=reach_m,
    )


# The plain reference of src/darepro/sim/planners/distance_advantage.py
def branch_and_bound_plain(
    graph: WindowGraph,
    cells: NDArray[np.int64],
    d_robot: NDArray[np.float64],
    upper: NDArray[np.float64],
    reach: NDArray[np.float64],
) -> tuple[int, NDArray[np.bool_], NDArray[np.float64]]:
    """The loop of :func:`darepro.sim.planners.distance_advantage._argmax_distance_advantage`
    in NumPy: the same parameters, bounds, search order and returns (its docstring).
    """
    k = len(cells)
    in_r = np.isfinite(reach)
    x = reach[in_r]
    n = x.size
    a = reach[cells[:, 0], cells[:, 1]]
    upper = upper + BOUND_SLACK * (1.0 + np.abs(upper))
    farness = np.full(k, np.nan)
    evaluated = np.zeros(k, dtype=np.bool_)
    best = -1
    best_score = -math.inf
    while True:
        bound = np.where(evaluated, -math.inf, upper - d_robot)
        i = int(np.argmax(bound))  # first maximum: the nearer candidate on ties
        if bound[i] == -math.inf:
            break
        if best >= 0 and (bound[i] < best_score or (bound[i] == best_score and i > best)):
            break
        dist, total, count = graph.distances((int(cells[i, 0]), int(cells[i, 1])))
        far = total / count
        farness[i] = far
        evaluated[i] = True
        score = far - d_robot[i]
        if score > best_score or (score == best_score and i < best):
            best, best_score = i, score
        b = dist[cells[:, 0], cells[:, 1]]
        pair = pair_bound_plain(x, dist[in_r], a, b) / n
        single = far + b
        upper = np.minimum(upper, np.minimum(single, pair) + BOUND_SLACK * (1.0 + far))
    return best, evaluated, farness


# The plain reference of src/darepro/sim/planners/distance_advantage.py
def distance_advantage_exhaustive(
    view: LocalView, robot: tuple[int, int], width: int
) -> NDArray[np.float64]:
    """Return the advantage (cells) of every candidate of ``view``, each searched (for tests)."""
    passable = passable_window(view)
    cw = view.to_window(view.candidates, width)
    out = np.full(len(cw), np.nan)
    for i, (r, c) in enumerate(cw):
        _, total, count = distance_field(passable, (int(r), int(c)))
        out[i] = total / count - view.candidate_d[i]
    return out


def _grown(window: Window, c_p: float, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """``window`` grown by ``ceil(c_p)`` cells each way, clipped to ``shape``."""
    m = int(math.ceil(c_p))
    return (
        max(0, window.r0 - m),
        min(shape[0], window.r1 + m),
        max(0, window.c0 - m),
        min(shape[1], window.c1 + m),
    )


def pair_bound_plain(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    bins: int = 128,
) -> NDArray[np.float64]:
    """Upper bounds of ``sum_s min(a_j + x_s, b_j + y_s)`` for every ``j``, by NumPy.

    Cells whose ``z = x - y`` falls in a bin entirely at or below ``b_j - a_j`` take the
    ``a_j + x_s`` branch, all others the ``b_j + y_s`` branch (the same bins, sums and
    order of additions as the compiled branch and bound's).
    """
    n = x.shape[0]
    z = x - y
    lo, hi = float(z.min()), float(z.max())
    width = (hi - lo) / bins if hi > lo else 1.0
    q = np.minimum(((x - y - lo) / width).astype(np.int64), bins - 1) + 1
    cnt = np.cumsum(np.bincount(q, minlength=bins + 1))
    sx = np.cumsum(np.bincount(q, weights=x, minlength=bins + 1))
    sy = np.cumsum(np.bincount(q, weights=y, minlength=bins + 1))
    m = np.clip(np.floor((b - a - lo) / width).astype(np.int64), 0, bins)
    return np.asarray(a * cnt[m] + sx[m] + b * (n - cnt[m]) + (sy[bins] - sy[m]))


def preference(
    goals: NDArray[np.int64], scores: NDArray[np.float64], nearest: int | None
) -> NDArray[np.int64]:
    """IG's candidate indices, best first: highest score, then the nearest frontier, then order.

    The plain reference of ``information_gain._preferred`` (its first index), by a sort.
    """
    is_nearest = (goals == nearest) if nearest is not None else np.zeros(len(goals), bool)
    return np.lexsort((np.arange(len(goals)), ~is_nearest, -scores))


def check_consistent(m: RobotMap) -> None:
    """Raise ``AssertionError`` if a derived layer of a robot map drifted from its grid.

    The layers computed from scratch over the whole grid: the free layer, the frontiers
    (and the raw ones before thinning), their count, the wall penalty.
    """
    assert np.array_equal(m.free, m.grid == FREE), "free layer out of step with the grid"
    expected = frontier_mask(m.grid, m.unobservable, m.frontier_rule)
    assert np.array_equal(m.frontier, expected), "frontier layer out of step with the grid"
    if m.raw_frontier is not None:
        raw = raw_frontier_mask(m.grid, m.unobservable)
        assert np.array_equal(m.raw_frontier, raw), "raw frontier layer out of step"
    assert int(m.frontier.sum()) == m.n_frontier, "frontier count out of step"
    full = wall_penalty(clearance(m.grid, m.clearance_cap), m.clearance_cap)
    assert np.array_equal(full, m.penalty), "wall penalty out of step with the grid"
