"""The robot's map: the compiled scan integration against footprint() then observe()."""

import numpy as np
import pytest

from catalogue import CATALOGUE, world_of
from darepro.config import EpisodeConfig
from darepro.grid import FREE, OCCUPIED
from darepro.sim.episode import run_episode
from darepro.sim.lidar import first_ray_angle, scan
from darepro.sim.mapping import footprint
from darepro.sim.robot_map import MapUpdate, RobotMap
from darepro.world import load_world
from darepro.world.starts import start_cells
from oracles import check_consistent

LAYERS = ("grid", "free", "unobservable", "frontier", "penalty")


def _replay(world, cells, theta0, sensor, cap):
    """Scan from every cell into two maps, one per integration path; compare every step."""
    a = RobotMap(world.frame.shape, cap)
    b = RobotMap(world.frame.shape, cap)
    a.mark_free(cells[0])
    b.mark_free(cells[0])
    for cell in cells:
        sc = scan(world.index, world.frame.center_of(cell), theta0, sensor)
        ua = a.observe(footprint(sc, world.frame, a.grid), cell)
        ub, inside = b.observe_scan(sc, world.frame, cell, world.interior)
        assert inside == ua.n_known_in(world.interior)
        assert np.array_equal(ua.new_free, ub.new_free)
        assert np.array_equal(ua.new_occupied, ub.new_occupied)
        assert ua.new_unobservable == ub.new_unobservable
        for layer in LAYERS:
            assert np.array_equal(getattr(a, layer), getattr(b, layer)), layer
        assert a.n_frontier == b.n_frontier
    check_consistent(b)
    return b


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_compiled_scan_integration_equals_footprint_then_observe(name):
    # Small maps: patches reach past every edge of the grid.
    w, start = world_of(name)
    cfg = EpisodeConfig()
    last = []
    res = run_episode(w, start, cfg, observers=[last.append])
    cells = [tuple(int(v) for v in c) for c in res.trajectory]
    m = _replay(w, cells, first_ray_angle(cfg.seed), cfg.sensor, cfg.path.clearance_cap_cells)
    for layer in LAYERS:  # the replay is the episode's own sequence of maps
        assert np.array_equal(getattr(m, layer), getattr(last[-1].robot_map, layer)), layer


def test_compiled_scan_integration_on_the_office():
    cfg = EpisodeConfig(max_steps=400)
    w = load_world("maps/office.csv")
    start = tuple(int(v) for v in start_cells(w, "maps/office.csv")[3])
    res = run_episode(w, start, cfg)
    cells = [tuple(int(v) for v in c) for c in res.trajectory]
    _replay(w, cells, first_ray_angle(cfg.seed), cfg.sensor, cfg.path.clearance_cap_cells)


def test_counts_without_an_interior_mask_are_zero():
    w, start = world_of("small_room")
    m = RobotMap(w.frame.shape, 8)
    m.mark_free(start)
    sc = scan(w.index, w.frame.center_of(start), 0.3, EpisodeConfig().sensor)
    upd, inside = m.observe_scan(sc, w.frame, start)
    assert inside == 0 and upd.n_new_known > 0


def test_a_hit_inside_a_free_cell_raises_on_both_paths():
    w, start = world_of("small_room")
    sensor = EpisodeConfig().sensor
    sc = scan(w.index, w.frame.center_of(start), 0.3, sensor)
    for fused in (False, True):
        m = RobotMap(w.frame.shape, 8)
        m.mark_free(start)
        wall = tuple(int(v) for v in w.frame.cell_of(sc.hit_xy[np.flatnonzero(sc.hit)[0]]))
        m.grid[wall] = FREE  # a map that breaks the guarantee
        with pytest.raises(RuntimeError, match="conservative mapping guarantee"):
            if fused:
                m.observe_scan(sc, w.frame, start)
            else:
                m.observe(footprint(sc, w.frame, m.grid), start)
        assert m.grid[wall] == FREE and not (m.grid == OCCUPIED).any()


@pytest.mark.parametrize(
    ("free", "occupied", "turned"),
    [(0, 0, None), (0, 0, 0), (1, 0, None), (0, 2, None), (0, 0, 1), (3, 1, 2)],
)
def test_a_map_update_has_changed_exactly_when_it_changed_cells(free, occupied, turned):
    def cells(n):
        return np.zeros((n, 2), dtype=np.int64)

    upd = MapUpdate(cells(free), cells(occupied), 0, None if turned is None else cells(turned))
    assert upd.changed == (upd.n_changed > 0) == (free + occupied + (turned or 0) > 0)
