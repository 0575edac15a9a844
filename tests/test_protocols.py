"""The public-code protocol switches (``config.protocol``), each on a tiny hand-made map.

Every test shows the behaviour its switch names, against the paper protocol's behaviour on
the same input, so that a switch that silently did nothing would fail here. The rules'
kernels are checked against plain reference implementations in ``tests/test_public_rules.py``
and the whole profile against the public code's own traces in ``tests/test_conformance.py``.
"""

from __future__ import annotations

import dataclasses
import itertools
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
from darepro.sim.episode import Episode, run_episode
from darepro.sim.frontiers import decimate, frontier_mask
from darepro.sim.lidar import first_ray_angle, scan
from darepro.sim.mapping import footprint, integrate
from darepro.sim.motion import refine, waypoints
from darepro.sim.paths import PathSearch, clearance, wall_penalty
from darepro.sim.planners import get_planner, resolve_planner_config
from darepro.sim.ray_mapping import RayPatch, ray_patch
from darepro.sim.ray_mapping import integrate as integrate_rays
from darepro.sim.rays import RaySensor, in_sight, ray_directions, seeded_directions
from darepro.sim.robot_map import RobotMap
from darepro.sim.rules import build_rules
from darepro.sim.rules.environment import UniformStarts
from darepro.sim.setup import Setup
from darepro.world.lines import line_raster, to_cell_units
from darepro.world.starts import farthest_point_starts, start_cells, uniform_starts
from darepro.world.truth import build_world, rasterize_segments
from oracles import check_consistent

ROOT = Path(__file__).resolve().parents[1]
PUBLIC = ROOT / "protocols" / "public_code.yaml"


def _config(**protocol) -> EpisodeConfig:
    return EpisodeConfig(protocol=ProtocolConfig(**protocol))


def _hall(size: float = 20.0):
    walls = _walls(box(0, 0, size, size), name="hall")
    cfg = EpisodeConfig()
    return build_world(walls, cfg.grid, cfg.sensor.max_range_m)


def _sensor(w, n: int = 360, theta0: float | None = None) -> RaySensor:
    """The thin-ray lidar of ``w``: fixed angles, or seeded from ``theta0``."""
    r = 4.5 / w.frame.cell_size
    dirs = ray_directions(n) if theta0 is None else seeded_directions(n, theta0)
    return RaySensor(w.cell_walls(r), dirs, r, -math.pi if theta0 is None else theta0)


def _rays_at(w, cell, sensor=None) -> RayPatch:
    s = sensor or _sensor(w)
    return ray_patch(s.scan(float(cell[1]), float(cell[0])), s.max_range)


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
    assert (p.unobservable, p.unreachable_frontiers, p.ties, p.candidates) == (
        "mark",
        "keep",
        "wall_penalty",
        "window",
    )
    assert p.frontier_min_distance_cells == 0.0
    assert EpisodeConfig().sensor.angles == "seeded" and EpisodeConfig().grid.margin_m == 1.0


def test_bad_protocol_values_name_the_key():
    with pytest.raises(ConfigError, match=r"connectivity.*expected 4 or 8"):
        from_mapping(EpisodeConfig, {"protocol": {"connectivity": 6}})
    with pytest.raises(ConfigError, match=r"protocol\.mapping.*expected one of"):
        from_mapping(EpisodeConfig, {"protocol": {"mapping": "rays"}})
    with pytest.raises(ConfigError, match="unknown key 'motoin'"):
        from_mapping(EpisodeConfig, {"protocol": {"motoin": "cells"}})
    ties = from_mapping(EpisodeConfig, {"protocol": {"ties": "public"}})
    with pytest.raises(ConfigError, match=r"ties.*switch motion.*expected connectivity 4, got 8"):
        build_rules(ties)
    with pytest.raises(ConfigError, match=r"sensor\.angles.*expected one of seeded, fixed"):
        from_mapping(EpisodeConfig, {"sensor": {"angles": "random"}})


