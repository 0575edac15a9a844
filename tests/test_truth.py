import numpy as np
import pytest

from catalogue import CATALOGUE, random_walls, world_of
from darepro.config import GridConfig
from darepro.errors import StartLocationError
from darepro.grid import GridFrame
from darepro.reference import rasterize_reference
from darepro.world.mapfile import WallMap
from darepro.world.truth import build_world, frame_for, rasterize_segments


@pytest.mark.parametrize("seed", range(8))
def test_rasterisation_matches_shapely_reference(seed):
    rng = np.random.default_rng(seed)
    walls = random_walls(rng)
    frame = frame_for(walls, GridConfig())
    assert np.array_equal(
        rasterize_segments(walls.segments, frame), rasterize_reference(walls.segments, frame)
    )


def test_grid_aligned_walls_touch_cells_on_both_sides():
    f = GridFrame((0.0, 0.0), 0.25, (8, 8))
    occ = rasterize_segments(np.array([[0.5, 0.6, 1.5, 0.6], [1.0, 0.1, 1.0, 0.3]]), f)
    # y = 0.6 lies inside row 2; the end points x = 0.5 and 1.5 are grid lines, so the
    # cells whose closed squares end there touch the wall too.
    assert occ[2, 1:7].all() and occ[2].sum() == 6
    assert occ[0, 3] and occ[0, 4] and occ[1, 3] and occ[1, 4]  # x = 1.0 is a grid line


def test_interior_excludes_outside_and_walls():
    w, start = world_of("l_room_with_door")
    assert w.interior[start]
    assert not (w.interior & w.occupied).any()
    border = np.concatenate([w.interior[0], w.interior[-1], w.interior[:, 0], w.interior[:, -1]])
    assert not border.any()
    # L room area 12*8 - 6*4 = 72 m2 plus side room 16 m2, less the wall cells
    assert 70 < w.interior_area_m2 < 88


def test_margin_surrounds_bounding_box():
    walls = WallMap(np.array([[0.1, 0.1, 5.0, 0.1], [5.0, 0.1, 5.0, 3.0]]))
    f = frame_for(walls, GridConfig(margin_m=1.0))
    x0, x1, y0, y1 = f.extent_xy
    assert x0 <= 0.1 - 1.0 and y0 <= 0.1 - 1.0 and x1 >= 6.0 and y1 >= 4.0


@pytest.mark.parametrize(
    ("xy", "match"),
    [
        ((0.0, 0.0), "touches a wall"),
        ((-0.8, -0.8), "outside the walls"),
        ((500.0, 1.0), "outside the grid"),
    ],
)
def test_bad_start_locations(xy, match):
    w, _ = world_of("small_room")
    cell = tuple(int(v) for v in w.frame.cell_of(xy))
    with pytest.raises(StartLocationError, match=match):
        w.check_start(cell)


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_catalogue_starts_are_interior(name):
    w, start = world_of(name)
    assert w.check_start(start) == start


def test_segment_index_lists_every_wall_in_reach():
    rng = np.random.default_rng(3)
    walls = random_walls(rng, size=30)
    w = build_world(walls, GridConfig(), reach_m=4.5)
    import shapely

    lines = shapely.linestrings(walls.segments.reshape(-1, 2, 2))
    for _ in range(200):
        x, y = rng.uniform(0, 30, 2)
        near = set(np.flatnonzero(shapely.distance(lines, shapely.Point(x, y)) < 4.5).tolist())
        assert near <= set(w.index.candidates(x, y).tolist())
