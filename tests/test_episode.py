"""Whole episodes on tiny hand-made maps: exact outcomes and the invariants."""

import math

import numpy as np
import pytest

from catalogue import CATALOGUE, world_of
from darepro.config import EpisodeConfig
from darepro.grid import FREE, UNKNOWN
from darepro.sim.episode import Episode, run_episode
from darepro.sim.frontiers import frontier_mask
from darepro.sim.paths import PathSearch
from oracles import check_consistent


class InvariantObserver:
    """Checks after every scan: known cells never change, free cells never touch walls."""

    def __init__(self, world):
        self.world = world
        self.prev = None
        self.records = 0

    def __call__(self, rec):
        grid = rec.robot_map.grid
        if self.prev is not None:
            known = self.prev != UNKNOWN
            assert np.array_equal(grid[known], self.prev[known])
        assert not (self.world.occupied & (grid == FREE)).any()
        assert rec.robot_map.grid[rec.cell] == FREE
        self.prev = grid.copy()
        self.records += 1


def _reachable_frontiers(rec):
    m = rec.robot_map
    fr = frontier_mask(m.grid, m.unobservable)
    res = PathSearch(m.shape).search(rec.cell, m.grid == FREE, m.penalty, fr)
    return len(res.targets_found)


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_episode_completes_with_invariants(name):
    w, start = world_of(name)
    obs = InvariantObserver(w)
    last = []
    res = run_episode(w, start, EpisodeConfig(), observers=[obs, last.append])
    assert res.termination == "no_reachable_frontier"
    assert obs.records == res.steps + 1  # one record per scan
    final = last[-1]
    assert final.termination == "no_reachable_frontier"
    assert _reachable_frontiers(final) == 0
    assert res.known_interior_fraction >= 0.99
    check_consistent(final.robot_map)


def test_small_room_is_seen_from_the_start():
    w, start = world_of("small_room")  # 4 x 3 m: everything within range
    res = run_episode(w, start, EpisodeConfig())
    assert res.known_interior_fraction == 1.0
    assert res.d_T_m < 3.0


def test_corridor_is_driven_to_the_far_end():
    w, start = world_of("corridor")  # 30 m: the robot must drive ~30 - 2 * 4.5 m
    res = run_episode(w, start, EpisodeConfig())
    assert res.termination == "no_reachable_frontier"
    far_x = w.frame.center_of(res.trajectory)[:, 0].max()
    assert 30 - 4.5 - 0.5 <= far_x <= 30 - 4.5 + 1.0
    assert res.d_T_m == pytest.approx(float(res.distance_m[-1]))


def test_l_room_robot_goes_through_the_door():
    w, start = world_of("l_room_with_door")
    res = run_episode(w, start, EpisodeConfig())
    xy = w.frame.center_of(res.trajectory)
    assert xy[:, 0].max() > 12.0  # entered the side room or at least its doorway
    assert res.known_interior_fraction >= 0.99


def test_distance_is_the_euclidean_length_of_the_trajectory():
    w, start = world_of("pillared_hall")
    res = run_episode(w, start, EpisodeConfig())
    steps = np.abs(np.diff(res.trajectory, axis=0))
    assert np.all(steps.max(axis=1) == 1)
    length = np.sum(np.where(steps.sum(axis=1) == 2, math.sqrt(2), 1.0)) * w.frame.cell_size
    assert res.d_T_m == pytest.approx(length, rel=1e-12)
    assert len(res.distance_m) == len(res.coverage_m2) == len(res.frontier_cells) == res.steps + 1
    assert np.all(np.diff(res.coverage_m2) >= 0)


def test_same_config_same_result_bit_for_bit():
    w, start = world_of("two_rooms_loop")
    cfg = EpisodeConfig(seed=11)
    a = run_episode(w, start, cfg)
    b = run_episode(w, start, cfg)
    assert a.d_T_m == b.d_T_m
    assert np.array_equal(a.trajectory, b.trajectory)
    assert np.array_equal(a.coverage_m2, b.coverage_m2)
    assert np.array_equal(a.frontier_cells, b.frontier_cells)


def test_seed_changes_the_first_ray_angle_only():
    w, start = world_of("pillared_hall")
    a = Episode(w, start, EpisodeConfig(seed=1))
    b = Episode(w, start, EpisodeConfig(seed=2))
    assert a.theta0 != b.theta0


def test_step_budget_ends_a_runaway_episode():
    w, start = world_of("corridor")
    res = run_episode(w, start, EpisodeConfig(max_steps=10))
    assert res.termination == "budget_exhausted"
    assert res.steps == 10
    assert res.known_interior_fraction < 0.99


def test_compiled_decision_check_passes_only_what_the_contract_passes():
    """The episode's fast check says valid only where check_decision passes; else it runs."""
    import dataclasses

    from darepro.sim.episode import _plainly_valid
    from darepro.sim.planners import PlannerContractError, check_decision

    w, start = world_of("l_room_with_door")
    cfg = EpisodeConfig(max_steps=60)
    ep = Episode(w, start, cfg)
    seen = 0
    for rec in ep.run():
        d = rec.decision
        if d is None or len(d.path) < 3:
            continue
        ctx = ep.planning_context(rec.cell, rec.robot_map, rec.step)
        assert _plainly_valid(d, ctx)
        check_decision(d, ctx, "nf")
        p = d.path
        blocked = np.argwhere(rec.robot_map.grid != FREE)[0]
        bad = [
            p[1:],  # does not start at the robot
            p[:-1],  # does not end at the goal
            np.concatenate([p[:1], p[2:]]),  # skips a cell
            np.concatenate([p[:1], blocked[None], p[1:]]),  # not known free, not connected
            p[:1],  # too short
            p.astype(np.int32),  # another dtype: left to check_decision
        ]
        for path in bad:
            bad_d = dataclasses.replace(d, path=path)
            assert not _plainly_valid(bad_d, ctx)
            if path.dtype == np.int64:
                with pytest.raises(PlannerContractError):
                    check_decision(bad_d, ctx, "nf")
        not_frontier = dataclasses.replace(d, goal=tuple(int(v) for v in p[-2]), path=p[:-1])
        assert not _plainly_valid(not_frontier, ctx)
        seen += 1
    assert seen >= 3