def test_public_code_profile_switches_every_difference():
    cfg = resolve_planner_config(load_episode_config(PUBLIC))
    default = ProtocolConfig()
    changed = [
        f.name
        for f in dataclasses.fields(ProtocolConfig)
        if getattr(cfg.protocol, f.name) != getattr(default, f.name)
    ]
    # every field but the waypoint spacing and the minimum frontier distance: their defaults
    # are already the public code's (its "1 < d" drops the robot's own cell only, which no
    # protocol makes a goal)
    assert set(changed) == {f.name for f in dataclasses.fields(ProtocolConfig)} - {
        "waypoint_spacing_cells",
        "frontier_min_distance_cells",
    }
    assert cfg.sensor.n_rays == 360 and cfg.sensor.angles == "fixed"
    assert cfg.grid.margin_m == 10.0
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
    integrate_rays(rays, _rays_at(w, cell, _sensor(w, 360, theta0)))
    rr, cc = np.indices(w.frame.shape)
    centres = w.frame.center_of(np.stack([rr.ravel(), cc.ravel()], axis=1)).reshape(
        *w.frame.shape, 2
    )
    dist = np.hypot(centres[..., 0] - xy[0], centres[..., 1] - xy[1])
    rim = (dist > 4.0) & (dist < 4.1)
    assert rim.any()
    # certification: a cell whose far corner lies beyond 4.5 m is never free, and the
    # cells just inside mostly are
    assert not np.any(certified[dist > 4.5] == FREE)
    # ray traversal: the rays pass through the rim cells and their neighbours, free
    assert np.mean(rays[rim] == FREE) > 0.9
    # the last cell of each ray borders a purely unknown cell beyond the range: unknown
    assert not np.any(rays[dist > 4.5 - w.frame.cell_size] == FREE)


def test_ray_traversal_four_neighbour_rule_keeps_the_outermost_cells_unknown():
    w = _hall()
    cell = tuple(int(v) for v in w.frame.cell_of((10.125, 10.125)))
    grid = np.zeros(w.frame.shape, np.uint8)
    patch = _rays_at(w, cell)
    integrate_rays(grid, patch)
    r, c = cell
    # ray 180 points east (angle 0): it passes 18 cells; the last two border the unseen
    # cell beyond it (pass 1, then pass 2), the one before is free
    assert patch.seen_free[r - patch.row0, c + 18 - patch.col0]
    assert grid[r, c + 18] == UNKNOWN and grid[r, c + 17] == UNKNOWN
    assert grid[r, c + 16] == FREE and grid[r, c + 19] == UNKNOWN


def test_ray_traversal_hit_turns_a_free_cell_occupied():
    walls = _walls(box(0, 0, 4, 3), name="room")
    cfg = EpisodeConfig()
    w = build_world(walls, cfg.grid, cfg.sensor.max_range_m)
    start = tuple(int(v) for v in w.frame.cell_of((1.125, 1.125)))
    grid = np.zeros(w.frame.shape, np.uint8)
    s = _sensor(w)
    rs = s.scan(float(start[1]), float(start[0]))
    east = 180  # angle 0
    assert rs.hit[east]
    wall_x = w.frame.from_cell_units(rs.ends[east])[0]
    assert wall_x == pytest.approx(4.0)
    col, row = np.floor(rs.ends[east] + 0.5).astype(int)
    grid[row, col] = FREE  # wrongly believed free
    upd = integrate_rays(grid, ray_patch(rs, s.max_range))
    assert grid[row, col] == OCCUPIED
    assert (row, col) in {tuple(c) for c in upd.turned_occupied.tolist()}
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
    line = line_raster(to_cell_units(seg, f), f.shape)
    assert touch[:, 3].any() and touch[:, 4].any()
    assert not line[:, 3].any() and line[1:7, 4].all()
    # an oblique wall in general position: the same cells either way, 4-connected
    diag = np.array([[0.1, 0.1, 1.9, 1.3]])
    d_line, d_touch = line_raster(to_cell_units(diag, f), f.shape), rasterize_segments(diag, f)
    assert np.array_equal(d_line, d_touch)
    # through grid corners: touch marks all four cells at each corner; the line steps past
    # both grid lines at once (its overshoot), so only the diagonal cells
    corner = np.array([[0.125, 0.125, 1.125, 1.125]])
    c_line = line_raster(to_cell_units(corner, f), f.shape)
    c_touch = rasterize_segments(corner, f)
    assert np.all(c_touch[c_line]) and c_touch.sum() == 13
    assert np.array_equal(np.argwhere(c_line), [[k, k] for k in range(5)])
    rr, cc = np.nonzero(d_line)
    steps = np.abs(np.diff(rr[np.lexsort((rr, cc))])) + np.abs(np.diff(cc[np.lexsort((rr, cc))]))
    assert steps.max() <= 1  # off the corners, the line of cells is 4-connected


