"""The lidar's segment index: the grid walk gives the STRtree query's index, array for array.

``truth.build_segment_index`` finds the (bucket, segment) pairs within reach by walking
each segment's band of buckets and deciding the pairs by their float64 distance, leaving
the near-ties to GEOS; ``oracles.segment_index_reference`` is the former shapely STRtree
query of every bucket. The committed episodes depend on the index's order (the lidar
visits the candidates in it), so the two must be equal, not merely equivalent.
"""

from __future__ import annotations

import numpy as np
import pytest

from catalogue import CATALOGUE, random_walls
from darepro.config import GridConfig
from darepro.grid import GridFrame
from darepro.world import load_map
from darepro.world.mapfile import WallMap
from darepro.world.truth import _segment_box_distance, build_segment_index, frame_for
from oracles import segment_index_reference


def assert_same_index(segments, frame, reach, bucket=1.0):
    fast = build_segment_index(segments, frame, reach, bucket)
    ref = segment_index_reference(segments, frame, reach, bucket)
    assert fast.shape == ref.shape and fast.origin_xy == ref.origin_xy
    np.testing.assert_array_equal(fast.starts, ref.starts)
    np.testing.assert_array_equal(fast.items, ref.items)
    assert fast.items.dtype == ref.items.dtype == np.int64
    return fast


@pytest.mark.parametrize("name", ["maze", "office", "cave"])
@pytest.mark.parametrize("reach", [4.5, 1.5])
def test_committed_maps_index_as_the_strtree_does(name, reach):
    walls = load_map(f"maps/{name}.csv")
    index = assert_same_index(walls.segments, frame_for(walls, GridConfig()), reach)
    assert len(index.items) > len(walls)  # not trivially empty


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_catalogue_maps_index_as_the_strtree_does(name):
    walls, _ = CATALOGUE[name]()
    assert_same_index(walls.segments, frame_for(walls, GridConfig()), 4.5)


@pytest.mark.parametrize("seed", range(6))
def test_ties_on_the_bucket_lattice_are_decided_as_geos_decides_them(seed):
    """Walls on the 0.25 m lattice lie exactly 4.5 m (or 1.5 m) from many bucket edges, and
    45-degree walls through lattice points meet bucket corners at exact distances."""
    rng = np.random.default_rng(seed)
    n = 150
    a = rng.integers(0, 80, (n, 2)) * 0.25
    kind = rng.integers(0, 3, n)
    length = rng.integers(1, 24, n) * 0.25
    b = a.copy()
    b[kind == 0, 0] += length[kind == 0]  # horizontal
    b[kind == 1, 1] += length[kind == 1]  # vertical
    b[kind == 2] += length[kind == 2, None]  # 45 degrees
    seg = np.concatenate([a, b], axis=1)
    walls = WallMap(seg, "lattice")
    frame = frame_for(walls, GridConfig())
    for reach in (4.5, 1.5, 1.0, 0.5):
        assert_same_index(seg, frame, reach)


@pytest.mark.parametrize("seed", range(4))
def test_random_walls_and_buckets_index_as_the_strtree_does(seed):
    rng = np.random.default_rng(100 + seed)
    walls = random_walls(rng, size=40)
    frame = frame_for(walls, GridConfig())
    for reach, bucket in ((4.5, 1.0), (2.0, 0.5), (0.3, 2.0), (7.0, 3.0)):
        assert_same_index(walls.segments, frame, reach, bucket)


def test_walls_outside_the_frame_and_degenerate_ones():
    """Segments beyond the buckets (a prediction map's frame is the true map's), points and
    segments along bucket edges are indexed as the reference indexes them."""
    frame = GridFrame((0.0, 0.0), 0.25, (40, 40))  # 10 x 10 m, 100 buckets
    seg = np.array(
        [
            [-20.0, -20.0, -19.0, -20.0],  # far outside: in no bucket
            [-3.0, 5.0, -2.0, 5.0],  # outside, within reach of the first column
            [3.0, 3.0, 3.0, 3.0],  # a point
            [0.0, 4.0, 10.0, 4.0],  # along a row of bucket edges
            [12.0, -3.0, 15.0, 20.0],  # steep, partly outside
        ]
    )
    assert_same_index(seg, frame, 4.5)
    assert_same_index(seg[:0], frame, 4.5)


def test_segment_box_distance_against_shapely():
    import shapely

    rng = np.random.default_rng(7)
    seg = rng.uniform(-3, 4, (500, 4))
    x0 = rng.uniform(-1, 1, 500)
    y0 = rng.uniform(-1, 1, 500)
    d = _segment_box_distance(seg, x0, y0, x0 + 1.0, y0 + 1.0)
    ref = shapely.distance(
        shapely.box(x0, y0, x0 + 1.0, y0 + 1.0), shapely.linestrings(seg.reshape(-1, 2, 2))
    )
    np.testing.assert_allclose(d, ref, rtol=0, atol=1e-12)
    assert (d == 0).any() and (d > 0).any()
