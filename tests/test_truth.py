import math
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from catalogue import CATALOGUE, random_walls, world_of
from darepro.config import GridConfig
from darepro.errors import StartLocationError
from darepro.grid import GridFrame
from darepro.world.mapfile import WallMap, read_segments
from darepro.world.truth import TOUCH_EPS_M, build_world, frame_for, rasterize_segments
from oracles import rasterize_reference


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


# The numba loop that rasterised walls before the NumPy version (so that rasterising, and
# with it `darepro map-info`, imports no numba); the two must agree bit for bit, or the
# committed episodes would change.
@numba.njit(cache=False)
def _numba_rasterize_loop(seg, ox, oy, s, e, out):  # pragma: no cover - compiled
    rows, cols = out.shape
    for k in range(seg.shape[0]):
        u0 = (seg[k, 0] - ox) / s
        v0 = (seg[k, 1] - oy) / s
        u1 = (seg[k, 2] - ox) / s
        v1 = (seg[k, 3] - oy) / s
        umin = min(u0, u1)
        umax = max(u0, u1)
        c_lo = max(0, int(math.floor(umin - e)) - 1)
        c_hi = min(cols - 1, int(math.floor(umax + e)) + 1)
        for c in range(c_lo, c_hi + 1):
            a = max(umin, c - e)
            b = min(umax, c + 1 + e)
            if a > b:
                continue
            if u1 == u0:
                vlo = min(v0, v1)
                vhi = max(v0, v1)
            else:
                va = v0 + (a - u0) * (v1 - v0) / (u1 - u0)
                vb = v0 + (b - u0) * (v1 - v0) / (u1 - u0)
                vlo = min(va, vb)
                vhi = max(va, vb)
            r_lo = max(0, int(math.ceil(vlo - 1 - e)))
            r_hi = min(rows - 1, int(math.floor(vhi + e)))
            for r in range(r_lo, r_hi + 1):
                out[r, c] = True


def _numba_raster(segments, frame):
    out = np.zeros(frame.shape, dtype=np.bool_)
    seg = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
    ox, oy = frame.origin_xy
    _numba_rasterize_loop(seg, ox, oy, frame.cell_size, TOUCH_EPS_M / frame.cell_size, out)
    return out


def _hostile_segments(rng, n=400):
    """Segments on and near grid lines and corners, tiny, vertical, horizontal, outside."""
    k = rng.integers(-4, 60, size=(n, 4)).astype(np.float64) * 0.25
    jitter = rng.choice([0.0, 1e-9, -1e-9, 1e-12, 0.125, 1e-6], size=(n, 4))
    seg = k + jitter
    seg[: n // 4, 2] = seg[: n // 4, 0]  # vertical
    seg[n // 4 : n // 2, 3] = seg[n // 4 : n // 2, 1]  # horizontal
    seg[n // 2 : n // 2 + 20, 2:] = seg[n // 2 : n // 2 + 20, :2]  # points
    seg[-50:] = rng.uniform(-3.0, 17.0, size=(50, 4))  # anywhere
    return seg


@pytest.mark.parametrize("cell", [0.25, 0.1, 0.3])
def test_numpy_rasteriser_is_bit_identical_to_the_numba_loop(cell):
    repo = Path(__file__).resolve().parent.parent
    grid = GridConfig(cell_size_m=cell)
    paths = [p for p in sorted((repo / "maps").glob("*.csv")) if ".starts" not in p.name]
    cases = [read_segments(p) for p in paths]
    cases += [CATALOGUE[name]()[0] for name in CATALOGUE]
    rng = np.random.default_rng(7)
    cases += [random_walls(rng) for _ in range(5)]
    for walls in cases:
        frame = frame_for(walls, grid)
        assert np.array_equal(
            rasterize_segments(walls.segments, frame), _numba_raster(walls.segments, frame)
        ), walls.name
    frame = GridFrame((-0.5, -0.75), cell, (40, 50))  # segments partly outside the grid
    for _ in range(5):
        seg = _hostile_segments(rng)
        assert np.array_equal(rasterize_segments(seg, frame), _numba_raster(seg, frame))
    assert not rasterize_segments(np.zeros((0, 4)), frame).any()


def test_importing_the_world_imports_no_numba():
    code = (
        "import sys; import darepro.world, darepro.world.mapinfo, darepro.world.starts; "
        "print('numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
