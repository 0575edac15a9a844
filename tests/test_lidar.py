import math

import numpy as np
import pytest

from catalogue import random_walls, world_of
from darepro.config import GridConfig, SensorConfig
from darepro.sim.lidar import first_ray_angle, scan
from darepro.world.truth import build_world
from oracles import scan_reference


def _free_points(world, rng, k):
    free = np.argwhere(world.interior)
    pick = free[rng.choice(len(free), size=k, replace=False)]
    return world.frame.center_of(pick)


@pytest.mark.parametrize("seed", range(6))
def test_scan_matches_shapely_reference(seed):
    rng = np.random.default_rng(seed)
    w = build_world(random_walls(rng), GridConfig(), 4.5)
    sensor = SensorConfig(n_rays=180)
    for xy in _free_points(w, rng, 3):
        theta0 = rng.uniform(0, 2 * math.pi)
        fast = scan(w.index, xy, theta0, sensor)
        ref = scan_reference(w.walls.segments, xy, theta0, 180, 4.5)
        assert np.array_equal(fast.hit, ref.hit)
        np.testing.assert_allclose(fast.ranges, ref.ranges, atol=1e-9)
        np.testing.assert_allclose(fast.hit_xy[fast.hit], ref.hit_xy[ref.hit], atol=1e-7)


def test_max_range_beams_report_no_hit():
    w, start = world_of("corridor")  # 30 m long: beams along the corridor see nothing
    sc = scan(w.index, w.frame.center_of(start), 0.0, SensorConfig())
    along = np.abs(np.sin(sc.angles)) < 0.05
    assert not sc.hit[along & (np.cos(sc.angles) > 0)].any()
    assert np.all(sc.ranges[~sc.hit] == 4.5)
    assert np.all(np.isnan(sc.hit_xy[~sc.hit]))
    assert np.all(sc.ranges[sc.hit] < 4.5)


def test_head_on_range_equals_thin_ray_intersection():
    w, start = world_of("small_room")  # walls at x = 0, 4 and y = 0, 3
    xy = w.frame.center_of(start)
    sc = scan(w.index, xy, 0.0, SensorConfig())
    assert sc.ranges[0] == pytest.approx(4.0 - xy[0], abs=1e-12)  # beam 0 points along +x
    assert sc.ranges[180] == pytest.approx(3.0 - xy[1], abs=1e-12)  # beam 180 along +y


def test_thin_wall_seen_end_on_is_hit():
    w, start = world_of("two_rooms_loop")  # a zero-thickness wall starts 1 m ahead, pointing at us
    xy = w.frame.center_of(start)
    for theta0 in (0.0, math.pi / 720, 0.3 * math.pi / 360):
        sc = scan(w.index, xy, theta0, SensorConfig())
        assert sc.ranges.min() <= 1.0 + 1e-12
        j = int(np.argmin(np.abs(np.angle(np.exp(1j * sc.angles)))))
        assert sc.hit[j] and sc.ranges[j] == pytest.approx(1.0)


def test_candidates_do_not_change_the_scan():
    rng = np.random.default_rng(9)
    w = build_world(random_walls(rng, size=30), GridConfig(), 4.5)
    all_idx = np.arange(len(w.walls))
    for xy in _free_points(w, rng, 10):
        a = scan(w.index, xy, 0.1, SensorConfig())

        class Everything:
            segments = w.index.segments

            @staticmethod
            def candidates(x, y):
                return all_idx

        b = scan(Everything, xy, 0.1, SensorConfig())
        assert np.array_equal(a.ranges, b.ranges)


def test_first_ray_angle_depends_on_seed_only():
    assert first_ray_angle(3) == first_ray_angle(3)
    assert first_ray_angle(3) != first_ray_angle(4)
    assert 0 <= first_ray_angle(123) < 2 * math.pi
