import math

import numpy as np
import pytest

from catalogue import world_of
from darepro.grid import FREE, OCCUPIED, UNKNOWN
from darepro.sim.predictions import (
    Window,
    local_window,
    predict,
    window_half_cells,
)
from oracles import predict_plain, within_range_of_known_plain


def _partial_map(world, rng):
    g = np.zeros(world.frame.shape, np.uint8)
    known = rng.random(g.shape) < 0.3
    g[known & world.occupied] = OCCUPIED
    g[known & ~world.occupied] = FREE
    return g


def test_window_is_centred_and_clipped():
    assert window_half_cells(30.0, 0.25) == 60
    w = local_window((100, 100), (500, 500), 60)
    assert (w.r1 - w.r0, w.c1 - w.c0) == (121, 121) and w.r0 == 40
    assert local_window((5, 495), (500, 500), 60) == Window(0, 66, 435, 500)


def test_c_p_zero_leaves_the_map_unchanged():
    w, _ = world_of("pillared_hall")
    g = _partial_map(w, np.random.default_rng(0))
    win = local_window((20, 30), g.shape, 60)
    out, mask = predict(g, w.occupied, win, 0.0)
    assert np.array_equal(out, g[win.slices()]) and not mask.any()


def test_c_p_inf_fills_the_whole_window_and_nothing_outside():
    w, _ = world_of("corridor")  # 30 m long: a 10 m window covers a third of it
    g = _partial_map(w, np.random.default_rng(1))
    before = g.copy()
    win = local_window((4, 60), g.shape, window_half_cells(10.0, 0.25))
    out, mask = predict(g, w.occupied, win, math.inf)
    assert np.array_equal(g, before)  # the robot's map is not modified
    assert not (out == UNKNOWN).any()
    truth = np.where(w.occupied, OCCUPIED, FREE)[win.slices()]
    assert np.array_equal(out, truth)  # known cells are never wrong, the rest is the truth
    assert mask.sum() == (before[win.slices()] == UNKNOWN).sum()


@pytest.mark.parametrize("c_p", [1.0, 2.0, 5.0])
def test_c_p_limits_predictions_to_the_range_of_known_space(c_p):
    w, _ = world_of("pillared_hall")
    g = np.zeros(w.frame.shape, np.uint8)
    g[20, 20] = FREE  # a single known cell
    win = local_window((20, 20), g.shape, 30)
    _, mask = predict(g, w.occupied, win, c_p)
    rr, cc = np.nonzero(mask)
    d = np.hypot(rr + win.r0 - 20, cc + win.c0 - 20)
    assert (
        d.max() <= c_p
        and mask.sum() == np.count_nonzero(np.hypot(*np.mgrid[-30:31, -30:31]) <= c_p) - 1
    )


def test_predictions_come_from_the_prediction_environment():
    w, _ = world_of("small_room")
    g = np.zeros(w.frame.shape, np.uint8)
    other = np.zeros_like(w.occupied)  # a prediction environment with no walls
    out, mask = predict(g, other, local_window((5, 5), g.shape, 50), math.inf)
    assert (out == FREE).all() and mask.all()


def test_range_of_known_space_equals_scipy_s_distance_transform():
    """The compiled transform marks exactly the cells SciPy's puts within c_p."""
    from darepro.sim.predictions import _within_range_of_known

    rng = np.random.default_rng(1)
    for _ in range(80):
        h, w = int(rng.integers(3, 70)), int(rng.integers(3, 70))
        density = rng.choice([0.0, 0.002, 0.03, 0.3, 1.0])
        known = rng.random((h, w)) < density
        grid = np.where(known, rng.integers(1, 3, (h, w)), 0).astype(np.uint8)
        r0, c0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        win = Window(r0, int(rng.integers(r0 + 1, h + 1)), c0, int(rng.integers(c0 + 1, w + 1)))
        for c_p in (0.5, 1.0, math.sqrt(2.0), 2.2, 5.0, math.sqrt(50.0), 20.0, 63.7):
            want = within_range_of_known_plain(grid, win, c_p)
            assert np.array_equal(_within_range_of_known(grid, win, c_p), want), (c_p, win)


@pytest.mark.parametrize("c_p", [0.0, 1.0, 2.5, 7.0, math.inf])
def test_compiled_prediction_equals_the_numpy_one(c_p):
    rng = np.random.default_rng(int(c_p * 10) if math.isfinite(c_p) else 99)
    for density in (0.0, 0.05, 0.4, 1.0):  # no known cell at all, ..., everything known
        g = (rng.random((40, 50)) < density).astype(np.uint8) * rng.integers(1, 3, (40, 50))
        g = g.astype(np.uint8)
        occ = rng.random((40, 50)) < 0.3
        for robot, half in (((20, 25), 6), ((0, 0), 9), ((39, 49), 30), ((5, 47), 4)):
            win = local_window(robot, g.shape, half)
            got, got_mask = predict(g, occ, win, c_p)
            want, want_mask = predict_plain(g, occ, win, c_p)
            assert got.dtype == want.dtype and got_mask.dtype == want_mask.dtype
            assert np.array_equal(got, want) and np.array_equal(got_mask, want_mask)
