"""The public code's rules: compiled kernels against plain reference implementations.

Each reference below is written from the rule as its module states it (in NumPy, on whole
grids, the slow way) and the kernel must agree with it exactly, bit for bit, on many random
cases; ``tests/test_conformance.py`` then checks the whole against the public code's traces.
"""

from __future__ import annotations

import collections
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage
from shapely.geometry import LineString, Point, box

from darepro.config import load_episode_config
from darepro.grid import FREE, OCCUPIED, UNKNOWN, GridFrame
from darepro.sim.breadth_first import BreadthFirst
from darepro.sim.frontiers import decimate, without_cell
from darepro.sim.motion import RINGS, nearest_free_in_sight, waypoints
from darepro.sim.ray_mapping import RayMapper, count_changes, integrate, ray_patch
from darepro.sim.rays import RaySensor, first_hit, ray_directions, seeded_directions
from darepro.sim.setup import Setup
from darepro.world.lines import label_free_space, line_raster, public_frame, to_cell_units

ROOT = Path(__file__).resolve().parents[1]
PUBLIC = ROOT / "protocols" / "public_code.yaml"


@pytest.fixture(scope="module")
def maze():
    return Setup(load_episode_config(PUBLIC)).world(ROOT / "maps" / "maze.csv")


def _sensor(w, n=360, theta0=None):
    dirs = ray_directions(n) if theta0 is None else seeded_directions(n, theta0)
    return RaySensor(w.cell_walls(18.0), dirs, 18.0, -math.pi if theta0 is None else theta0)


