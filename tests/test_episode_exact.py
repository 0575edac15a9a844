"""Whole episodes with and without darepro's fast paths: the same trajectory, bit for bit.

The fast paths (the compiled branch and bound of distance advantage, the naive gain's
footprint cache over the nodes' region, the compiled map integration and decision check)
must give the decisions of the plain computations they replace. Each test replays an
episode twice, once with the plain computation patched in, and compares everything the
episode produced.
"""

import numpy as np
import pytest

import oracles
from catalogue import world_of
from darepro.config import EpisodeConfig, PlannerConfig
from darepro.sim import episode as episode_module
from darepro.sim import gain, mapping, robot_map
from darepro.sim.episode import run_episode
from darepro.sim.planners import distance_advantage as da
from darepro.world import load_world
from darepro.world.starts import start_cells


def _same(a, b):
    assert a.d_T_m == b.d_T_m
    assert (a.steps, a.plans, a.fallbacks, a.termination) == (
        b.steps,
        b.plans,
        b.fallbacks,
        b.termination,
    )
    assert np.array_equal(a.trajectory, b.trajectory)
    assert np.array_equal(a.coverage_m2, b.coverage_m2)
    assert np.array_equal(a.frontier_cells, b.frontier_cells)


def _fresh_naive(self, nodes, occluders, origin=(0, 0)):
    """Every footprint cast anew on the full grid: no cache, no region.

    Patched in for :meth:`FootprintCache.naive_rows`: the planner reads node ``i``'s
    footprint from row ``i`` of :attr:`FootprintCache.store`, here the fresh casts.
    """
    h, w = self.frame.shape
    full = np.zeros((h, w), dtype=np.bool_)
    r0, c0 = origin
    full[r0 : r0 + occluders.shape[0], c0 : c0 + occluders.shape[1]] = occluders
    rng = self.sensor.max_range_m / self.frame.cell_size
    out = np.zeros((len(nodes), 2 * self.radius + 1), dtype=np.uint64)
    for k, v in enumerate(nodes.tolist()):
        out[k] = gain.naive_footprint(
            full, (v // w, v % w), self.radius, self.sensor.n_rays, self.theta0, rng
        )
    self.fresh = out
    return np.arange(len(nodes), dtype=np.int64)


@pytest.mark.parametrize("name", ["pillared_hall", "two_rooms_loop"])
def test_information_gain_with_and_without_the_footprint_cache(name, monkeypatch):
    w, start = world_of(name)
    cfg = EpisodeConfig(planner=PlannerConfig("ig"), max_steps=400)
    fast = run_episode(w, start, cfg)
    monkeypatch.setattr(gain.FootprintCache, "naive_rows", _fresh_naive)
    monkeypatch.setattr(gain.FootprintCache, "store", property(lambda self: self.fresh))
    plain = run_episode(w, start, cfg)
    assert fast.plans > 10
    _same(fast, plain)


def test_distance_advantage_with_and_without_the_compiled_branch_and_bound(monkeypatch):
    cfg = EpisodeConfig(planner=PlannerConfig("da"), max_steps=500)
    w = load_world("maps/maze.csv")
    start = tuple(int(v) for v in start_cells(w, "maps/maze.csv")[2])
    fast = run_episode(w, start, cfg)
    monkeypatch.setattr(da, "_argmax_distance_advantage", oracles.branch_and_bound_plain)
    plain = run_episode(w, start, cfg)
    assert fast.plans > 100
    _same(fast, plain)


def test_nearest_frontier_with_and_without_the_compiled_mapping_and_check(monkeypatch):
    cfg = EpisodeConfig(max_steps=1500)
    w = load_world("maps/maze.csv")
    start = tuple(int(v) for v in start_cells(w, "maps/maze.csv")[1])
    fast = run_episode(w, start, cfg)
    monkeypatch.setattr(mapping, "integrate", oracles.integrate_plain)
    monkeypatch.setattr(robot_map, "integrate", oracles.integrate_plain)
    monkeypatch.setattr(episode_module, "_plainly_valid", lambda d, ctx: False)
    plain = run_episode(w, start, cfg)
    assert fast.plans > 300
    _same(fast, plain)
