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
