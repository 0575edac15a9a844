import numpy as np
import pytest

from darepro.sim.distances import WindowGraph, distance_field
from oracles import path_lengths_reference


@pytest.mark.parametrize("seed", range(8))
def test_bucket_dijkstra_matches_scikit_image(seed):
    rng = np.random.default_rng(seed)
    p = rng.random((50, 61)) < 0.7
    src = tuple(np.argwhere(p)[rng.integers(p.sum())])
    d, total, count = distance_field(p, src)
    ref = path_lengths_reference(p, src)
    finite = np.isfinite(ref)
    assert np.array_equal(np.isfinite(d), finite)
    assert np.all(d[~finite] == np.inf)  # walls read inf, not the search's starting -inf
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


def test_pairwise_sum_is_numpys_sum_to_the_bit():
    from darepro.sim.distances import pairwise_sum

    rng = np.random.default_rng(3)
    sizes = [*range(0, 300), *rng.integers(300, 60_000, 60).tolist()]
    for n in sizes:
        a = rng.random(n + 5) * rng.choice([1.0, 100.0, 1e6])
        assert pairwise_sum(a, 5, n) == a[5:].sum(), n
    # and the order matters: a plain running sum differs somewhere
    a = rng.random(10_000)
    assert pairwise_sum(a, 0, a.size) != float(np.cumsum(a)[-1])


def test_a_search_stopped_when_its_watched_cells_settle_gives_them_their_final_distance():
    from darepro.sim.distances import dial

    rng = np.random.default_rng(5)
    for _ in range(20):
        p = rng.random((40, 50)) > 0.25
        g = WindowGraph(p)
        src = int(rng.choice(np.flatnonzero(g.passable)))
        full = g.blank.copy()
        dial(src, full, g.buckets, g.ortho, g.diag, g.passable, -1)
        watched = np.zeros_like(g.passable)
        watched.reshape(42, 52)[5:20, 10:30] = True
        reached = watched & np.isfinite(full)
        part = g.blank.copy()
        n = int(reached.sum())
        dial(src, part, g.buckets, g.ortho, g.diag, watched, n)
        assert np.array_equal(part[reached], full[reached])
        if n and reached.sum() < np.isfinite(full).sum():
            assert np.isinf(part).sum() >= np.isinf(full).sum()  # it stopped no later
