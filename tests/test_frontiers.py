import numpy as np
import pytest

from darepro.grid import FREE, OCCUPIED, UNKNOWN
from darepro.sim.frontiers import frontier_mask, update_frontiers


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
