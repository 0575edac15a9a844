"""A SearchResult never returns another search's numbers: stale reads raise."""

import numpy as np
import pytest

from darepro.grid import FREE
from darepro.sim.paths import PathSearch, StaleSearchError, clearance, wall_penalty


def _grid():
    g = np.full((5, 9), FREE, np.uint8)
    return g == FREE, wall_penalty(clearance(g, 8), 8)


def test_a_result_goes_stale_at_the_next_search_and_detached_copies_stay_valid():
    free, pen = _grid()
    search = PathSearch(free.shape)
    a = search.search((2, 0), free, pen)
    kept = a.detached()
    path_a = a.path_to(2 * 9 + 8)
    assert a.valid and float(a.length(2 * 9 + 8)) == 8.0
    b = search.search((2, 8), free, pen)
    assert not a.valid and b.valid
    for read in (lambda: a.length(0), lambda: a.path_to(0), lambda: a.pred, lambda: a.n_orth):
        with pytest.raises(StaleSearchError, match=r"read after search \d+ replaced it"):
            read()
    assert len(a.settled) == free.size  # its own arrays stay readable
    assert np.array_equal(kept.path_to(2 * 9 + 8), path_a)
    assert float(kept.length(2 * 9 + 8)) == 8.0
    assert float(b.length(2 * 9)) == 8.0