def _random_points(w, rng, k):
    cells = np.argwhere(w.interior)
    pick = cells[rng.integers(len(cells), size=k)]
    xy = pick[:, ::-1].astype(float)
    xy[k // 3 :] += rng.uniform(-0.5, 0.5, size=(k - k // 3, 2))  # a third at cell centres
    return xy


# --------------------------------------------------------------------------------------
# the frame and the lines of cells


def test_public_frame_is_unsnapped_and_rounds_the_extent_up():
    f = public_frame(np.array([[0.3, -2.0, 7.4, 1.05]]), 10.0, 0.25)
    assert f.origin_xy == pytest.approx((-9.7, -12.0), abs=1e-12)
    # 7.1 + 20 = 27.1 m -> 109 cells (27.25 m); 3.05 + 20 = 23.05 m -> 93 cells (23.25 m)
    assert f.shape == (93, 109) and f.cell_size == 0.25
    p = np.array([[1.3, -0.7], [27.0, 2.2]])
    assert np.allclose(f.from_cell_units(f.cell_units(p)), p, rtol=0, atol=1e-12)
    assert f.cell_units(f.center_of((5, 7))).tolist() == [7.0, 5.0]


def test_line_raster_marks_what_a_segment_crosses_and_nothing_far_from_it():
    """Every cell whose square the segment crosses by more than 1e-6 cell is marked; every
    marked cell's square lies within 1e-6 cell of the segment."""
    rng = np.random.default_rng(3)
    shape = (40, 40)
    for _ in range(300):
        a, b = rng.uniform(2, 38, size=2), rng.uniform(2, 38, size=2)
        if rng.random() < 0.3:  # on a grid line, through grid corners, axis-parallel
            a, b = np.round(a * 2) / 2, np.round(b * 2) / 2
        out = line_raster(np.array([[a, b]]) - 0.5, shape)  # cell (r, c) spans [c, c+1]
        seg = LineString([a, b])
        for r, c in np.argwhere(out):
            assert seg.distance(box(c, r, c + 1, r + 1)) < 1e-6
        for r in range(shape[0]):
            for c in range(shape[1]):
                inner = box(c + 1e-6, r + 1e-6, c + 1 - 1e-6, r + 1 - 1e-6)
                if seg.length > 0 and seg.intersection(inner).length > 1e-6:
                    assert out[r, c], (a, b, r, c)


def test_free_space_labels_break_a_tie_of_sizes_in_column_major_order():
    occ = np.ones((7, 7), bool)
    occ[0, :] = occ[:, 0] = occ[-1, :] = occ[:, -1] = False  # the outside ring
    occ[2, 4] = occ[4, 2] = False  # two one-cell pockets of equal size
    inner, sealed = label_free_space(occ)
    # column-major, (4, 2) (column 2) comes before (2, 4) (column 4); row-major would not
    assert inner[4, 2] and not inner[2, 4] and sealed[2, 4] and sealed.sum() == 1
    assert not inner[0, 0] and not sealed[0, 0]  # the outside is neither


# --------------------------------------------------------------------------------------
# thin rays


@pytest.mark.parametrize("fixed", [True, False])
def test_culled_rays_range_as_testing_every_segment(maze, fixed):
    s = _sensor(maze) if fixed else _sensor(maze, 720, 0.8123)
    every = np.arange(len(s.walls.segments), dtype=np.int64)
    rng = np.random.default_rng(1)
    for x, y in _random_points(maze, rng, 60):
        got = s.scan(float(x), float(y)).ranges
        want = [first_hit(18.0, x, y, d[0], d[1], s.walls.segments, every) for d in s.directions]
        assert np.array_equal(got, want)


def test_ray_directions_are_numpys():
    a = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    assert np.array_equal(ray_directions(360), np.c_[np.cos(a), np.sin(a)])


# --------------------------------------------------------------------------------------
# ray-traversal mapping against the rule on the whole grid, with the public code's bits


_U, _F, _O = 1, 2, 4


def _resolve(g):
    g[(g & _O) != 0] = _O
    free = ((g & _F) != 0) & ~ndimage.binary_dilation(g == _U)
    g[free] = _F
    g[(g & _U) != 0] = _U


def _integrate_plain(grid, patch):
    bits = np.choose(grid, [_U, _F, _O]).astype(np.uint8)
    seen = bits.copy()
    h, w = grid.shape
    ph, pw = patch.seen_free.shape
    for i in range(ph):
        for j in range(pw):
            r, c = patch.row0 + i, patch.col0 + j
            if 0 <= r < h and 0 <= c < w:
                seen[r, c] |= _F * patch.seen_free[i, j] | _O * patch.seen_occupied[i, j]
    _resolve(seen)
    det = seen != _U
    out = bits.copy()
    out[det] |= seen[det]
    _resolve(out)
    return np.select([out == _U, out == _F], [UNKNOWN, FREE], OCCUPIED).astype(np.uint8)


def test_integration_is_the_two_pass_rule_on_the_whole_grid(maze):
    s = _sensor(maze)
    rng = np.random.default_rng(7)
    truth = np.where(maze.occupied, OCCUPIED, FREE).astype(np.uint8)
    for k, (x, y) in enumerate(_random_points(maze, rng, 40)):
        grid = np.where(rng.random(maze.frame.shape) < 0.3 * (k % 3), truth, UNKNOWN)
        grid = grid.astype(np.uint8)
        patch = ray_patch(s.scan(float(x), float(y)), s.max_range)
        want = _integrate_plain(grid, patch)
        before = grid.copy()
        n = count_changes(grid, patch)
        assert np.array_equal(grid, before)  # counting changes nothing
        upd = integrate(grid, patch)
        assert np.array_equal(grid, want)
        assert n == upd.n_changed == int(np.count_nonzero(want != before))


def test_the_mapper_scans_a_repeated_point_once_and_integrates_it_again(maze):
    s = _sensor(maze)
    x, y = 193.37, 198.0
    a = np.zeros(maze.frame.shape, np.uint8)
    b = a.copy()
    b[198, 180:200] = FREE  # a map that the scan finds partly known
    a[:] = b
    m = RayMapper(s, maze.frame, 4.5)
    changed = []
    for _ in range(2):
        _, upd = m.observe(a, x, y)
        changed.append(integrate(b, ray_patch(s.scan(x, y), s.max_range)).n_changed)
        assert np.array_equal(a, b) and upd.n_changed == changed[-1]
    assert changed[0] > 0


# --------------------------------------------------------------------------------------
# frontier decimation


def _decimate_plain(m):
    """The public code's eight slice assignments, on an ``[x, y]`` grid (the transpose)."""
    m = m.T.copy()
    even, odd = slice(0, None, 2), slice(1, None, 2)
    m[0:-1:2, odd] &= ~m[1::2, odd]
    m[2:-1:2, odd] &= ~m[1:-2:2, odd]
    m[1::2, even] &= ~m[0:-1:2, even]
    m[1:-2:2, even] &= ~m[2:-1:2, even]
    m[odd, 0:-1:2] &= ~m[odd, 1::2]
    m[odd, 2:-1:2] &= ~m[odd, 1:-2:2]
    m[even, 1::2] &= ~m[even, 0:-1:2]
    m[even, 1:-2:2] &= ~m[even, 2:-1:2]
    return m.T


@pytest.mark.parametrize("shape", [(7, 9), (8, 8), (9, 7), (10, 11), (2, 3), (1, 5)])
def test_decimation_is_the_public_codes_slicing(shape):
    rng = np.random.default_rng(sum(shape))
    for _ in range(200):
        m = rng.random(shape) < 0.5
        assert np.array_equal(decimate(m), _decimate_plain(m))
        r, c = int(rng.integers(shape[0])), int(rng.integers(shape[1]))
        without = m.copy()
        without[r, c] = False
        assert np.array_equal(without_cell(decimate(m), m, (r, c)), _decimate_plain(without))


# --------------------------------------------------------------------------------------
# breadth-first search


def _bfs_plain(passable, source):
    h, w = passable.shape
    d = np.full((h, w), -1)
    d[source] = 0
    q = collections.deque([source])
    while q:
        r, c = q.popleft()
        for dr, dc in ((0, -1), (0, 1), (-1, 0), (1, 0)):
            v = (r + dr, c + dc)
            if 0 <= v[0] < h and 0 <= v[1] < w and passable[v] and d[v] < 0:
                d[v] = d[r, c] + 1
                q.append(v)
    return d


def test_breadth_first_steps_order_paths_and_sums():
    rng = np.random.default_rng(5)
    for _ in range(20):
        passable = rng.random((30, 40)) < 0.7
        src = tuple(int(v) for v in np.argwhere(passable)[0])
        targets = passable & (rng.random(passable.shape) < 0.1)
        bf = BreadthFirst(passable.shape)
        bf.set_passable(passable)
        res = bf.search(src, targets)
        d = _bfs_plain(passable, src)
        flat = np.flatnonzero(targets & (d >= 0))
        assert np.array_equal(res.steps(np.flatnonzero(targets)), d.ravel()[targets.ravel()])
        r, c = flat // 40, flat % 40
        order = np.lexsort((r, c, d.ravel()[flat]))  # by steps, then (col, row)
        assert np.array_equal(res.targets_found, flat[order])
        for t in res.targets_found[:5]:
            path = res.path_to(int(t))
            assert tuple(path[0]) == src and path[-1].tolist() == [t // 40, t % 40]
            for k in range(len(path) - 1, 0, -1):  # each step back: the largest (col, row)
                here = tuple(path[k])
                back = [
                    (here[0] + dr, here[1] + dc)
                    for dr, dc in ((0, -1), (0, 1), (-1, 0), (1, 0))
                    if 0 <= here[0] + dr < 30
                    and 0 <= here[1] + dc < 40
                    and d[here[0] + dr, here[1] + dc] == d[here] - 1
                ]
                assert tuple(path[k - 1]) == max(back, key=lambda v: (v[1], v[0]))
        reach = passable & (d >= 0)
        bf.set_targets(reach)
        one = bf.advantage_sums(np.array([src]), np.zeros(1))  # a single source: no bound
        assert one.tolist() == [int((d[reach] + 1).sum())]


# --------------------------------------------------------------------------------------
# line-of-sight motion


def test_waypoints_are_numpys_linspace_leg_by_leg():
    rng = np.random.default_rng(2)
    for _ in range(200):
        corners = [tuple(rng.uniform(0, 50, 2))] + [
            (float(c), float(r)) for r, c in rng.integers(0, 50, size=(2, 2))
        ]
        corners += [(corners[-1][0] + 1.0, corners[-1][1])]  # one unit step
        got = waypoints(corners, 1.5)
        want = []
        for a, b in itertools.pairwise(corners):
            n = max(1, int(np.ceil(np.linalg.norm(np.r_[b] - np.r_[a]) / 1.5))) + 1
            want += [tuple(p) for p in np.linspace(a, b, n)]
        assert got == want


def test_the_source_is_the_nearest_free_cell_in_sight_ring_by_ring():
    assert [len(r) for r in RINGS][:3] == [1, 4, 8] and len(RINGS) == 11
    from darepro.world.lines import cell_walls

    grid = np.full((20, 20), OCCUPIED, np.uint8)
    f = GridFrame((0.0, 0.0), 1.0, (20, 20))
    w = cell_walls(np.array([[19.0, 0.0, 19.0, 1.0]]), f, 18.0)  # one wall, out of the way
    # two free cells at the same distance in ring 1: the first in (dx, dy) order wins
    grid[10, 9] = grid[10, 11] = FREE
    assert nearest_free_in_sight(grid, w, (10.0, 10.0)) == (10, 9)
    grid[10, 10] = FREE  # ring 0 wins over any ring 1
    assert nearest_free_in_sight(grid, w, (10.0, 10.0)) == (10, 10)
    grid[:] = OCCUPIED
    grid[12, 13] = grid[13, 12] = FREE  # ring 5: nearest centre, not first in order
    assert nearest_free_in_sight(grid, w, (10.4, 10.0)) == (12, 13)
    grid[:] = OCCUPIED
    assert nearest_free_in_sight(grid, w, (10.0, 10.0)) is None


def test_cell_walls_bucket_lists_hold_every_segment_a_short_ray_can_meet(maze):
    s = _sensor(maze)
    segs = s.walls.segments
    rng = np.random.default_rng(9)
    from darepro.sim.rays import candidates

    for x, y in _random_points(maze, rng, 50):
        cand = set(candidates(s.walls, float(x), float(y), 18.0).tolist())
        near = [k for k in range(len(segs)) if LineString(segs[k]).distance(Point(x, y)) < 18.5]
        assert set(near) <= cand and len(cand) < len(segs)


def test_to_cell_units_is_the_public_codes_arithmetic():
    f = GridFrame((-10.0, -10.0), 0.25, (80, 80))
    seg = np.array([[5.256, 20.094, 2.628, 21.022]])
    w = seg.reshape(-1, 2, 2).copy()
    w -= (-10.0, -10.0)
    w /= 0.25
    w -= 0.5
    assert np.array_equal(to_cell_units(seg, f), w)


def _peak_plain(passable, source, targets):
    """The public code's queue occupancy, counted on its own terms (FIFO, its order)."""
    h, w = passable.shape
    seen = np.zeros_like(passable)
    seen[source] = True
    q = collections.deque([source])
    left, peak = int(targets.sum()), 1
    while q:
        u = q.popleft()
        if targets[u]:
            left -= 1
            if left == 0:
                break
        for dr, dc in ((0, -1), (0, 1), (-1, 0), (1, 0)):  # x - 1, x + 1, y - 1, y + 1
            v = (u[0] + dr, u[1] + dc)
            if 0 <= v[0] < h and 0 <= v[1] < w and passable[v] and not seen[v]:
                seen[v] = True
                q.append(v)
                peak = max(peak, len(q))
    return peak


def test_the_queue_holds_what_the_public_codes_would():
    """The largest number of cells queued at once, as the public code's ring counts them.

    Its ring holds twice the grid's longer side and raises when it is full: an open
    square of odd side, searched from its centre, fills it (an open floor plan whose free
    space reaches the grid's margin could); the margin of free cells around a closed
    building keeps every search of its inside well below.
    """
    from darepro.sim.breadth_first import queue_limit

    rng = np.random.default_rng(11)
    for shape, open_ in (((60, 60), 1.0), ((40, 70), 0.8), ((7, 90), 1.0)):
        passable = rng.random(shape) < open_
        src = (shape[0] // 2, shape[1] // 2)
        passable[src] = True
        targets = passable & (rng.random(shape) < 0.02)
        bf = BreadthFirst(shape)
        bf.set_passable(passable)
        res = bf.search(src, targets)
        assert res.peak_queue == _peak_plain(passable, src, targets)
        bf.set_targets(targets)
        bf.advantage_sums(np.array([src]), np.zeros(1))
        assert bf.last_peak == res.peak_queue
    assert res.peak_queue < queue_limit((7, 90))
    for side, full in ((60, False), (61, True)):
        bf = BreadthFirst((side, side))
        bf.set_passable(np.ones((side, side), bool))
        far = np.zeros((side, side), bool)
        far[0, 0] = True
        peak = bf.search((side // 2, side // 2), far).peak_queue
        assert (peak >= queue_limit((side, side))) == full, (side, peak)


def test_pruned_advantage_sums_pick_the_exhaustive_best():
    """Candidates proven unable to win are skipped; the first best is the same."""
    rng = np.random.default_rng(13)
    skipped = 0
    for _ in range(40):
        passable = rng.random((40, 50)) < 0.8
        src = tuple(int(v) for v in np.argwhere(passable)[len(np.argwhere(passable)) // 2])
        d = _bfs_plain(passable, src)
        reach = (d >= 0) & passable
        cand = np.argwhere(reach & (rng.random(reach.shape) < 0.05))
        if len(cand) < 3:
            continue
        dr = d[cand[:, 0], cand[:, 1]].astype(float) + 1.0
        order = np.lexsort((cand[:, 0], cand[:, 1], dr))  # the public code's order
        cand, dr = cand[order], dr[order]
        bf = BreadthFirst(passable.shape)
        bf.set_passable(passable)
        n = bf.set_targets(reach)
        every = np.array([int((_bfs_plain(passable, (r, c))[reach] + 1).sum()) for r, c in cand])
        some = bf.advantage_sums(cand, dr)
        kept = some >= 0
        assert np.array_equal(some[kept], every[kept])
        full = every / n - dr
        part = np.where(kept, some / n - dr, -np.inf)
        assert int(np.argmax(part)) == int(np.argmax(full))
        skipped += int((~kept).sum())
    assert skipped > 0  # the bounds do leave candidates out