def test_walls_switch_changes_the_world_raster_and_its_frame():
    walls = _walls(box(0.1, 0, 4.1, 3), name="room")  # a minimum off the cell size
    g = EpisodeConfig().grid
    touch = build_world(walls, g, 4.5)
    line = build_world(walls, dataclasses.replace(g, margin_m=10.0), 4.5, rasterizer="line")
    assert touch.frame.origin_xy == (-1.0, -1.0)  # snapped to the cell size
    assert line.frame.origin_xy == pytest.approx((-9.9, -10.0), abs=1e-12)  # not snapped
    assert line.frame.shape == (92, 96)  # ceil(4 * (extent + 20)) each way
    assert line.occupied.sum() < touch.occupied.sum() + 4 * (line.frame.shape[0] - 12)
    assert line.interior.sum() > touch.interior.sum()
    assert line.sealed is not None and not line.sealed.any() and touch.sealed is None


def test_sealed_cells_are_never_predicted_free():
    # a closed box inside the room: its inside is free in the truth, sealed from the robot
    walls = _walls(box(0, 0, 6, 4), box(2, 1, 4, 3), name="boxed")
    g = dataclasses.replace(EpisodeConfig().grid, margin_m=10.0)
    w = build_world(walls, g, 4.5, rasterizer="line")
    assert w.sealed is not None and w.sealed.sum() > 0
    assert not (w.sealed & w.interior).any() and not (w.sealed & w.occupied).any()
    assert np.array_equal(w.not_predicted_free, w.occupied | w.sealed)
    cfg = EpisodeConfig(
        grid=g,
        protocol=ProtocolConfig(walls="line", path_map="predicted", prediction_extent="all"),
    )
    start = tuple(int(v) for v in np.argwhere(w.interior)[0])
    ep = Episode(w, start, cfg)
    ctx = ep.planning_context(start, RobotMap(w.frame.shape, 8), 0)
    passable = ctx.predicted_free()
    assert not passable[w.sealed].any() and passable[w.interior].all()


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
    pos = (float(a[1]), float(a[0]))
    route = refine(w.cell_walls(18.0), pos, path)
    assert route == [pos, (b[1], b[0])]  # the goal is in sight: one straight leg
    wps = waypoints(route, 1.5)
    pts = np.array(wps)
    assert np.array_equal(pts, np.linspace(pos, (b[1], b[0]), len(wps)))
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert gaps.max() <= 1.5 and gaps.sum() == pytest.approx(math.hypot(7 * 4, 5 * 4))
    # the staircase itself is longer by the Manhattan / Euclidean ratio
    assert len(path) - 1 > 1.3 * gaps.sum()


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
    walls_cu = w.cell_walls(18.0)
    pos = (float(a[1]), float(a[0]))
    route = refine(walls_cu, pos, path)
    assert in_sight(walls_cu, pos, route[1])  # the corner it drives to is in sight
    assert not in_sight(walls_cu, pos, (b[1], b[0]))
    wps = waypoints(route, 1.5)
    assert all(in_sight(walls_cu, u, v) for u, v in itertools.pairwise(wps))
    assert wps[-1] == (b[1], b[0])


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
    assert res.extra["blocked_moves"] == 0 and "events" not in res.extra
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
    return ep.planning_context(start, m, 0), w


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
    win = ctx.predicted_free()
    proto_all = ProtocolConfig(path_map="predicted", prediction_extent="all")
    cfg_all = dataclasses.replace(cfg, protocol=proto_all)
    ctx_all, _ = _two_rooms_ctx(cfg_all)
    allp = ctx_all.predicted_free()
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
    # row 1 is a band of frontier cells: decimation keeps every other one, and its last
    # (white) cell as well: on a grid of odd width the public code does not compare the
    # last column with the one before
    assert f4[1, :].tolist() == [(1 + c) % 2 == 0 for c in range(6)] + [True]
    eye = np.eye(3, dtype=bool)
    assert np.array_equal(decimate(eye), eye)  # no two 4-adjacent: nothing dropped


