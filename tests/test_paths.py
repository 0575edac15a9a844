import math

import numpy as np
import pytest

from darepro.grid import FREE, OCCUPIED, UNKNOWN
from darepro.sim.paths import PathSearch, clearance, update_penalty, wall_penalty
from oracles import path_lengths_reference


def _random_grid(rng, shape=(40, 50), p_free=0.75):
    g = np.where(rng.random(shape) < p_free, FREE, OCCUPIED).astype(np.uint8)
    g[rng.random(shape) < 0.05] = UNKNOWN
    return g


@pytest.mark.parametrize("seed", range(10))
def test_lengths_match_scikit_image_mcp(seed):
    rng = np.random.default_rng(seed)
    g = _random_grid(rng)
    free = np.argwhere(g == FREE)
    src = tuple(free[rng.integers(len(free))])
    pen = wall_penalty(clearance(g, 8), 8)
    res = PathSearch(g.shape).search(src, g == FREE, pen)
    ref = path_lengths_reference(g == FREE, src).ravel()
    assert np.isfinite(ref).sum() == len(res.settled)
    np.testing.assert_allclose(res.length(res.settled), ref[res.settled], rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_paths_are_shortest_connected_and_free(seed):
    rng = np.random.default_rng(100 + seed)
    g = _random_grid(rng)
    free = np.argwhere(g == FREE)
    src = tuple(free[0])
    pen = wall_penalty(clearance(g, 8), 8)
    ps = PathSearch(g.shape)
    res = ps.search(src, g == FREE, pen)
    for idx in res.settled[:: max(1, len(res.settled) // 20)]:
        path = res.path_to(int(idx))
        assert tuple(path[0]) == src
        steps = np.abs(np.diff(path, axis=0))
        assert np.all(steps.max(axis=1) == 1)
        assert np.all(g[path[:, 0], path[:, 1]] == FREE)
        length = np.sum(np.where(steps.sum(axis=1) == 2, math.sqrt(2), 1.0))
        assert length == pytest.approx(float(res.length(idx)), abs=1e-9)


def test_wide_corridor_path_runs_down_the_middle():
    # 13 free rows between walls; start and goal near opposite walls, 80 columns apart.
    g = np.full((15, 100), FREE, np.uint8)
    g[0, :] = g[-1, :] = OCCUPIED
    pen = wall_penalty(clearance(g, 8), 8)
    res = PathSearch(g.shape).search((1, 5), g == FREE, pen)
    goal = 13 * 100 + 85
    path = res.path_to(goal)
    assert res.length(goal) == pytest.approx(80 - 12 + 12 * math.sqrt(2))  # still shortest
    middle = path[(path[:, 1] >= 20) & (path[:, 1] <= 70)]
    assert np.all(middle[:, 0] == 7)  # the centre row, 6 cells from either wall


def test_ties_are_broken_the_same_way_every_time():
    rng = np.random.default_rng(7)
    g = _random_grid(rng, p_free=0.9)
    pen = wall_penalty(clearance(g, 8), 8)
    src = tuple(np.argwhere(g == FREE)[0])
    a = PathSearch(g.shape).search(src, g == FREE, pen)
    ps = PathSearch(g.shape)
    ps.search(tuple(np.argwhere(g == FREE)[-1]), g == FREE, pen)  # reuse of work arrays
    b = ps.search(src, g == FREE, pen)
    assert np.array_equal(a.settled, b.settled)
    assert np.array_equal(a.pred[a.settled], b.pred[b.settled])


def test_stop_after_first_target_and_max_length():
    g = np.full((5, 30), FREE, np.uint8)
    targets = np.zeros_like(g, bool)
    targets[2, 10] = targets[2, 20] = True
    pen = wall_penalty(clearance(g, 8), 8)
    ps = PathSearch(g.shape)
    res = ps.search((2, 0), g == FREE, pen, targets, stop_after=1)
    assert res.targets_found.tolist() == [2 * 30 + 10]
    res = ps.search((2, 0), g == FREE, pen, max_length=5.0)
    assert res.length(res.settled).max() <= 5.0


@pytest.mark.parametrize("seed", range(6))
def test_local_penalty_update_equals_full_recompute(seed):
    rng = np.random.default_rng(seed)
    g = _random_grid(rng, shape=(60, 70), p_free=0.6)
    pen = wall_penalty(clearance(g, 8), 8)
    for _ in range(5):
        r0, c0 = rng.integers(0, 55), rng.integers(0, 65)
        r1, c1 = r0 + rng.integers(1, 6), c0 + rng.integers(1, 6)
        g[r0:r1, c0:c1] = rng.choice([FREE, OCCUPIED], size=(r1 - r0, c1 - c0))
        update_penalty(pen, g, (r0, r1, c0, c1), 8)
        assert np.array_equal(pen, wall_penalty(clearance(g, 8), 8))


@pytest.mark.parametrize("cap", [0, 1, 2, 5, 8, 13])
@pytest.mark.parametrize("p_free", [0.5, 0.95, 1.0])
def test_compiled_penalty_update_equals_scipy_recompute_at_every_cap(cap, p_free):
    # The compiled two-pass update against SciPy's Euclidean distance transform over the
    # whole grid, with changes at the grid's edges and corners and an obstacle-free grid.
    rng = np.random.default_rng(cap * 100 + int(100 * p_free))
    g = _random_grid(rng, shape=(40, 47), p_free=p_free)
    if p_free == 1.0:
        g[:] = FREE
    pen = wall_penalty(clearance(g, cap), cap)
    boxes = [(0, 3, 0, 4), (37, 40, 43, 47), (0, 40, 20, 21), (15, 19, 0, 47)]
    boxes += [(int(r), int(r) + 4, int(c), int(c) + 3) for r, c in rng.integers(0, 36, (6, 2))]
    for r0, r1, c0, c1 in boxes:
        choice = [FREE] if p_free == 1.0 else [FREE, FREE, OCCUPIED, UNKNOWN]
        g[r0:r1, c0:c1] = rng.choice(choice, size=(r1 - r0, c1 - c0))
        update_penalty(pen, g, (r0, r1, c0, c1), cap)
        assert np.array_equal(pen, wall_penalty(clearance(g, cap), cap))


@pytest.mark.parametrize("seed", range(8))
def test_search_settles_exactly_as_the_plain_reference(seed):
    # The compiled search (distance buckets and a heap) against heapq: the same
    # settle order, predecessors, step counts and penalties, with every stopping rule.
    from oracles import dijkstra_reference

    rng = np.random.default_rng(300 + seed)
    g = _random_grid(rng, shape=(35, 45), p_free=0.8)
    pen = wall_penalty(clearance(g, 8), 8)
    free = np.argwhere(g == FREE)
    src = tuple(int(v) for v in free[rng.integers(len(free))])
    stop = (g == FREE) & (rng.random(g.shape) < 0.03)
    conn = 4 if seed % 2 else 8
    kwargs = [
        {},
        {"stop": stop, "stop_after": 3},
        {"max_length": 12.5},
        {"region": (src[0] - 9, src[0] + 11, src[1] - 12, src[1] + 8)},
    ][seed % 4]
    ps = PathSearch(g.shape)
    ps.search(tuple(int(v) for v in free[0]), g == FREE, pen)  # stale work arrays
    res = ps.search(
        src,
        g == FREE,
        pen,
        targets=kwargs.get("stop"),
        stop_after=kwargs.get("stop_after", 0),
        max_length=kwargs.get("max_length", math.inf),
        region=kwargs.get("region"),
        connectivity=conn,
    )
    order, labels = dijkstra_reference(g == FREE, pen, src, connectivity=conn, **kwargs)
    assert len(order) > 20
    assert res.settled.tolist() == order
    s = res.settled
    got = np.stack([res.n_orth[s], res.n_diag[s], res.penalty[s], res.pred[s]], axis=1)
    assert got.tolist() == [list(labels[u]) for u in order]


@pytest.mark.parametrize("conn", [8, 4])
def test_search_whose_queue_fills_up_grows_it_and_settles_the_same(conn):
    # An open grid (many equal lengths, ties down to the index) and a queue far too small
    # to start with: the search starts again with larger arrays and matches the reference.
    from oracles import dijkstra_reference

    rng = np.random.default_rng(41)
    g = _random_grid(rng, shape=(30, 40), p_free=1.0)
    g[10:20, 15] = OCCUPIED
    pen = wall_penalty(clearance(g, 8), 8)
    ps = PathSearch(g.shape)
    ps._grow_queue(2)
    res = ps.search((12, 3), g == FREE, pen, connectivity=conn)
    assert len(ps._heap_v) > 2
    order, labels = dijkstra_reference(g == FREE, pen, (12, 3), connectivity=conn)
    assert len(order) == int((g == FREE).sum())
    assert res.settled.tolist() == order
    s = res.settled
    got = np.stack([res.n_orth[s], res.n_diag[s], res.penalty[s], res.pred[s]], axis=1)
    assert got.tolist() == [list(labels[u]) for u in order]


def test_bucket_ring_holds_every_pending_distance():
    # Pending distances span at most one step (sqrt 2 cells) beyond the current bucket, so
    # the ring must hold more buckets than that span covers, and be a power of two (masking).
    from darepro.sim import paths

    ring = paths._RING
    assert ring & (ring - 1) == 0
    assert ring > math.sqrt(2.0) * paths.BUCKETS_PER_CELL + 2


def test_search_clears_its_int32_states_when_the_stamps_run_out(monkeypatch):
    # The per-cell states are int32 stamps; when they would overflow the search clears them
    # and starts counting again, and every search still settles as the reference. A result
    # of a search before the wrap stays stale: its validity follows the searches run.
    from darepro.sim import paths
    from oracles import dijkstra_reference

    monkeypatch.setattr(paths, "_STAMP_LIMIT", 3)
    rng = np.random.default_rng(7)
    g = _random_grid(rng, shape=(30, 40), p_free=0.85)
    pen = wall_penalty(clearance(g, 8), 8)
    free = np.argwhere(g == FREE)
    ps = PathSearch(g.shape)
    first = ps.search(tuple(int(v) for v in free[0]), g == FREE, pen)
    for _ in range(7):
        src = tuple(int(v) for v in free[rng.integers(len(free))])
        res = ps.search(src, g == FREE, pen)
        assert ps._stamp - ps._stamp_base < 3
        order, labels = dijkstra_reference(g == FREE, pen, src)
        assert res.settled.tolist() == order
        s = res.settled
        got = np.stack([res.n_orth[s], res.n_diag[s], res.penalty[s], res.pred[s]], axis=1)
        assert got.tolist() == [list(labels[u]) for u in order]
    assert ps._stamp_base > 0
    assert not first.valid
