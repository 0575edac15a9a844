"""Information gain: nearest frontier at lambda = 0, gain kernels against plain references."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from catalogue import CATALOGUE, world_of
from darepro.config import EpisodeConfig, PlannerConfig, PredictionConfig, SensorConfig
from darepro.grid import UNKNOWN
from darepro.sim.episode import Episode, run_episode
from darepro.sim.gain import (
    FootprintCache,
    bits_of_patch,
    naive_footprint,
    occluders_of,
    pack_rows,
    ray_table,
    region_layers,
    tree_gains,
    tree_in_region,
    tree_of_paths,
    true_footprint,
)
from darepro.sim.gain.footprints import _change_sums
from darepro.sim.paths import PathSearch, clearance, wall_penalty
from darepro.sim.planners.information_gain import (
    InformationGainParams,
    _preferred,
    gains_along_paths,
)
from darepro.sim.planners.local import _window_candidates, local_view, prediction_patch
from darepro.world import load_world
from darepro.world.starts import start_cells
from oracles import naive_footprint_reference, pack_rows_plain, path_gain_reference, preference


def _ig(lam, gain="naive", **kw):
    return PlannerConfig("ig", InformationGainParams(lambda_m=lam, gain=gain, **kw))


@pytest.mark.parametrize("gain", ["naive", "true"])
@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_lambda_zero_is_nearest_frontier_on_the_catalogue(name, gain):
    w, start = world_of(name)
    nf = run_episode(w, start, EpisodeConfig())
    ig = run_episode(w, start, EpisodeConfig(planner=_ig(0.0, gain)))
    assert np.array_equal(nf.trajectory, ig.trajectory)
    assert nf.d_T_m == ig.d_T_m


@pytest.mark.parametrize("gain", ["naive", "true"])
def test_lambda_zero_is_nearest_frontier_on_the_office(gain):
    cfg = EpisodeConfig(max_steps=1500)
    w = load_world("maps/office.csv")
    start = tuple(int(v) for v in start_cells(w, "maps/office.csv")[4])
    nf = run_episode(w, start, cfg)
    ig = run_episode(w, start, EpisodeConfig(max_steps=1500, planner=_ig(0.0, gain)))
    assert np.array_equal(nf.trajectory, ig.trajectory)


def test_sign_of_lambda_chooses_high_or_low_gain():
    """Two frontiers equally near: an open hall one way, a closet the other."""
    w, start = world_of("l_room_with_door")
    hi = run_episode(w, start, EpisodeConfig(planner=_ig(8.0), max_steps=400))
    lo = run_episode(w, start, EpisodeConfig(planner=_ig(-8.0), max_steps=400))
    nf = run_episode(w, start, EpisodeConfig(max_steps=400))
    assert not np.array_equal(hi.trajectory, lo.trajectory)
    assert hi.termination == lo.termination == nf.termination == "no_reachable_frontier"


@pytest.mark.parametrize("seed", range(5))
def test_ray_trie_casts_exactly_the_plain_traversal(seed):
    rng = np.random.default_rng(seed)
    occ = rng.random((90, 90)) < rng.uniform(0.02, 0.2)
    theta0 = rng.uniform(0, 2 * math.pi)
    for _ in range(20):
        cell = tuple(int(v) for v in rng.integers(0, 90, 2))
        ref = naive_footprint_reference(occ, cell, 19, 360, theta0, 18.0)
        fast = naive_footprint(occ, cell, 19, 360, theta0, 18.0)
        assert np.array_equal(fast, bits_of_patch(ref))
    t = ray_table(360, theta0, 18.0, 19)
    # every patch cell a ray crosses knows the ray and where along it
    for k in range(0, 360, 37):
        for m in range(int(t.length[k])):
            cell = (t.dr[k, m] + 19) * 39 + t.dc[k, m] + 19
            span = slice(t.cell_start[cell], t.cell_start[cell + 1])
            assert (k, m) in set(
                zip(t.cell_ray[span].tolist(), t.cell_index[span].tolist(), strict=True)
            )


@pytest.mark.parametrize(("n_rays", "rng_cells", "p"), [(360, 18.0, 19), (97, 7.5, 9), (8, 3.0, 4)])
def test_casting_along_the_ray_trie_equals_walking_every_ray(n_rays, rng_cells, p):
    from darepro.sim.gain.ray_table import cast_trie, union_rays, walk_all

    rng = np.random.default_rng(n_rays)
    t = ray_table(n_rays, float(rng.uniform(0, 2 * math.pi)), rng_cells, p)
    # every ray is in the trie, once per cell it crosses, under the node of that cell
    assert len(t.trie_rays) == int(t.length.sum())
    assert len(t.trie_dr) < int(t.length.sum()) or n_rays < 9
    h, w = 50, 60
    for density in (0.0, 0.05, 0.3):
        occ_full = rng.random((h, w)) < density
        for _ in range(40):
            r, c = int(rng.integers(-2, h + 2)), int(rng.integers(-2, w + 2))
            r, c = min(max(r, 0), h - 1), min(max(c, 0), w - 1)  # edges often
            # occluders given over a box around the patch, as the cache does
            or0, oc0 = max(0, r - p), max(0, c - p)
            occ = occ_full[or0 : min(h, r + p + 1), oc0 : min(w, c + p + 1)]
            want_stops = np.zeros(n_rays, np.uint8)
            want = np.zeros(2 * p + 1, np.uint64)
            walk_all(occ, or0, oc0, h, w, r, c, t.dr, t.dc, t.length, want_stops)
            union_rays(t.prefix, t.row_lo, t.row_hi, want_stops, want)
            stops = np.full(n_rays, 255, np.uint8)
            got = np.full(2 * p + 1, 7, np.uint64)
            cast_trie(occ, or0, oc0, h, w, r, c, p, t.trie, t.length, stops, got)
            assert np.array_equal(stops, want_stops)
            assert np.array_equal(got, want)


def test_naive_cache_equals_fresh_casts_while_occluders_change():
    """Cached viewpoints walk only the rays through changed cells; the result is the same."""
    w, _ = world_of("pillared_hall")
    cache = FootprintCache(w, w.frame, 0.4, SensorConfig(n_rays=360), capacity=8)
    rng = np.random.default_rng(2)
    occ = np.zeros(w.frame.shape, bool)
    cells = np.flatnonzero(w.interior.ravel())
    width = w.frame.shape[1]
    for _ in range(15):
        occ |= rng.random(occ.shape) < 0.01
        occ &= rng.random(occ.shape) > 0.05  # occluders also disappear
        nodes = rng.choice(cells, size=40, replace=False)
        got = cache.naive(nodes, occ)
        for k, v in enumerate(nodes.tolist()):
            assert np.array_equal(
                got[k], naive_footprint(occ, (v // width, v % width), cache.radius, 360, 0.4, 18.0)
            )


def test_naive_cache_equals_fresh_casts_under_sparse_changes_and_a_moving_region():
    """As in an episode: mostly the same viewpoints call after call, a few occluders change.

    Exercises both of the cache's shortcuts: a viewpoint whose patch saw no change since the
    previous call keeps its footprint unread, and a ray cut short by a new occluder clears
    only the cells no other ray still reaches.
    """
    w, _ = world_of("pillared_hall")
    cache = FootprintCache(w, w.frame, 0.4, SensorConfig(n_rays=360), capacity=8)
    p, (h, width) = cache.radius, w.frame.shape
    rng = np.random.default_rng(11)
    occ = np.zeros(w.frame.shape, bool)
    occ |= rng.random(occ.shape) < 0.02
    cells = np.flatnonzero(w.interior.ravel())
    pool = rng.choice(cells, size=120, replace=False)
    before = 0
    for step in range(25):
        flip = rng.choice(cells, size=3, replace=False)  # appear or disappear
        occ.ravel()[flip] ^= True
        nodes = pool[rng.random(len(pool)) < 0.8]
        rr, cc = nodes // width, nodes % width
        r0, r1 = max(0, rr.min() - p - step % 3), min(h, rr.max() + p + 1)
        c0, c1 = max(0, cc.min() - p), min(width, cc.max() + p + 1 + step % 2)
        got = cache.naive(nodes, occ[r0:r1, c0:c1].copy(), (int(r0), int(c0)))
        for k, v in enumerate(nodes.tolist()):
            assert np.array_equal(
                got[k], naive_footprint(occ, (v // width, v % width), p, 360, 0.4, 18.0)
            ), (step, v)
        if step == 0:
            before = cache.rays_walked
    # Far fewer rays walked than casting every footprint anew after the first call.
    assert cache.rays_walked - before < 0.2 * 24 * 0.8 * len(pool) * 360


def test_naive_cache_reads_only_the_region_around_its_nodes():
    """Occluders given over the nodes' region only (as the planner does): the same footprints."""
    w, _ = world_of("pillared_hall")
    cache = FootprintCache(w, w.frame, 0.4, SensorConfig(n_rays=360), capacity=8)
    p, (h, width) = cache.radius, w.frame.shape
    rng = np.random.default_rng(5)
    occ = np.zeros(w.frame.shape, bool)
    cells = np.flatnonzero(w.interior.ravel())
    for _ in range(15):
        occ |= rng.random(occ.shape) < 0.01
        occ &= rng.random(occ.shape) > 0.05
        nodes = rng.choice(cells[: len(cells) // 3], size=30, replace=False)
        rr, cc = nodes // width, nodes % width
        r0, r1 = max(0, rr.min() - p), min(h, rr.max() + p + 1)
        c0, c1 = max(0, cc.min() - p), min(width, cc.max() + p + 1)
        assert (r1 - r0) * (c1 - c0) < occ.size
        got = cache.naive(nodes, occ[r0:r1, c0:c1].copy(), (int(r0), int(c0)))
        for k, v in enumerate(nodes.tolist()):
            assert np.array_equal(
                got[k], naive_footprint(occ, (v // width, v % width), p, 360, 0.4, 18.0)
            )


def test_occluders_over_a_box_are_the_full_grid_s_cut():
    rng = np.random.default_rng(1)
    grid = rng.integers(0, 3, size=(50, 60)).astype(np.uint8)
    window = (10, 35, 20, 50)
    pred = rng.integers(0, 3, size=(25, 30)).astype(np.uint8)
    full = occluders_of(grid, pred, window)
    for box in [(0, 50, 0, 60), (5, 20, 0, 25), (30, 50, 45, 60), (0, 8, 0, 60)]:
        r0, r1, c0, c1 = box
        assert np.array_equal(occluders_of(grid, pred, window, box), full[r0:r1, c0:c1])


def test_region_layers_are_the_packed_unknown_cells_and_the_occluders():
    rng = np.random.default_rng(2)
    grid = rng.integers(0, 3, size=(50, 150)).astype(np.uint8)
    window = (10, 35, 20, 140)
    pred = rng.integers(0, 3, size=(25, 120)).astype(np.uint8)
    boxes = [(0, 50, 0, 150), (5, 20, 0, 25), (30, 50, 45, 150), (0, 8, 0, 150), (12, 13, 70, 71)]
    for box in boxes:
        r0, r1, c0, c1 = box
        for p_, win in ((pred, window), (None, None)):
            unknown, occ = region_layers(grid, p_, win, box)
            assert np.array_equal(unknown, pack_rows(grid[r0:r1, c0:c1] == UNKNOWN))
            assert np.array_equal(occ, occluders_of(grid, p_, win, box))


@pytest.mark.parametrize("stride", [1, 2, 5])
def test_tree_in_region_is_the_tree_of_paths_with_depths_and_its_region(stride):
    rng = np.random.default_rng(10 + stride)
    h, wd, p = 40, 90, 6
    free = rng.random((h, wd)) < 0.85
    src = tuple(np.argwhere(free)[len(np.argwhere(free)) // 2])
    res = PathSearch((h, wd)).search(
        src, free, wall_penalty(clearance(free.astype(np.uint8), 8), 8)
    )
    goals = rng.choice(res.settled[1:], size=25, replace=False)
    nodes, parent, is_goal, goal_node = tree_of_paths(res.pred, res.source, goals)
    index = np.full(h * wd, -1, dtype=np.int64)
    t = tree_in_region(
        res.pred, res.n_orth, res.n_diag, res.source, goals, stride, p, (h, wd), index
    )
    g_nodes, g_parent, g_is_goal, g_goal_node = t.nodes, t.parent, t.is_goal, t.goal_node
    depth, rows, cols, use, box = t.depth, t.rows, t.cols, t.use, t.box
    for a, b in (
        (g_nodes, nodes),
        (g_parent, parent),
        (g_is_goal, is_goal),
        (g_goal_node, goal_node),
    ):
        assert np.array_equal(a, b)
    assert (index == -1).all()  # the work array is handed back clean
    want_depth = res.n_orth[nodes].astype(np.int64) + res.n_diag[nodes]
    assert np.array_equal(depth, want_depth)
    assert np.array_equal(use, is_goal | ((want_depth > 0) & (want_depth % stride == 0)))
    rr, cc = nodes // wd, nodes % wd
    r0, r1 = max(0, int(rr.min()) - p), min(h, int(rr.max()) + p + 1)
    c0, c1 = max(0, int(cc.min()) - p), min(wd, int(cc.max()) + p + 1)
    assert box == (r0, r1, c0, c1)
    assert np.array_equal(rows, rr - r0) and np.array_equal(cols, cc - c0)


def test_change_sums_are_the_prefix_sums_of_the_changed_occluders():
    rng = np.random.default_rng(4)
    last = rng.random((30, 90)) < 0.3
    for r0, r1, c0, c1 in ((0, 30, 0, 90), (5, 17, 60, 90), (29, 30, 0, 1), (3, 25, 10, 75)):
        occ = last[r0:r1, c0:c1].copy()
        occ[rng.random(occ.shape) < 0.1] ^= True
        want = np.zeros((r1 - r0 + 1, c1 - c0 + 1), np.int32)
        want[1:, 1:] = np.cumsum(np.cumsum(occ != last[r0:r1, c0:c1], axis=0), axis=1)
        sums = np.full_like(want, -7)
        _change_sums(last, occ, r0, c0, sums)
        assert np.array_equal(sums, want)
        assert np.array_equal(last[r0:r1, c0:c1], occ)  # updated to the new occluders


def test_true_footprints_in_batch_equal_the_episode_scan_and_mapping():
    w = load_world("maps/office.csv")
    sensor = SensorConfig(n_rays=720)
    cache = FootprintCache(w, w.frame, 1.1, sensor, capacity=16)
    cells = np.flatnonzero(w.interior.ravel())[::997]
    got = cache.true(cells)
    width = w.frame.shape[1]
    for k, v in enumerate(cells.tolist()):
        assert np.array_equal(got[k], true_footprint(w, (v // width, v % width), 1.1, sensor))


@pytest.mark.parametrize("stride", [1, 3])
def test_tree_gains_equal_the_plain_union_per_path(stride):
    rng = np.random.default_rng(stride)
    h, wd, p = 60, 70, 5
    free = rng.random((h, wd)) < 0.85
    unknown = rng.random((h, wd)) < 0.4
    src = tuple(np.argwhere(free)[0])
    res = PathSearch((h, wd)).search(
        src, free, wall_penalty(clearance(free.astype(np.uint8), 8), 8)
    )
    goals = rng.choice(res.settled[1:], size=30, replace=False)
    nodes, parent, is_goal, goal_node = tree_of_paths(res.pred, res.source, goals)
    depth = res.n_orth[nodes].astype(np.int64) + res.n_diag[nodes]
    use = is_goal | ((depth > 0) & (depth % stride == 0))
    fp_of = {}
    fps = np.zeros((len(nodes), 2 * p + 1), np.uint64)
    for k, v in enumerate(nodes.tolist()):
        cell = (v // wd, v % wd)
        fp_of[cell] = rng.random((2 * p + 1, 2 * p + 1)) < 0.3
        if use[k]:
            fps[k] = bits_of_patch(fp_of[cell])
    gains = tree_gains(
        parent, depth, is_goal, use, nodes // wd, nodes % wd, fps, pack_rows(unknown), stride
    )
    for g, k in zip(goals.tolist(), goal_node.tolist(), strict=True):
        path = [tuple(map(int, c)) for c in res.path_to(g)]
        assert gains[k] == path_gain_reference(path, fp_of, unknown, p, stride)


@pytest.mark.parametrize("cols", [0, 1, 37, 63, 64, 65, 128, 130, 200])
def test_compiled_row_packing_equals_numpy_packbits(cols):
    rng = np.random.default_rng(cols)
    for density in (0.0, 0.3, 1.0):
        mask = rng.random((7, cols)) < density
        got = pack_rows(mask)
        assert got.dtype == np.uint64
        assert np.array_equal(got, pack_rows_plain(mask))
    # a non-contiguous view packs like its copy
    wide = rng.random((9, 2 * cols + 1)) < 0.5
    assert np.array_equal(pack_rows(wide[::2, ::2]), pack_rows_plain(wide[::2, ::2].copy()))


def test_children_lists_are_numpy_s_stable_sort_of_the_parents():
    from darepro.sim.gain.tree import _children

    rng = np.random.default_rng(5)
    for m in (1, 2, 3, 50, 400):
        parent = np.concatenate([[-1], [rng.integers(0, i) for i in range(1, m)]]).astype(np.int64)
        start = np.empty(m + 1, np.int64)
        order = np.empty(m - 1, np.int64)
        _children(parent, start, order)
        counts = np.bincount(parent[1:], minlength=m) if m > 1 else np.zeros(m, np.int64)
        assert np.array_equal(start, np.concatenate([[0], np.cumsum(counts)]))
        assert np.array_equal(order, np.argsort(parent[1:], kind="stable") + 1)


@pytest.mark.parametrize("gain", ["naive", "true"])
def test_default_gain_is_within_five_percent_of_exact_on_office_paths(gain):
    """Defaults (every path cell; 360 naive rays, 720 true beams) against every cell and all
    720 rays, for every window frontier at every 60th plan of an office episode."""
    cfg = EpisodeConfig(planner=_ig(4.0, gain), max_steps=1800)
    w = load_world("maps/office.csv")
    start = tuple(int(v) for v in start_cells(w, "maps/office.csv")[2])
    ep = Episode(w, start, cfg)
    default = InformationGainParams(gain=gain)
    exact = InformationGainParams(gain=gain, path_stride=1, gain_rays=720)
    rel = []
    plans = 0
    for rec in ep.run():
        if rec.decision is None:
            continue
        plans += 1
        if plans % 60:
            continue
        ctx = ep.planning_context(rec.cell, rec.robot_map, rec.step)
        view = local_view(ctx)
        if len(view.candidates) == 0:
            continue
        g0 = gains_along_paths(ctx, view.search, view.candidates, default, view)
        g1 = gains_along_paths(ctx, view.search, view.candidates, exact, view)
        rel.append(np.abs(g0 - g1) / np.maximum(g1, 1))
    rel = np.concatenate(rel)
    assert len(rel) > 500
    assert rel.mean() <= 0.05
    assert np.percentile(rel, 95) <= 0.05


def test_naive_gain_uses_predictions():
    cfg = EpisodeConfig(planner=_ig(4.0), max_steps=300)
    w = load_world("maps/office.csv")
    start = tuple(int(v) for v in start_cells(w, "maps/office.csv")[1])
    a = run_episode(w, start, cfg)
    b = run_episode(
        w,
        start,
        EpisodeConfig(planner=_ig(4.0), max_steps=300, prediction=PredictionConfig(c_p_cells=0.0)),
    )
    assert not np.array_equal(a.trajectory, b.trajectory)


def test_the_preferred_candidate_is_the_first_of_the_preference_order():
    rng = np.random.default_rng(5)
    assert _preferred(np.zeros(0, np.int64), np.zeros(0), -1) == -1
    for _ in range(500):
        k = int(rng.integers(1, 12))
        goals = rng.choice(1000, size=k, replace=False).astype(np.int64)
        scores = rng.integers(-2, 3, size=k).astype(np.float64)  # many ties
        scores[rng.random(k) < 0.1] = np.nan
        nearest = int(goals[rng.integers(k)]) if rng.random() < 0.7 else None
        want = int(preference(goals, scores, nearest)[0])
        assert _preferred(goals, scores, -1 if nearest is None else nearest) == want


def test_window_candidates_are_the_found_cells_inside_the_window():
    rng = np.random.default_rng(6)
    h, wd = 50, 70
    free = rng.random((h, wd)) < 0.8
    src = tuple(int(v) for v in np.argwhere(free)[len(np.argwhere(free)) // 2])
    targets = free & (rng.random((h, wd)) < 0.2)
    res = PathSearch((h, wd)).search(
        src, free, wall_penalty(clearance(free.astype(np.uint8), 8), 8), targets
    )
    found = res.targets_found
    for r0, r1, c0, c1 in ((0, h, 0, wd), (10, 30, 20, 45), (0, 5, 60, 70), (40, 41, 0, 1)):
        cand, cand_d, first = _window_candidates(found, res.n_orth, res.n_diag, wd, r0, r1, c0, c1)
        fr, fc = found // wd, found % wd
        want = found[(fr >= r0) & (fr < r1) & (fc >= c0) & (fc < c1)]
        assert np.array_equal(cand, want)
        assert np.array_equal(cand_d, res.length(want))  # to the bit
        assert first == float(res.length(found[0]))
    none = _window_candidates(found[:0], res.n_orth, res.n_diag, wd, 0, h, 0, wd)
    assert len(none[0]) == 0 and none[2] == math.inf


def test_prediction_patch_keeps_only_the_predicted_cells():
    rng = np.random.default_rng(7)
    grid = rng.integers(0, 3, size=(9, 13)).astype(np.uint8)
    predicted = rng.random((9, 13)) < 0.4
    got = prediction_patch(SimpleNamespace(predicted_grid=grid, predicted=predicted))
    assert got.dtype == np.uint8
    assert np.array_equal(got, np.where(predicted, grid, 0))
