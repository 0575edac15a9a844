"""Distance advantage: exact branch and bound, and the situation of the paper's Fig. 2."""

import math

import numpy as np
import pytest

from darepro.config import EpisodeConfig, PlannerConfig, ProtocolConfig
from darepro.sim.episode import Episode
from darepro.sim.planners.local import local_view
from darepro.world import load_world
from darepro.world.mapfile import WallMap
from darepro.world.truth import build_world
from oracles import distance_advantage_exhaustive

ROOM = (0.0, 4.0, 2.5, 6.5)  # x0, x1, y0, y1 of the room


def fig2_world():
    """The situation of Fig. 2: a room behind a door to one side, a long corridor to the other.

    The robot stands in a short east-west hallway (y 0-2.5). A few metres west, a 4 x 4 m
    room opens north through a 1 m door (x 1.5-2.5). East, the hallway turns into a 40 m
    corridor running south; its frontier, at the bend, is about 1.4 m nearer than the door.
    """
    segs = [
        (0, 0, 0, 2.5),
        (0, 2.5, 1.5, 2.5),
        (2.5, 2.5, 10, 2.5),
        (0, 2.5, 0, 6.5),
        (0, 6.5, 4, 6.5),
        (4, 6.5, 4, 2.5),
        (0, 0, 7.5, 0),
        (10, 2.5, 10, -40),
        (7.5, 0, 7.5, -40),
        (7.5, -40, 10, -40),
    ]
    cfg = EpisodeConfig()
    w = build_world(WallMap(np.array(segs, float), "fig2"), cfg.grid, cfg.sensor.max_range_m)
    start = tuple(int(v) for v in w.frame.cell_of((5.625, 1.125)))
    return w, start


def _first_goal(planner):
    w, start = fig2_world()
    ep = Episode(w, start, EpisodeConfig(planner=PlannerConfig(planner)))
    it = ep.run()
    rec = next(it)
    return w, rec.decision, ep, it


def _in_room(w, cells):
    xy = w.frame.center_of(cells)
    x0, x1, y0, y1 = ROOM
    return (xy[..., 0] > x0) & (xy[..., 0] < x1) & (xy[..., 1] > y0) & (xy[..., 1] < y1)


def test_fig2_nearest_frontier_takes_the_corridor():
    w, d, _, _ = _first_goal("nf")
    x, y = w.frame.center_of(d.goal)
    assert x > 7.0 and y < 1.0  # at the bend into the corridor


def test_fig2_distance_advantage_enters_the_room_first():
    w, d, _, it = _first_goal("da")
    _, d_nf, _, _ = _first_goal("nf")
    x, y = w.frame.center_of(d.goal)
    assert x < 3.0 and y > 2.0  # the door
    assert d_nf.info["d_m"] < d.info["d_m"]  # although the corridor's frontier is nearer
    room = _in_room(w, np.argwhere(w.interior))
    room_cells = np.argwhere(w.interior)[room]
    for rec in it:
        if w.frame.center_of(rec.cell)[1] < -3.0:  # on its way down the corridor
            known = rec.robot_map.grid[room_cells[:, 0], room_cells[:, 1]] != 0
            assert known.mean() > 0.99
            return
    raise AssertionError("the robot never went down the corridor")


def test_fig2_nearest_frontier_leaves_the_room_for_later():
    w, start = fig2_world()
    ep = Episode(w, start, EpisodeConfig(planner=PlannerConfig("nf")))
    room_cells = np.argwhere(w.interior)[_in_room(w, np.argwhere(w.interior))]
    for rec in ep.run():
        if w.frame.center_of(rec.cell)[1] < -3.0:
            known = rec.robot_map.grid[room_cells[:, 0], room_cells[:, 1]] != 0
            assert known.mean() < 0.9
            return
    raise AssertionError("the robot never went down the corridor")


def test_branch_and_bound_equals_exhaustive_search_on_the_office():
    """At every 25th planning step of an office episode, the pruned argmax is the true one."""
    cfg = EpisodeConfig(planner=PlannerConfig("da"), max_steps=1200)
    w = load_world("maps/office.csv")
    from darepro.world.starts import start_cells

    start = tuple(int(v) for v in start_cells(w, "maps/office.csv")[3])
    ep = Episode(w, start, cfg)
    checked = 0
    plans = 0
    for rec in ep.run():
        if rec.decision is None or rec.decision.fallback:
            continue
        plans += 1
        if plans % 25:
            continue
        ctx = ep.planning_context(rec.cell, rec.robot_map, rec.step)
        view = local_view(ctx)
        scores = distance_advantage_exhaustive(view, rec.cell, w.frame.shape[1])
        finite = np.isfinite(scores)
        best = int(np.flatnonzero(finite)[np.argmax(scores[finite])])
        assert (
            int(view.candidates[best])
            == rec.decision.goal[0] * w.frame.shape[1] + rec.decision.goal[1]
        )
        assert rec.decision.score == np.float64(scores[best] * w.frame.cell_size)
        checked += 1
    assert checked >= 10


