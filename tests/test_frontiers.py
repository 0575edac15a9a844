import numpy as np
import pytest

from darepro.grid import FREE, OCCUPIED, UNKNOWN
from darepro.sim.frontiers import frontier_mask, update_frontiers
from oracles import update_frontiers_plain


def test_frontier_definition_on_a_tiny_grid():
    g = np.array(
        [
            [1, 1, 1, 0],
            [1, 1, 1, 2],
            [1, 1, 2, 0],
            [2, 2, 2, 2],
        ],
        np.uint8,
    )
    unobs = np.zeros_like(g, bool)
    assert frontier_mask(g, unobs).astype(int).tolist() == [
        [0, 0, 1, 0],
        [0, 0, 1, 0],
        [0, 0, 0, 0],
        [0, 0, 0, 0],
    ]
    unobs[0, 3] = True  # an unobservable unknown cell makes no frontier
    assert frontier_mask(g, unobs)[1, 2]  # (1,2) still touches the unknown (2,3)
    unobs[2, 3] = True
    assert not frontier_mask(g, unobs).any()


@pytest.mark.parametrize("seed", range(5))
def test_local_update_equals_full_recompute(seed):
    rng = np.random.default_rng(seed)
    g = rng.choice([UNKNOWN, FREE, OCCUPIED], size=(40, 40), p=[0.5, 0.4, 0.1]).astype(np.uint8)
    unobs = (g == UNKNOWN) & (rng.random(g.shape) < 0.2)
    fr = frontier_mask(g, unobs)
    n = int(fr.sum())
    for _ in range(10):
        r0, c0 = rng.integers(0, 38, 2)
        r1, c1 = r0 + rng.integers(1, 4), c0 + rng.integers(1, 4)
        g[r0:r1, c0:c1] = FREE
        n += update_frontiers(fr, g, unobs, (r0, r1, c0, c1))
        assert np.array_equal(fr, frontier_mask(g, unobs))
        assert n == int(fr.sum())


@pytest.mark.parametrize("seed", range(6))
def test_compiled_update_equals_the_numpy_one_at_the_edges(seed):
    """The compiled adjacent8 update against the NumPy one, boxes touching every edge."""
    rng = np.random.default_rng(100 + seed)
    h, w = 23, 31
    g = rng.choice([UNKNOWN, FREE, OCCUPIED], size=(h, w), p=[0.45, 0.45, 0.1]).astype(np.uint8)
    unobs = (g == UNKNOWN) & (rng.random(g.shape) < 0.25)
    fast = frontier_mask(g, unobs)
    plain = fast.copy()
    for _ in range(40):
        r0, c0 = int(rng.integers(0, h)), int(rng.integers(0, w))
        r1, c1 = min(h, r0 + int(rng.integers(1, 9))), min(w, c0 + int(rng.integers(1, 9)))
        if rng.random() < 0.3:  # grow the box to an edge
            r0, c1 = 0, w
        g[r0:r1, c0:c1] = rng.choice([FREE, OCCUPIED, UNKNOWN], size=(r1 - r0, c1 - c0))
        unobs &= g == UNKNOWN
        box = (r0, r1, c0, c1)
        assert update_frontiers(fast, g, unobs, box) == update_frontiers_plain(plain, g, unobs, box)
        assert np.array_equal(fast, plain)
        assert np.array_equal(fast, frontier_mask(g, unobs))