def test_decimated_frontiers_stay_consistent_through_an_episode():
    w, start = world_of("two_rooms_loop")
    cfg = _config(frontiers="adjacent4_decimated")
    ep = Episode(w, start, cfg)
    base = run_episode(w, start, EpisodeConfig())
    for rec in ep.run():
        if rec.step % 25 == 0:
            check_consistent(rec.robot_map)
    check_consistent(rec.robot_map)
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
    return ep.planning_context(rec.cell, rec.robot_map, 0), params


def test_ig_gain_at_the_goal_only_counts_one_scan():
    from darepro.sim.gain import true_footprint
    from darepro.sim.planners.information_gain import information_gain

    ctx, params = _ig_ctx(ProtocolConfig(ig_gain_at="goal"))
    d = information_gain(ctx, params)
    fp = true_footprint(ctx.services.world, d.goal, ctx.services.theta0, ctx.services.sensor)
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
    from darepro.sim.planners.information_gain import information_gain

    ctx, params = _ig_ctx(ProtocolConfig(ig_gain_at="goal", mapping="ray_traversal"))
    d = information_gain(ctx, params)
    grid = ctx.robot_map.grid.copy()
    sensor = ctx.services.rays
    upd = integrate_rays(grid, _rays_at(ctx.services.world, d.goal, sensor))
    assert d.info["gain_cells"] == upd.n_changed > 0


def test_public_ig_scores_as_the_public_code_counts():
    """(lambda / s * ln(1 + G) - D) * s with D the steps plus one, bit for bit."""
    cfg = resolve_planner_config(load_episode_config(PUBLIC))
    w, start = world_of("l_room_with_door", cfg)
    w = build_world(w.walls, cfg.grid, 4.5, rasterizer="line")
    start = tuple(int(v) for v in np.argwhere(w.interior)[40])
    ep = Episode(w, start, cfg)
    it = ep.run()
    for _ in range(3):
        rec = next(it)
    d = rec.decision
    assert d is not None and len(d.candidates) > 1
    ctx = ep.planning_context((int(d.path[0][0]), int(d.path[0][1])), rec.robot_map, 0)
    res = ctx.breadth_first()
    flat = d.candidates[:, 0] * w.frame.shape[1] + d.candidates[:, 1]
    steps = res.steps(flat)
    gains = []
    for cell in d.candidates.tolist():
        g = rec.robot_map.grid.copy()
        gains.append(integrate_rays(g, _rays_at(w, cell, ep.services.rays)).n_changed)
    want = (3.0 * np.log1p(np.array(gains, float)) - (steps + 1.0)) * 0.25
    assert np.array_equal(d.candidate_scores, want)
    assert d.goal == tuple(d.candidates[int(np.argmax(want))])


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

    ow = load_world(office)
    assert not np.array_equal(UniformStarts(42).cells(ow, office), start_cells(ow, office))