def test_pair_bound_is_an_upper_bound_no_looser_than_either_branch():
    """sum_s min(a + x_s, b + y_s) <= bound <= sum_s (b + y_s), for random data.

    (The x branch is taken only in bins entirely on its side, so the bound never loses to
    the y branch alone; against the x branch alone the caller keeps its earlier bound.)
    """
    from oracles import pair_bound_plain

    rng = np.random.default_rng(0)
    for _ in range(50):
        n = int(rng.integers(1, 500))
        x = rng.uniform(0, 60, n)
        y = np.abs(x + rng.normal(0, 10, n))
        a = rng.uniform(0, 30, 20)
        b = rng.uniform(0, 30, 20)
        bound = pair_bound_plain(x, y, a, b)
        exact = np.minimum(a[:, None] + x[None, :], b[:, None] + y[None, :]).sum(axis=1)
        assert np.all(bound >= exact - 1e-9 * (1 + exact))
        all_y = (b[:, None] + y).sum(axis=1)
        assert np.all(bound <= all_y + 1e-9 * (1 + all_y))


def test_pair_bound_with_runs_in_registers_equals_the_reference_kernel_bit_for_bit():
    """The branch and bound's pair bound (bin sums carried while a bin repeats) against
    the plain one (NumPy's bincount of every cell into its bin): the same floats, on
    smooth fields (long runs in one bin), noise (a new bin every cell), a constant
    difference (one bin) and differences on the bin edges."""
    from darepro.sim.planners.distance_advantage import (
        _gather_differences,
        _pair_bound_runs_kernel,
    )
    from oracles import pair_bound_plain

    rng = np.random.default_rng(5)
    cases = []
    for _ in range(60):
        n = int(rng.integers(1, 3000))
        x = np.cumsum(rng.choice([0.0, 1.0, math.sqrt(2)], n))
        cases.append((x, np.abs(x[::-1] + rng.normal(0, 3, n))))  # slowly varying z
        cases.append((rng.uniform(0, 60, n), rng.uniform(0, 60, n)))  # z jumps every cell
        cases.append((x, x + 2.5))  # one value of z: hi == lo
        edges = rng.integers(0, 9, n) * 0.25  # z on bin edges (bins of 1/16 or 1/128)
        cases.append((x + edges, x.copy()))
    for x, y in cases:
        n = len(x)
        a = rng.uniform(0, 30, 25)
        b = np.concatenate([rng.uniform(0, 30, 20), a[:5] + (y - x)[:1]])
        got = np.empty(len(a))
        for bins in (16, 128):
            want = pair_bound_plain(x, y, a, b, bins)
            dist = np.concatenate([[np.inf], y])  # cell q + 1 of the field holds y[q]
            y2, z = np.empty(n), np.empty(n)
            lo, hi = _gather_differences(dist, np.arange(1, n + 1), x, y2, z)
            assert np.array_equal(y2, y)
            assert (lo, hi) == ((x - y).min(), (x - y).max())
            _pair_bound_runs_kernel(x, y2, z, lo, hi, a, b, bins, got)
            assert np.array_equal(got, want)


@pytest.mark.parametrize("extent", ["window", "all"])
def test_compiled_branch_and_bound_equals_the_plain_loop_bit_for_bit(extent):
    """The compiled loop against the plain one on office plans: same winner, same bounds.

    ``all``: the whole-grid graph (predictions everywhere), whose compiled searches stop
    once the window's reachable cells have settled.
    """
    from darepro.sim.distances import RestrictedGraph, WindowGraph
    from darepro.sim.planners.distance_advantage import _argmax_distance_advantage
    from darepro.sim.planners.local import passable_window
    from darepro.world.starts import start_cells
    from oracles import branch_and_bound_plain

    cfg = EpisodeConfig(
        planner=PlannerConfig("da"),
        max_steps=700,
        protocol=ProtocolConfig(prediction_extent=extent),
    )
    w = load_world("maps/office.csv")
    start = tuple(int(v) for v in start_cells(w, "maps/office.csv")[1])
    ep = Episode(w, start, cfg)
    width = w.frame.shape[1]
    checked = 0
    for rec in ep.run():
        if rec.decision is None or rec.step % 7:
            continue
        ctx = ep.planning_context(rec.cell, rec.robot_map, rec.step)
        view = local_view(ctx)
        win = view.window
        if extent == "all":
            graph: WindowGraph = RestrictedGraph(ctx.predicted_free(), win, 8)
            origin = (0, 0)
        else:
            graph = WindowGraph(passable_window(view))
            origin = (win.r0, win.c0)
        reach, total, n = graph.distances((rec.cell[0] - origin[0], rec.cell[1] - origin[1]))
        cw = view.to_window(view.candidates, width) + [win.r0 - origin[0], win.c0 - origin[1]]
        if len(cw) < 2:
            continue
        in_r = np.isfinite(reach[cw[:, 0], cw[:, 1]])
        cw, d_s = cw[in_r], view.candidate_d[in_r]
        upper = total / n + reach[cw[:, 0], cw[:, 1]]
        got = _argmax_distance_advantage(graph, cw, d_s, upper, reach)
        want = branch_and_bound_plain(graph, cw, d_s, upper, reach)
        assert got[0] == want[0]
        assert np.array_equal(got[1], want[1])
        assert np.array_equal(got[2], want[2], equal_nan=True)
        checked += 1
    assert checked >= 20
