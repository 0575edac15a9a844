import numpy as np
import pytest

from darepro.grid import GridFrame


def test_cell_centre_round_trip():
    f = GridFrame((-3.0, 7.5), 0.25, (40, 60))
    rng = np.random.default_rng(0)
    cells = np.stack([rng.integers(0, 40, 500), rng.integers(0, 60, 500)], axis=1)
    assert np.array_equal(f.cell_of(f.center_of(cells)), cells)


def test_points_map_to_the_cell_containing_them():
    f = GridFrame((0.0, 0.0), 0.5, (4, 4))
    assert f.cell_of([0.49, 1.01]).tolist() == [2, 0]  # row from y, column from x
    assert f.cell_of([0.5, 0.0]).tolist() == [0, 1]  # a shared edge belongs to the upper/right cell


def test_flat_round_trip_and_contains():
    f = GridFrame((0.0, 0.0), 1.0, (3, 5))
    cells = np.array([[0, 0], [2, 4], [1, 3]])
    assert np.array_equal(f.unflat(f.flat(cells)), cells)
    assert f.contains([[2, 4], [3, 0], [-1, 2]]).tolist() == [True, False, False]


@pytest.mark.parametrize("s", [0.1, 0.25, 1.0])
def test_extent_matches_shape(s):
    f = GridFrame((1.0, 2.0), s, (10, 20))
    x0, x1, y0, y1 = f.extent_xy
    assert (x1 - x0, y1 - y0) == pytest.approx((20 * s, 10 * s))


def test_one_cell_and_one_point_give_the_batch_result_to_the_bit():
    # center_of and cell_of take a scalar path for a single cell or point (the episode's
    # hot path); it must agree with the array path exactly, on odd origins and sizes too.
    rng = np.random.default_rng(8)
    for origin, size in (((0.0, 0.0), 0.25), ((-3.1, 7.7), 0.1), ((1e3, -2e3), 0.3)):
        f = GridFrame(origin, size, (50, 70))
        cells = rng.integers(-5, 75, size=(200, 2))
        batch = f.center_of(cells)
        for k, (r, c) in enumerate(cells.tolist()):
            assert f.center_of((r, c)).tobytes() == batch[k].tobytes()
            assert f.center_of(cells[k]).tobytes() == batch[k].tobytes()
        pts = batch + rng.uniform(-0.6, 0.6, size=batch.shape) * size
        pts[:20] = batch[:20]  # centres and, below, cell edges exactly
        pts[20:40] = np.asarray(origin) + rng.integers(-3, 60, size=(20, 2)) * size
        idx = f.cell_of(pts)
        for k in range(len(pts)):
            one = f.cell_of(pts[k].copy())
            assert one.dtype == np.int64 and one.tolist() == idx[k].tolist()
