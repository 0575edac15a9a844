"""The public-code protocol switches (``config.protocol``), each on a tiny hand-made map.

Every test shows the behaviour its switch names, against the paper protocol's behaviour on
the same input, so that a switch that silently did nothing would fail here.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import box

from catalogue import _walls, world_of
from darepro.config import (
    ConfigError,
    EpisodeConfig,
    PlannerConfig,
    ProtocolConfig,
    SensorConfig,
    from_mapping,
    load_episode_config,
)
from darepro.grid import FREE, OCCUPIED, UNKNOWN, GridFrame
from darepro.sim.episode import Episode, _line_of_sight_waypoints, run_episode
from darepro.sim.frontiers import decimate, frontier_mask
from darepro.sim.lidar import first_ray_angle, scan, segment_clear, thin_scan
from darepro.sim.mapping import footprint, integrate, integrate_rays
from darepro.sim.paths import PathSearch, clearance, wall_penalty
from darepro.sim.planners import PlanningContext, get_planner, resolve_planner_config
from darepro.sim.predictions import predicted_free_cells
from darepro.sim.robot_map import RobotMap
from darepro.world.starts import farthest_point_starts, start_cells, uniform_starts
from darepro.world.truth import build_world, rasterize_segments, rasterize_segments_as_lines

ROOT = Path(__file__).resolve().parents[1]
PUBLIC = ROOT / "protocols" / "public_code.yaml"


def _config(**protocol) -> EpisodeConfig:
    return EpisodeConfig(protocol=ProtocolConfig(**protocol))


def _hall(size: float = 20.0):
    walls = _walls(box(0, 0, size, size), name="hall")
    cfg = EpisodeConfig()
    return build_world(walls, cfg.grid, cfg.sensor.max_range_m)


# --------------------------------------------------------------------------------------
# config


def test_protocol_defaults_are_the_paper_protocol():
    p = EpisodeConfig().protocol
    assert (p.mapping, p.walls, p.connectivity, p.motion) == (
        "certified",
        "touch",
        8,
        "cells",
    )
    assert (p.path_map, p.prediction_extent, p.frontiers) == ("known", "window", "adjacent8")
    assert (p.ig_score, p.ig_gain_at, p.starts) == ("log_max1", "path", "farthest_point")
    assert p.frontier_min_distance_cells == 0.0


def test_bad_protocol_values_name_the_key():
    with pytest.raises(ConfigError, match=r"connectivity.*expected 4 or 8"):
        from_mapping(EpisodeConfig, {"protocol": {"connectivity": 6}})
    with pytest.raises(ConfigError, match=r"protocol\.mapping.*expected one of"):
        from_mapping(EpisodeConfig, {"protocol": {"mapping": "rays"}})
    with pytest.raises(ConfigError, match="unknown key 'motoin'"):
        from_mapping(EpisodeConfig, {"protocol": {"motoin": "cells"}})


def test_public_code_profile_switches_every_difference():
    cfg = resolve_planner_config(load_episode_config(PUBLIC))
    default = ProtocolConfig()
    changed = [
        f.name
        for f in dataclasses.fields(ProtocolConfig)
        if getattr(cfg.protocol, f.name) != getattr(default, f.name)
    ]
    # every field but the waypoint spacing (its default is already the public code's)
    assert set(changed) == {f.name for f in dataclasses.fields(ProtocolConfig)} - {
        "waypoint_spacing_cells"
    }
    assert cfg.sensor.n_rays == 360
    assert cfg.planner.name == "ig" and cfg.planner.params.lambda_m == 0.75
    assert cfg.planner.params.gain == "true"
    nf = load_episode_config(PUBLIC, planner={"name": "nf"})
    assert nf.planner.name == "nf" and nf.protocol == cfg.protocol


# --------------------------------------------------------------------------------------
# mapping


def test_ray_traversal_marks_free_cells_near_the_range_that_certification_leaves_unknown():
    w = _hall()
    cell = tuple(int(v) for v in w.frame.cell_of((10.125, 10.125)))
    xy = w.frame.center_of(cell)
    sensor = SensorConfig(n_rays=360, max_range_m=4.5)
    theta0 = first_ray_angle(0)
    certified = np.zeros(w.frame.shape, np.uint8)
    integrate(certified, footprint(scan(w.index, xy, theta0, sensor), w.frame, certified))
    rays = np.zeros(w.frame.shape, np.uint8)
    integrate_rays(rays, thin_scan(w.index, xy, theta0, sensor), w.frame)
    rr, cc = np.indices(w.frame.shape)
    centres = w.frame.center_of(np.stack([rr.ravel(), cc.ravel()], axis=1)).reshape(
        *w.frame.shape, 2
    )
    dist = np.hypot(centres[..., 0] - xy[0], centres[..., 1] - xy[1])
    rim = (dist > 4.35) & (dist < 4.4)
    assert rim.any()
    # certification: a cell whose far corner lies beyond 4.5 m is never free
    assert not np.any(certified[rim] == FREE)
    # ray traversal: rays pass through them and their neighbours, so most are free
    assert np.mean(rays[rim] == FREE) > 0.9
    # beyond the range nothing is known either way
    assert not np.any(rays[dist > 4.5 + 0.36] != UNKNOWN)


def test_ray_traversal_four_neighbour_rule_keeps_the_outermost_cells_unknown():
    w = _hall()
    cell = tuple(int(v) for v in w.frame.cell_of((10.125, 10.125)))
    xy = w.frame.center_of(cell)
    sensor = SensorConfig(n_rays=360, max_range_m=4.5)
    sc = thin_scan(w.index, xy, 0.0, sensor)
    grid = np.zeros(w.frame.shape, np.uint8)
    integrate_rays(grid, sc, w.frame)
    # the end point of ray 0 (straight east): its east neighbour is never reached by any
    # ray, so the end cell, though passed through, stays unknown
    end = w.frame.cell_of(sc.endpoints()[0])
    assert grid[end[0], end[1]] == UNKNOWN
    assert grid[end[0], end[1] + 1] == UNKNOWN
    assert grid[end[0], end[1] - 2] == FREE


def test_ray_traversal_hit_turns_a_free_cell_occupied():
    walls = _walls(box(0, 0, 4, 3), name="room")
    cfg = EpisodeConfig()
    w = build_world(walls, cfg.grid, cfg.sensor.max_range_m)
    start = tuple(int(v) for v in w.frame.cell_of((1.125, 1.125)))
    grid = np.zeros(w.frame.shape, np.uint8)
    sc = thin_scan(w.index, w.frame.center_of(start), 0.0, SensorConfig(360, 4.5))
    assert sc.hit[0] and sc.hit_xy[0, 0] == pytest.approx(4.0)  # ray 0 hits the east wall
    wall_cell = tuple(int(v) for v in w.frame.cell_of(sc.hit_xy[0]))
    grid[wall_cell] = FREE  # wrongly believed free
    upd = integrate_rays(grid, sc, w.frame)
    assert grid[wall_cell] == OCCUPIED
    assert wall_cell in {tuple(c) for c in upd.turned_occupied.tolist()}
    # the certified rule never marks a cell that touches a wall free
    fp = footprint(scan(w.index, w.frame.center_of(start), 0.0, SensorConfig()), w.frame)
    free = fp.cells(FREE)
    assert not w.occupied[free[:, 0], free[:, 1]].any()


# --------------------------------------------------------------------------------------
# walls


def test_line_rasteriser_draws_a_wall_on_a_grid_line_on_one_side_only():
    f = GridFrame((0.0, 0.0), 0.25, (8, 8))
    seg = np.array([[1.0, 0.3, 1.0, 1.7]])  # x = 1.0 m is the grid line between cols 3 and 4
    touch = rasterize_segments(seg, f)
    line = rasterize_segments_as_lines(seg, f)
    assert touch[:, 3].any() and touch[:, 4].any()
    assert not line[:, 3].any() and line[1:7, 4].all()
    # an oblique wall in general position: the same cells either way, 4-connected
    diag = np.array([[0.1, 0.1, 1.9, 1.3]])
    d_line, d_touch = rasterize_segments_as_lines(diag, f), rasterize_segments(diag, f)
    assert np.array_equal(d_line, d_touch)
    # through grid corners: touch marks all four cells at each corner, the line three
    corner = np.array([[0.125, 0.125, 1.125, 1.125]])
    c_line, c_touch = rasterize_segments_as_lines(corner, f), rasterize_segments(corner, f)
    assert np.all(c_touch[c_line]) and c_line.sum() == 9 and c_touch.sum() == 13
    rr, cc = np.nonzero(d_line)
    steps = np.abs(np.diff(rr[np.lexsort((rr, cc))])) + np.abs(np.diff(cc[np.lexsort((rr, cc))]))
    assert steps.max() <= 1


def test_walls_switch_changes_the_world_raster():
    walls = _walls(box(0, 0, 4, 3), name="room")
    g = EpisodeConfig().grid
    touch = build_world(walls, g, 4.5)
    line = build_world(walls, g, 4.5, rasterizer="line")
    assert line.occupied.sum() < touch.occupied.sum()
    assert line.interior.sum() > touch.interior.sum()


# --------------------------------------------------------------------------------------
# connectivity and line-of-sight motion


def test_four_connected_search_takes_unit_steps_only():
    passable = np.ones((10, 10), bool)
    pen = np.zeros((10, 10), np.int64)
    s = PathSearch((10, 10))
    r8 = s.search((0, 0), passable, pen)
    assert r8.length(3 * 10 + 3) == pytest.approx(3 * math.sqrt(2))
    r4 = s.search((0, 0), passable, pen, connectivity=4)
    assert r4.length(3 * 10 + 3) == 6.0
    path = r4.path_to(3 * 10 + 3)
    assert np.all(np.abs(np.diff(path, axis=0)).sum(axis=1) == 1)


def test_line_of_sight_shortcut_crosses_a_room_diagonally_in_one_leg():
    w = _hall(10.0)
    f = w.frame
    a = tuple(int(v) for v in f.cell_of((1.125, 1.125)))
    b = tuple(int(v) for v in f.cell_of((8.125, 6.125)))
    passable = ~w.occupied & w.interior
    res = PathSearch(f.shape).search(a, passable, np.zeros(f.shape, np.int64), connectivity=4)
    path = res.path_to(b[0] * f.shape[1] + b[1])
    assert len(path) == 1 + (b[0] - a[0]) + (b[1] - a[1])  # a 4-connected staircase
    pos = f.center_of(a)
    wps = _line_of_sight_waypoints(pos, path, f, w.index.segments, 1.5)
    end = f.center_of(b)
    assert np.allclose(wps[-1], end)
    # one straight leg: every waypoint on the segment pos -> end, equally spaced
    pts = np.array(wps)
    u = (end - pos) / np.linalg.norm(end - pos)
    off = (pts - pos) @ np.array([-u[1], u[0]])
    assert np.abs(off).max() < 1e-9
    gaps = np.linalg.norm(np.diff(np.vstack([pos, pts]), axis=0), axis=1)
    assert gaps.max() <= 1.5 * f.cell_size + 1e-12
    assert gaps.sum() == pytest.approx(np.linalg.norm(end - pos))
    # the staircase itself is longer by the Manhattan / Euclidean ratio
    assert (len(path) - 1) * f.cell_size > 1.3 * gaps.sum()


def test_line_of_sight_stops_at_the_last_visible_path_cell():
    walls = _walls(box(0, 0, 10, 10), [(5.0, 0.0, 5.0, 8.0)], name="wall")
    cfg = EpisodeConfig()
    w = build_world(walls, cfg.grid, 4.5)
    f = w.frame
    a = tuple(int(v) for v in f.cell_of((2.125, 2.125)))
    b = tuple(int(v) for v in f.cell_of((8.125, 2.125)))
    passable = ~w.occupied & w.interior
    res = PathSearch(f.shape).search(a, passable, np.zeros(f.shape, np.int64), connectivity=4)
    path = res.path_to(b[0] * f.shape[1] + b[1])
    wps = _line_of_sight_waypoints(f.center_of(a), path, f, w.index.segments, 1.5)
    prev = f.center_of(a)
    for p in wps:  # no leg crosses the wall
        assert segment_clear(w.index.segments, prev, p)
        prev = p
    assert np.allclose(wps[-1], f.center_of(b))
    assert not segment_clear(w.index.segments, f.center_of(a), f.center_of(b))


def test_line_of_sight_episode_moves_off_cell_centres_and_sums_euclidean_legs():
    w, start = world_of("l_room_with_door")
    cfg = dataclasses.replace(_config(motion="line_of_sight", connectivity=4), max_steps=3000)
    xs = []
    res = run_episode(w, start, cfg, observers=[lambda r: xs.append(r.xy.copy())])
    pts = np.array(xs)
    legs = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert res.termination == "no_reachable_frontier"
    assert res.d_T_m == pytest.approx(legs.sum())
    assert legs.max() <= 1.5 * w.frame.cell_size + 1e-9
    centres = w.frame.center_of(w.frame.cell_of(pts))
    assert np.mean(np.abs(pts - centres).max(axis=1) > 1e-6) > 0.3  # mostly off centres
    assert res.extra["blocked_moves"] == 0
    base = run_episode(w, start, EpisodeConfig())
    assert res.known_interior_fraction > 0.99 and base.known_interior_fraction > 0.99


# --------------------------------------------------------------------------------------
# paths through the predicted map, prediction extent


def _two_rooms_ctx(cfg: EpisodeConfig):
    """A corridor whose left and right ends are known free and whose middle is unknown.

    The middle is truly free but marked unobservable, so the left part has no frontier; the
    right end has one (its far end is observable unknown).
    """
    walls = _walls(box(0, 0, 12, 2), name="corridor")
    w = build_world(walls, cfg.grid, cfg.sensor.max_range_m)
    f = w.frame
    m = RobotMap(f.shape, cfg.path.clearance_cap_cells)
    inside = ~w.occupied & w.interior
    xs = f.center_of(np.argwhere(np.ones(f.shape, bool)))[:, 0].reshape(f.shape)
    m.grid[inside & (xs < 3.0)] = FREE
    m.grid[inside & (xs > 8.0) & (xs < 10.0)] = FREE
    m.grid[w.occupied & (xs < 3.0)] = OCCUPIED
    m.unobservable[:] = (m.grid == UNKNOWN) & (xs < 8.0)
    m.free[:] = m.grid == FREE
    m.frontier[:] = frontier_mask(m.grid, m.unobservable)
    m.n_frontier = int(m.frontier.sum())
    m.penalty[:] = wall_penalty(clearance(m.grid, m.clearance_cap), m.clearance_cap)
    start = tuple(int(v) for v in f.cell_of((1.125, 1.125)))
    ep = Episode(w, start, cfg)
    return PlanningContext(start, m, f, cfg, ep.services, 0), w


def test_nf_reaches_a_frontier_through_unknown_free_space_only_with_predicted_paths():
    known_ctx, _ = _two_rooms_ctx(_config())
    assert known_ctx.robot_map.n_frontier > 0
    nf = get_planner("nf").bind(None)
    assert nf(known_ctx) is None  # no frontier reachable through known free cells
    pred_ctx, w = _two_rooms_ctx(_config(path_map="predicted"))
    d = nf(pred_ctx)
    assert d is not None
    xs = w.frame.center_of(d.path)[:, 0]
    assert xs.max() > 8.0
    assert np.any(pred_ctx.robot_map.grid[d.path[:, 0], d.path[:, 1]] == UNKNOWN)


def test_prediction_extent_all_predicts_beyond_the_window():
    cfg = dataclasses.replace(_config(path_map="predicted"), prediction=_small_window())
    ctx, w = _two_rooms_ctx(cfg)
    win = predicted_free_cells(ctx)
    proto_all = ProtocolConfig(path_map="predicted", prediction_extent="all")
    cfg_all = dataclasses.replace(cfg, protocol=proto_all)
    ctx_all, _ = _two_rooms_ctx(cfg_all)
    allp = predicted_free_cells(ctx_all)
    xs = w.frame.center_of(np.argwhere(np.ones(w.frame.shape, bool)))[:, 0].reshape(w.frame.shape)
    mid = w.interior & ~w.occupied & (xs > 5.0) & (xs < 8.0)
    assert not win[mid].any()  # outside the 4 m window
    assert allp[mid].all()
    assert nf_none(ctx) and not nf_none(ctx_all)


def _small_window():
    from darepro.config import PredictionConfig

    return PredictionConfig(window_m=4.0)


def nf_none(ctx) -> bool:
    return get_planner("nf").bind(None)(ctx) is None


# --------------------------------------------------------------------------------------
# frontiers


def test_four_adjacent_frontiers_exclude_diagonal_contact_and_are_decimated():
    g = np.full((5, 7), FREE, np.uint8)
    g[0, :] = UNKNOWN  # a band of unknown along the bottom row
    g[4, 6] = UNKNOWN  # one unknown cell touching (3, 5) only diagonally... and (3, 6)
    g[3, 6] = OCCUPIED
    g[4, 5] = OCCUPIED
    unobs = np.zeros(g.shape, bool)
    f8 = frontier_mask(g, unobs)
    f4 = frontier_mask(g, unobs, "adjacent4_decimated")
    assert f8[3, 5] and not f4[3, 5]  # diagonal contact only
    assert f8[1, :].all()
    # row 1 is a band of frontier cells: decimation keeps every other one
    assert f4[1, :].tolist() == [(1 + c) % 2 == 0 for c in range(7)]
    eye = np.eye(3, dtype=bool)
    assert np.array_equal(decimate(eye), eye)  # no two 4-adjacent: nothing dropped


def test_decimated_frontiers_stay_consistent_through_an_episode():
    w, start = world_of("two_rooms_loop")
    cfg = _config(frontiers="adjacent4_decimated")
    ep = Episode(w, start, cfg)
    base = run_episode(w, start, EpisodeConfig())
    for rec in ep.run():
        if rec.step % 25 == 0:
            rec.robot_map.check_consistent()
    rec.robot_map.check_consistent()
    assert ep.result is not None and ep.result.termination == "no_reachable_frontier"
    assert ep.result.frontier_cells.max() < base.frontier_cells.max()


def test_frontier_min_distance_drops_near_frontiers():
    ctx, _ = _two_rooms_ctx(_config(path_map="predicted"))
    near = get_planner("nf").bind(None)(ctx)
    assert near is not None
    d0 = near.path_length_cells
    cfg = _config(path_map="predicted", frontier_min_distance_cells=d0 + 1.5)
    ctx2, _ = _two_rooms_ctx(cfg)
    far = get_planner("nf").bind(None)(ctx2)
    assert far is not None and far.path_length_cells >= d0 + 1.5


# --------------------------------------------------------------------------------------
# information gain


def _ig_ctx(protocol: ProtocolConfig, gain: str = "true"):
    from darepro.sim.planners.information_gain import InformationGainParams

    w, start = world_of("l_room_with_door")
    params = InformationGainParams(gain=gain, lambda_m=0.75)
    cfg = EpisodeConfig(planner=PlannerConfig("ig", params), protocol=protocol)
    ep = Episode(w, start, cfg)
    it = ep.run()
    rec = next(it)
    return PlanningContext(rec.cell, rec.robot_map, w.frame, cfg, ep.services, 0), params


def test_ig_gain_at_the_goal_only_counts_one_scan():
    from darepro.sim.gain import true_footprint
    from darepro.sim.planners.information_gain import information_gain

    ctx, params = _ig_ctx(ProtocolConfig(ig_gain_at="goal"))
    d = information_gain(ctx, params)
    fp = true_footprint(ctx.services.world, d.goal, ctx.services.theta0, ctx.config.sensor)
    p = (len(fp) - 1) // 2
    n = 0
    for i, word in enumerate(fp.tolist()):
        for j in range(2 * p + 1):
            if word >> j & 1:
                r, c = d.goal[0] - p + i, d.goal[1] - p + j
                n += int(ctx.robot_map.grid[r, c] == UNKNOWN)
    assert d.info["gain_cells"] == n
    ctx_path, _ = _ig_ctx(ProtocolConfig())
    d_path = information_gain(ctx_path, params)
    assert d_path.info["gain_cells"] >= n


def test_ig_score_form_log1p():
    from darepro.sim.planners.information_gain import information_gain

    ctx, params = _ig_ctx(ProtocolConfig(ig_score="log1p"))
    d = information_gain(ctx, params)
    g, dm = d.info["gain_cells"], d.info["d_m"]
    assert d.score == pytest.approx(0.75 * math.log1p(g) - dm)
    ctx0, _ = _ig_ctx(ProtocolConfig())
    d0 = information_gain(ctx0, params)
    g0 = d0.info["gain_cells"]
    assert d0.score == pytest.approx(0.75 * math.log(max(g0, 1)) - d0.info["d_m"])


def test_ig_gain_at_goal_under_ray_traversal_counts_the_cells_a_scan_would_change():
    from darepro.sim.mapping import integrate_rays as apply
    from darepro.sim.planners.information_gain import information_gain

    ctx, params = _ig_ctx(ProtocolConfig(ig_gain_at="goal", mapping="ray_traversal"))
    d = information_gain(ctx, params)
    grid = ctx.robot_map.grid.copy()
    sc = thin_scan(
        ctx.services.world.index,
        ctx.frame.center_of(d.goal),
        ctx.services.theta0,
        ctx.config.sensor,
    )
    upd = apply(grid, sc, ctx.frame)
    changed = len(upd.new_free) + len(upd.new_occupied) + len(upd.turned_occupied)
    assert d.info["gain_cells"] == changed > 0


# --------------------------------------------------------------------------------------
# starts


def test_uniform_starts_are_seeded_interior_cells_not_farthest_point():
    w, _ = world_of("pillared_hall")
    a = uniform_starts(w, 10, seed=3)
    assert np.array_equal(a, uniform_starts(w, 10, seed=3))
    assert not np.array_equal(a, uniform_starts(w, 10, seed=4))
    assert len({tuple(c) for c in a.tolist()}) == 10
    assert w.interior[a[:, 0], a[:, 1]].all()
    assert not np.array_equal(a, farthest_point_starts(w))
    office = ROOT / "maps" / "office.csv"  # has a starts file, which uniform ignores
    from darepro.world import load_world

    ow = load_world(office, EpisodeConfig())
    assert not np.array_equal(start_cells(ow, office, "uniform", 42), start_cells(ow, office))


# --------------------------------------------------------------------------------------
# the whole profile


@pytest.mark.parametrize("planner", ["nf", "da", "ig"])
def test_public_code_profile_explores_a_small_map(planner):
    w0, start = world_of("two_rooms_loop")
    cfg = load_episode_config(PUBLIC, planner={"name": planner})
    walls, _ = (w0.walls, None)
    w = build_world(walls, cfg.grid, cfg.sensor.max_range_m, rasterizer="line")
    ep = Episode(w, start, cfg)
    maps = [rec.robot_map for rec in ep.run()]
    maps[-1].check_consistent()
    res = ep.result
    assert res is not None and res.termination == "no_reachable_frontier"
    assert res.known_interior_fraction > 0.97
    assert res.d_T_m > 0


def test_cli_runs_the_public_code_profile(tmp_path):
    import json

    from darepro.cli import main

    rc = main(
        [
            "episode",
            "--config",
            str(PUBLIC),
            "--map",
            str(ROOT / "maps" / "maze.csv"),
            "--planner",
            "nf",
            "--start",
            "0",
            "--max-steps",
            "300",
            "--quiet",
            "--out",
            str(tmp_path / "ep"),
        ]
    )
    assert rc == 0
    res = json.loads((tmp_path / "ep" / "result.json").read_text())
    assert res["config"]["protocol"]["mapping"] == "ray_traversal"
    assert res["termination"] == "budget_exhausted" and res["steps"] == 300


def test_a_robot_in_a_cell_turned_occupied_may_plan_out_of_it():
    """Ray traversal can turn the robot's own cell occupied (a wall inside it)."""
    from darepro.sim.planners.base import Decision, PlannerContractError, check_decision

    ctx, _ = _two_rooms_ctx(_config(mapping="ray_traversal"))
    m = ctx.robot_map
    r, c = ctx.robot
    m.grid[r, c] = OCCUPIED
    m.free[r, c] = False
    nxt = (r, c + 1)
    m.frontier[nxt] = True  # a frontier next to the robot
    check_decision(Decision(nxt, np.array([ctx.robot, nxt]), 0.0), ctx, "t")
    m.grid[nxt] = UNKNOWN
    with pytest.raises(PlannerContractError, match="leaves the known free cells"):
        check_decision(Decision(nxt, np.array([ctx.robot, nxt]), 0.0), ctx, "t")


def test_line_of_sight_results_pass_result_validation(tmp_path):
    # Line-of-sight legs are up to waypoint_spacing_cells long (longer than a diagonal
    # cell move) or much shorter: aggregate's d_T-versus-steps bound must follow the motion.
    from darepro.results import result_document, validate_result

    w, start = world_of("l_room_with_door")
    cfg = dataclasses.replace(_config(motion="line_of_sight", connectivity=4), max_steps=3000)
    res = run_episode(w, start, cfg)
    doc = result_document(res, w, start, cfg)
    validate_result(doc, tmp_path / "result.json")
    cells = dataclasses.replace(cfg, protocol=ProtocolConfig())
    with pytest.raises(Exception, match="d_T_m"):
        bad = result_document(res, w, start, cells)
        bad["d_T_m"] = res.steps * w.frame.cell_size * 1.6
        bad["curves"]["distance_m"][-1] = bad["d_T_m"]
        validate_result(bad, tmp_path / "result.json")
