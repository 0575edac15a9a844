"""Exact 8-connected distance fields over a local window, for distance advantage.

Distance advantage needs, for several frontier cells ``t``, the shortest-path distances
``d(t, s')`` to every reachable cell ``s'`` of the window (steps of 1 and sqrt(2) cells,
the same metric as the robot's paths). :class:`WindowGraph` computes such fields with
Dijkstra's algorithm on a bucket queue (Dial's algorithm with buckets one cell wide): every
edge weighs at least one bucket width, so a cell's distance is final when its bucket comes
up, and no heap is needed. The result is exact (the tests compare it with scikit-image's
minimum-cost path); only the order of float additions differs, by rounding.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray


class WindowGraph:
    """The passable cells of one window, padded for fast repeated searches.

    Parameters
    ----------
    passable : ndarray of shape (h, w), bool
        Cells a path may use.
    connectivity : int
        8 (steps 1 and sqrt 2, the paper protocol) or 4 (unit steps only).

    """

    def __init__(self, passable: NDArray[np.bool_], connectivity: int = 8) -> None:
        h, w = passable.shape
        self.shape = (h, w)
        pw = w + 2
        pad = np.zeros((h + 2, pw), dtype=np.bool_)
        pad[1:-1, 1:-1] = passable
        self._passable = pad.ravel()
        self._width = pw
        n = pad.size
        self._buckets = np.zeros((3, n), dtype=np.int64)
        self._ortho = np.array([-pw, -1, 1, pw], dtype=np.int64)
        self._diag = np.array([-pw - 1, -pw + 1, pw - 1, pw + 1], dtype=np.int64)
        if connectivity == 4:
            self._diag = np.zeros(0, dtype=np.int64)

    def distances(self, source: tuple[int, int]) -> tuple[NDArray[np.float64], float, int]:
        """Return shortest 8-connected path lengths (cells) from ``source``.

        Parameters
        ----------
        source : tuple of int
            ``(row, col)`` in the window; must be passable.

        Returns
        -------
        dist : ndarray of shape (h, w), float64
            Lengths in cells; ``inf`` where unreachable.
        total : float
            Sum of ``dist`` over the reachable cells.
        count : int
            Number of reachable cells (including the source).

        """
        h, w = self.shape
        dist = np.full(self._passable.shape[0], np.inf)
        src = (source[0] + 1) * self._width + source[1] + 1
        total, count = _bucket_kernel(
            self._passable, src, dist, self._buckets, self._ortho, self._diag
        )
        return dist.reshape(h + 2, w + 2)[1:-1, 1:-1], float(total), int(count)


def distance_field(
    passable: NDArray[np.bool_], source: tuple[int, int]
) -> tuple[NDArray[np.float64], float, int]:
    """Return shortest 8-connected path lengths from ``source`` over ``passable`` cells.

    One-off form of :meth:`WindowGraph.distances` (see there for the returns).

    Examples
    --------
    >>> p = np.ones((2, 3), bool)
    >>> d, total, n = distance_field(p, (0, 0))
    >>> np.round(d, 3).tolist(), n
    ([[0.0, 1.0, 2.0], [1.0, 1.414, 2.414]], 6)

    """
    return WindowGraph(passable).distances(source)


@numba.njit(cache=True)
def _bucket_kernel(
    passable: NDArray[np.bool_],
    src: int,
    dist: NDArray[np.float64],
    buckets: NDArray[np.int64],
    ortho: NDArray[np.int64],
    diag: NDArray[np.int64],
) -> tuple[float, int]:  # pragma: no cover - compiled
    """Dial's algorithm; a popped cell whose distance fell into an earlier bucket is stale."""
    sqrt2 = math.sqrt(2.0)
    counts = np.zeros(3, dtype=np.int64)
    dist[src] = 0.0
    buckets[0, 0] = src
    counts[0] = 1
    k = 0
    total = 0.0
    count = 0
    while counts[0] + counts[1] + counts[2] > 0:
        b = k % 3
        i = 0
        while i < counts[b]:
            u = buckets[b, i]
            i += 1
            du = dist[u]
            if int(du) != k:
                continue  # settled from an earlier bucket
            total += du
            count += 1
            for q in range(4):
                v = u + ortho[q]
                if passable[v]:
                    nd = du + 1.0
                    old = dist[v]
                    if nd < old:
                        dist[v] = nd
                        nb = int(nd)
                        if old == math.inf or int(old) != nb:
                            s = nb % 3
                            buckets[s, counts[s]] = v
                            counts[s] += 1
            for q in range(diag.shape[0]):
                v = u + diag[q]
                if passable[v]:
                    nd = du + sqrt2
                    old = dist[v]
                    if nd < old:
                        dist[v] = nd
                        nb = int(nd)
                        if old == math.inf or int(old) != nb:
                            s = nb % 3
                            buckets[s, counts[s]] = v
                            counts[s] += 1
        counts[b] = 0
        k += 1
    return total, count
