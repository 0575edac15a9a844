"""Conservative mapping: the paper's guarantee, checked against the ground truth."""

import math

import numpy as np
import pytest

from catalogue import CATALOGUE, random_walls, world_of
from darepro.config import GridConfig, SensorConfig
from darepro.grid import FREE, OCCUPIED, UNKNOWN
from darepro.sim.lidar import scan
from darepro.sim.mapping import footprint, integrate
from darepro.world.truth import build_world
from oracles import footprint_reference


def _check_against_truth(world, fp):
    free = fp.cells(FREE)
    occ = fp.cells(OCCUPIED)
    assert not world.occupied[free[:, 0], free[:, 1]].any(), "a cell marked free touches a wall"
    assert world.occupied[occ[:, 0], occ[:, 1]].all(), "a cell marked occupied touches no wall"
    return len(free), len(occ)


@pytest.mark.parametrize("seed", range(40))
def test_free_never_touches_a_wall_and_occupied_always_does(seed):
    """Property over random maps (thin walls in any direction, boxes, acute triangles)."""
    rng = np.random.default_rng(1000 + seed)
    w = build_world(random_walls(rng), GridConfig(), 4.5)
    free_cells = np.argwhere(w.interior)
    for cell in free_cells[rng.choice(len(free_cells), size=8, replace=False)]:
        xy = w.frame.center_of(cell)
        sc = scan(w.index, xy, rng.uniform(0, 2 * math.pi), SensorConfig())
        n_free, _ = _check_against_truth(w, footprint(sc, w.frame))
        assert n_free > 0


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_catalogue_footprints_are_conservative(name):
    w, _ = world_of(name)
    for cell in np.argwhere(w.interior)[::37]:
        sc = scan(w.index, w.frame.center_of(cell), 0.123, SensorConfig())
        _check_against_truth(w, footprint(sc, w.frame))


def test_thin_wall_seen_end_on_is_not_mapped_free():
    w, start = world_of("two_rooms_loop")
    xy = w.frame.center_of(start)
    for theta0 in np.linspace(0, 2 * math.pi / 720, 7):
        fp = footprint(scan(w.index, xy, theta0, SensorConfig()), w.frame)
        _check_against_truth(w, fp)
        # the wall's near end (2.125, 4.125) lies in cell corners: those cells are not free
        tip = w.frame.cell_of((2.125 + 1e-3, 4.125))
        assert fp.patch[tip[0] - fp.row0, tip[1] - fp.col0] != FREE


@pytest.mark.parametrize("seed", range(4))
def test_kernel_matches_shapely_reference(seed):
    rng = np.random.default_rng(seed)
    w = build_world(random_walls(rng, size=9), GridConfig(), 2.0)
    sensor = SensorConfig(n_rays=90, max_range_m=2.0)
    cells = np.argwhere(w.interior)
    for cell in cells[rng.choice(len(cells), size=2, replace=False)]:
        sc = scan(w.index, w.frame.center_of(cell), rng.uniform(0, 6.3), sensor)
        fast = footprint(sc, w.frame)
        ref = footprint_reference(sc, w.frame)
        assert (fast.row0, fast.col0) == (ref.row0, ref.col0)
        assert np.array_equal(fast.patch, ref.patch)


def test_open_space_is_mapped_up_to_range():
    w, start = world_of("pillared_hall")
    sc = scan(w.index, w.frame.center_of(start), 0.0, SensorConfig())
    fp = footprint(sc, w.frame)
    free = fp.cells(FREE)
    d = np.hypot(*(w.frame.center_of(free) - w.frame.center_of(start)).T)
    assert d.max() > 4.0  # free cells reach nearly the full range
    assert d.max() < 4.5


def test_known_cells_never_change():
    w, start = world_of("l_room_with_door")
    grid = np.zeros(w.frame.shape, np.uint8)
    rng = np.random.default_rng(5)
    cells = np.argwhere(w.interior)
    for cell in cells[rng.choice(len(cells), size=30, replace=False)]:
        before = grid.copy()
        sc = scan(w.index, w.frame.center_of(cell), 1.0, SensorConfig())
        fp = footprint(sc, w.frame, grid)
        new_free, new_occ = integrate(grid, fp)
        known = before != UNKNOWN
        assert np.array_equal(grid[known], before[known])
        assert np.array_equal(new_free, np.argwhere((before == UNKNOWN) & (grid == FREE)))
        assert np.array_equal(new_occ, np.argwhere((before == UNKNOWN) & (grid == OCCUPIED)))
    # skipping known cells is only a saving: it certifies the same unknown cells
    sc = scan(w.index, w.frame.center_of(start), 1.0, SensorConfig())
    full = footprint(sc, w.frame)
    part = footprint(sc, w.frame, grid)
    unknown = (
        grid[
            full.row0 : full.row0 + full.patch.shape[0], full.col0 : full.col0 + full.patch.shape[1]
        ]
        == UNKNOWN
    )
    assert np.array_equal(full.patch[unknown], part.patch[unknown])


def test_compiled_integrate_equals_the_numpy_masks():
    """The compiled integration against the plain masks, patches overhanging the grid too."""
    from darepro.sim.mapping import Footprint
    from oracles import integrate_plain

    rng = np.random.default_rng(11)
    a = rng.choice([UNKNOWN, FREE, OCCUPIED], size=(40, 50), p=[0.7, 0.2, 0.1]).astype(np.uint8)
    b = a.copy()
    for row0, col0 in [(5, 7), (-6, -4), (30, 41), (-3, 20), (38, -10)]:
        patch = rng.choice([UNKNOWN, FREE, OCCUPIED], size=(15, 15)).astype(np.uint8)
        got = integrate(a, Footprint(patch, row0, col0))
        want = integrate_plain(b, Footprint(patch, row0, col0))
        assert np.array_equal(a, b)
        for x, y in zip(got, want, strict=True):
            assert x.dtype == y.dtype and np.array_equal(x, y)
    assert integrate(a, Footprint(patch, 100, 100))[0].shape == (0, 2)
