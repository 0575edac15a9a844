"""TSP and IG-sqrt on hand-made states where the right choice is known."""

import itertools
import math

import numpy as np
import pytest

from darepro.config import EpisodeConfig, PlannerConfig
from darepro.grid import FREE, OCCUPIED, UNKNOWN
from darepro.sim.episode import Episode
from darepro.sim.mapping import Footprint
from darepro.sim.planners import get_planner
from darepro.sim.planners.tsp import open_tour
from darepro.sim.robot_map import RobotMap
from darepro.world.mapfile import WallMap
from darepro.world.truth import build_world

DOORS_M = {"A": -6.0, "B": -2.0, "C": 3.0}
"""Three rooms off a straight hallway, door offsets from the robot (metres along x)."""


def _three_rooms(planner, params=None):
    """A hallway (y in 1..2 m) known free; three doors above it lead into unknown rooms."""
    seg = np.array([[0, 0, 16, 0], [16, 0, 16, 5], [16, 5, 0, 5], [0, 5, 0, 0]], float)
    cfg = EpisodeConfig(planner=PlannerConfig(planner, params))
    w = build_world(WallMap(seg, "three_rooms"), cfg.grid, cfg.sensor.max_range_m)
    xy = w.frame.center_of(np.argwhere(np.ones(w.frame.shape, bool)))
    x = xy[:, 0].reshape(w.frame.shape)
    y = xy[:, 1].reshape(w.frame.shape)
    robot_x = 8.125
    patch = np.full(w.frame.shape, OCCUPIED, np.uint8)
    patch[(y > 1.0) & (y < 2.0) & (x > 0.5) & (x < 15.5)] = FREE
    for dx in DOORS_M.values():
        door = (y >= 2.0) & (np.abs(x - (robot_x + dx)) < 0.3)
        patch[door] = UNKNOWN
    m = RobotMap(w.frame.shape, cfg.path.clearance_cap_cells)
    start = tuple(int(v) for v in w.frame.cell_of((robot_x, 1.625)))
    m.observe(Footprint(patch, 0, 0), start)
    ep = Episode(w, start, cfg)
    ctx = ep.planning_context(start, m, 0)
    return w, ctx, robot_x


def _door_of(w, cell, robot_x):
    x = float(w.frame.center_of(cell)[0])
    return min(DOORS_M, key=lambda k: abs(robot_x + DOORS_M[k] - x))


@pytest.mark.parametrize("between", ["octile", "path"])
def test_tsp_sweeps_the_rooms_in_order_where_nf_zig_zags(between):
    # Doors at -6, -2, +3 m. NF takes B (2 m), then A, then crosses back to C: 2 + 4 + 9 =
    # 15 m. The shortest open tour is C, B, A: 3 + 5 + 4 = 12 m.
    w, ctx, rx = _three_rooms("tsp", {"between": between})
    d = get_planner("tsp").bind({"between": between})(ctx)
    assert _door_of(w, d.goal, rx) == "C"
    order = [_door_of(w, c, rx) for c in d.candidates[np.argsort(-d.candidate_scores)]]
    assert order == ["C", "B", "A"]
    assert 10.0 < d.info["tour_m"] < 12.5  # 12 m between door centres, less to their edges
    w, ctx, rx = _three_rooms("nf")
    assert _door_of(w, get_planner("nf").bind(None)(ctx).goal, rx) == "B"


@pytest.mark.parametrize("solver", ["elkai", "christofides"])
def test_solvers_agree_with_the_exact_tour_on_a_line(solver):
    pos = np.array([0.0, -2.0, -6.0, 3.0, 7.0, -9.0, 12.0, -13.0, 15.0, 16.0, -17.0, 20.0, 22.0])
    d = np.abs(pos[:, None] - pos[None, :])
    exact = open_tour(d)
    heuristic = open_tour(d, solver, exact_up_to=0)

    def cost(o):
        return d[0, o[0]] + sum(d[a, b] for a, b in itertools.pairwise(o))

    assert sorted(exact) == sorted(heuristic) == list(range(1, len(pos)))
    # On a line the best open tour goes to the nearer end's side last: 3 right first here.
    assert cost(exact) == pytest.approx(min(2 * 17 + 22, 2 * 22 + 17))
    assert cost(heuristic) <= 1.5 * cost(exact)
    assert open_tour(d, solver, exact_up_to=0) == heuristic  # deterministic


def test_igsqrt_is_lambda_sqrt_gain_minus_distance():
    _, ctx, _ = _three_rooms("igsqrt", {"lambda_m": 2.0})
    d = get_planner("igsqrt").bind({"lambda_m": 2.0})(ctx)
    s = ctx.frame.cell_size
    score = 2.0 * math.sqrt(d.info["gain_cells"] * s * s) - d.info["d_m"]
    assert d.score == pytest.approx(score)
    assert d.score == pytest.approx(d.candidate_scores.max())


def test_igsqrt_and_ig_share_collapse_and_prediction_rules():
    sq, ig = get_planner("igsqrt"), get_planner("ig")
    for p in ({"lambda_m": 0.0}, {"lambda_m": 3.0, "gain": "true"}, {"lambda_m": 1.0}):
        assert sq.collapse(sq.plain_params(p)) == ig.collapse(ig.plain_params(p))
        assert sq.predicts(p) == ig.predicts(p)
    assert sq.variant({"lambda_m": 1.5}, math.inf) == "naive_lam1.5_cpinf"
    assert get_planner("tsp").variant(None, 5.0) == "elkai"  # no predictions: no c_p