@pytest.mark.parametrize("env", ["maze", "cave", "office"])
def test_public_starts_are_the_public_codes_starts(env):
    """Start K is the public code's start K + 1: the traces' start cells, ``[x, y]``."""
    import json

    setup = Setup(load_episode_config(PUBLIC))
    w = setup.world(ROOT / "maps" / f"{env}.csv")
    cells = setup.start_cells(w, None)
    assert len(cells) == w.interior.sum() and w.interior[cells[:, 0], cells[:, 1]].all()
    traces = ROOT / "tests" / "reference" / "public-code"
    seen = 0
    for t in sorted(traces.glob(f"{env}-*")):
        k = int(t.name.rsplit("-", 1)[1])
        x, y = json.loads((t / "summary.json").read_text())["start_cell"]
        assert tuple(cells[k - 1]) == (y, x), t.name
        seen += 1
    assert seen > 0


# --------------------------------------------------------------------------------------
# the whole profile


@pytest.mark.parametrize("planner", ["nf", "da", "ig"])
def test_public_code_profile_explores_a_small_map(planner):
    w0, _ = world_of("two_rooms_loop")
    cfg = load_episode_config(PUBLIC, planner={"name": planner})
    w = build_world(w0.walls, cfg.grid, cfg.sensor.max_range_m, rasterizer="line")
    start = tuple(int(v) for v in w.frame.cell_of((1.125, 4.125)))
    ep = Episode(w, start, cfg)
    maps = [rec.robot_map for rec in ep.run()]
    check_consistent(maps[-1])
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


def test_a_move_through_a_wall_is_made_and_recorded_where_the_public_code_raises(tmp_path):
    """On office start 0 the public code raises at the 268th state ("move is a bonk")."""
    import json

    from darepro.cli import main

    out = tmp_path / "ep"
    args = ["--config", str(PUBLIC), "--map", str(ROOT / "maps" / "office.csv")]
    args += ["--planner", "nf", "--start", "0", "--max-steps", "400", "--quiet"]
    assert main(["episode", *args, "--out", str(out)]) == 0
    res = json.loads((out / "result.json").read_text())
    events = res["extra"]["events"]
    assert res["extra"]["blocked_moves"] == len(events) >= 1
    first = events[0]
    assert first["event"].startswith("move_through_wall") and first["step"] == 267
    assert first["plan"] == 207 and first["distance_m"] == pytest.approx(83.8619194391457)
    assert res["steps"] == 400  # and it went on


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


def test_a_zero_length_segment_is_a_cell_of_the_line_raster_only(tmp_path):
    """The public code draws every line of its file: a point is the cell it lies in."""
    from darepro.world.mapfile import read_segments

    f = tmp_path / "room.csv"
    f.write_text("0,0,4,0\n4,0,4,3\n4,3,0,3\n0,3,0,0\n2.1,1.6,2.1,1.6\n-0.6,1,-0.6,1\n")
    walls = read_segments(f)
    assert len(walls) == 4 and walls.points.tolist() == [[2.1, 1.6], [-0.6, 1.0]]
    g = EpisodeConfig().grid
    touch = build_world(walls, g, 4.5)
    line = build_world(walls, dataclasses.replace(g, margin_m=10.0), 4.5, rasterizer="line")
    assert line.frame.origin_xy == (-10.6, -10.0)  # the point is the walls' minimum
    r, c = (int(v) for v in line.frame.cell_of((2.1, 1.6)))
    assert (
        line.occupied[r, c]
        and line.occupied.sum()
        == 1 + 1 + line_raster(to_cell_units(walls.segments, line.frame), line.frame.shape).sum()
    )
    r, c = (int(v) for v in touch.frame.cell_of((2.1, 1.6)))
    assert not touch.occupied[r, c]
