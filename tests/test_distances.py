import numpy as np
import pytest

from darepro.reference import path_lengths_reference
from darepro.sim.distances import WindowGraph, distance_field


@pytest.mark.parametrize("seed", range(8))
def test_bucket_dijkstra_matches_scikit_image(seed):
    rng = np.random.default_rng(seed)
    p = rng.random((50, 61)) < 0.7
    src = tuple(np.argwhere(p)[rng.integers(p.sum())])
    d, total, count = distance_field(p, src)
    ref = path_lengths_reference(p, src)
    finite = np.isfinite(ref)
    assert np.array_equal(np.isfinite(d), finite)
    np.testing.assert_allclose(d[finite], ref[finite], atol=1e-9)
    assert count == finite.sum()
    assert total == pytest.approx(ref[finite].sum(), rel=1e-12)


def test_graph_is_reusable_across_sources():
    rng = np.random.default_rng(3)
    p = rng.random((30, 30)) < 0.8
    g = WindowGraph(p)
    for src in np.argwhere(p)[:20]:
        a = g.distances(tuple(src))
        b = distance_field(p, tuple(src))
        assert np.array_equal(a[0], b[0]) and a[1:] == b[1:]
