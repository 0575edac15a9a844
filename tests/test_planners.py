"""The planner registry and the contract every registered planner must keep."""

import dataclasses

import numpy as np
import pytest

from catalogue import CATALOGUE, world_of
from darepro.config import EpisodeConfig, PlannerConfig
from darepro.errors import UnknownNameError
from darepro.sim.episode import run_episode
from darepro.sim.planners import (
    PlannerContractError,
    get_planner,
    planner_names,
    register_planner,
)


def test_unknown_planner_lists_the_valid_ones():
    with pytest.raises(
        UnknownNameError,
        match=r"unknown planner 'nff' \(did you mean 'nf'\?\); expected one of: .*nf",
    ):
        get_planner("nff")


def test_registering_a_planner_takes_one_function():
    @register_planner("test-farthest")
    def farthest(ctx):
        """Farthest reachable frontier."""
        res = ctx.search_from_robot()
        if len(res.targets_found) == 0:
            return None
        goal = int(res.targets_found[-1])
        return ctx.decision_to(res, goal, score=float(res.length(goal)))

    assert "test-farthest" in planner_names()
    w, start = world_of("l_room_with_door")
    res = run_episode(w, start, EpisodeConfig(planner=PlannerConfig("test-farthest")))
    assert res.termination == "no_reachable_frontier"
    assert res.known_interior_fraction >= 0.99


def test_a_planner_breaking_the_contract_is_stopped():
    @register_planner("test-bad")
    def bad(ctx):
        """Returns the robot's own cell as goal."""
        res = ctx.search_from_robot(stop_after=1)
        d = ctx.decision_to(res, int(res.targets_found[0]), 0.0)
        return dataclasses.replace(d, goal=ctx.robot)

    w, start = world_of("corridor")
    with pytest.raises(PlannerContractError, match="test-bad"):
        run_episode(w, start, EpisodeConfig(planner=PlannerConfig("test-bad")))


def _builtin():
    return [n for n in planner_names() if not n.startswith("test-")]


@pytest.mark.parametrize("planner", _builtin())
@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_contract_on_every_planner_and_map(planner, name):
    """Always a reachable frontier (checked by the episode), terminates, deterministic."""
    w, start = world_of(name)
    cfg = EpisodeConfig(planner=PlannerConfig(planner), max_steps=20_000)
    a = run_episode(w, start, cfg)
    b = run_episode(w, start, cfg)
    assert a.termination == "no_reachable_frontier"
    assert a.known_interior_fraction >= 0.99
    assert np.array_equal(a.trajectory, b.trajectory)


def _corridor_with_far_frontier():
    """A 2 x 60 m corridor, all known but its last metre: the only frontier is ~58 m away."""
    from darepro.sim.robot_map import RobotMap
    from darepro.world.mapfile import WallMap
    from darepro.world.truth import build_world

    seg = np.array([[0, 0, 60, 0], [60, 0, 60, 2], [60, 2, 0, 2], [0, 2, 0, 0]], float)
    cfg = EpisodeConfig()
    w = build_world(WallMap(seg, "long"), cfg.grid, cfg.sensor.max_range_m)
    m = RobotMap(w.frame.shape, cfg.path.clearance_cap_cells)
    from darepro.grid import FREE, OCCUPIED
    from darepro.sim.mapping import Footprint

    patch = np.where(w.occupied, OCCUPIED, FREE).astype(np.uint8)
    xs = w.frame.center_of(np.argwhere(np.ones(w.frame.shape, bool)))[:, 0].reshape(w.frame.shape)
    patch[xs > 59.0] = 0  # the far end is still unknown
    start = tuple(int(v) for v in w.frame.cell_of((1.125, 1.125)))
    m.observe(Footprint(patch, 0, 0), start)
    return w, m, start, cfg


@pytest.mark.parametrize("planner", _builtin())
def test_a_far_frontier_outside_the_window_is_still_chosen(planner):
    """No planner may end the episode while a frontier is reachable, however far."""
    from darepro.sim.episode import Episode

    w, m, start, cfg = _corridor_with_far_frontier()
    cfg = EpisodeConfig(planner=PlannerConfig(planner))
    assert m.n_frontier > 0
    ep = Episode(w, start, cfg)
    ctx = ep.planning_context(start, m, 0)
    decision = get_planner(planner).bind(cfg.planner.params)(ctx)
    assert decision is not None
    assert w.frame.center_of(decision.goal)[0] > 55.0
    assert decision.path_length_cells * w.frame.cell_size > 50.0
