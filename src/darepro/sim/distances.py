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

from darepro.sim.predictions import Window


class WindowGraph:
    """The passable cells of one window, padded for fast repeated searches.

    Parameters
    ----------
    passable : ndarray of shape (h, w), bool
        Cells a path may use.
    connectivity : int
        8 (steps 1 and sqrt 2, the paper protocol) or 4 (unit steps only).

    Attributes
    ----------
    passable : ndarray of shape ((h + 2) * (w + 2),), bool
        The cells, padded by one blocked cell all round, flat (row-major, width
        :attr:`width`).
    blank : ndarray of the same shape, float64
        A search's starting distances: ``inf`` where a path may go, ``-inf`` elsewhere
        (walls and the padding), so that no relaxation ever improves a cell it may not
        enter (:func:`dial`).
    buckets : ndarray of shape (3, (h + 2) * (w + 2)), int64
        Work array of :func:`dial`.
    ortho, diag : ndarray of shape (4,) or (0,), int64
        Flat offsets of the orthogonal and diagonal steps (no diagonal at connectivity 4).

    """

    def __init__(self, passable: NDArray[np.bool_], connectivity: int = 8) -> None:
        h, w = passable.shape
        self.shape = (h, w)
        pw = w + 2
        pad = np.zeros((h + 2, pw), dtype=np.bool_)
        pad[1:-1, 1:-1] = passable
        self.passable = pad.ravel()
        self.blank = np.where(self.passable, np.inf, -np.inf)
        self.width = pw
        n = pad.size
        self.buckets = np.empty((3, n), dtype=np.int64)  # written before read
        self.ortho = np.array([-pw, -1, 1, pw], dtype=np.int64)
        self.diag = np.array([-pw - 1, -pw + 1, pw - 1, pw + 1], dtype=np.int64)
        if connectivity == 4:
            self.diag = np.zeros(0, dtype=np.int64)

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
        dist = self.blank.copy()
        src = (source[0] + 1) * self.width + source[1] + 1
        total, count = dial(src, dist, self.buckets, self.ortho, self.diag, self.passable, -1)
        np.abs(dist, out=dist)  # the walls' -inf back to inf (every length is >= 0)
        return dist.reshape(h + 2, w + 2)[1:-1, 1:-1], float(total), int(count)


class RestrictedGraph(WindowGraph):
    """Distances over a whole grid's passable cells, averaged over one window's cells only.

    Distance advantage under ``prediction_extent = "all"``: paths may leave the window, R
    stays inside it. :meth:`distances` returns the full-grid field with ``inf`` outside the
    window, and the sum and count over the reachable window cells, so ``total / count`` is
    the mean over R.

    Parameters
    ----------
    passable : ndarray of shape (H, W), bool
    window : Window
        The cells averaged over.
    connectivity : int

    Attributes
    ----------
    watched : ndarray of shape ((H + 2) * (W + 2),), bool
        The window, padded like the graph (the cells :func:`dial` may stop at).

    """

    def __init__(self, passable: NDArray[np.bool_], window: Window, connectivity: int) -> None:
        super().__init__(passable, connectivity)
        self._inside = np.zeros(passable.shape, dtype=np.bool_)
        self._inside[window.slices()] = True
        watched = np.zeros((passable.shape[0] + 2, self.width), dtype=np.bool_)
        watched[1:-1, 1:-1] = self._inside
        self.watched = watched.ravel()

    def distances(self, source: tuple[int, int]) -> tuple[NDArray[np.float64], float, int]:
        """Return the distances from ``source`` (``inf`` outside the window), sum and count."""
        dist, _, _ = super().distances(source)
        keep = self._inside & np.isfinite(dist)
        out = np.where(keep, dist, np.inf)
        return out, float(out[keep].sum()), int(keep.sum())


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
def dial(
    src: int,
    dist: NDArray[np.float64],
    buckets: NDArray[np.int64],
    ortho: NDArray[np.int64],
    diag: NDArray[np.int64],
    watched: NDArray[np.bool_],
    stop_after: int,
) -> tuple[float, int]:  # pragma: no cover - compiled
    """Dial's algorithm from padded flat cell ``src``; return the settled cells' sum and count.

    The compiled search of :class:`WindowGraph` (its arrays are the arguments), public for
    compiled callers that search one graph many times (distance advantage's branch and
    bound). A popped cell whose distance fell into an earlier bucket is stale. ``dist``
    must come in as the graph's :attr:`~WindowGraph.blank`: ``inf`` on the passable cells,
    ``-inf`` on the others, which no path length is below, so a relaxation needs no
    separate passability test; they leave ``-inf``.
    The search stops once ``stop_after`` cells of ``watched`` have settled; with
    ``stop_after < 0`` it runs to the end. Edge lengths (1 and sqrt 2) are at
    least the bucket width, so a cell is final when it is popped from its bucket: every
    settled cell has the distance a complete search gives it, to the bit (the operations
    before the stop are the same ones). Cells not yet settled hold tentative values, and
    ``total`` and ``count`` cover the settled cells only.
    """
    sqrt2 = math.sqrt(2.0)
    o0, o1, o2, o3 = ortho[0], ortho[1], ortho[2], ortho[3]
    diagonal = diag.shape[0] == 4
    e0, e1, e2, e3 = (diag[0], diag[1], diag[2], diag[3]) if diagonal else (0, 0, 0, 0)
    watched_settled = 0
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
            if stop_after >= 0 and watched[u]:
                watched_settled += 1
                if watched_settled == stop_after:
                    return total, count
            # the eight relaxations written out: each gets its own branches, which the
            # processor predicts per direction
            nd = du + 1.0
            v = u + o0
            old = dist[v]
            if nd < old:
                dist[v] = nd
                nb = int(nd)
                if old == math.inf or int(old) != nb:
                    s = nb % 3
                    buckets[s, counts[s]] = v
                    counts[s] += 1
            v = u + o1
            old = dist[v]
            if nd < old:
                dist[v] = nd
                nb = int(nd)
                if old == math.inf or int(old) != nb:
                    s = nb % 3
                    buckets[s, counts[s]] = v
                    counts[s] += 1
            v = u + o2
            old = dist[v]
            if nd < old:
                dist[v] = nd
                nb = int(nd)
                if old == math.inf or int(old) != nb:
                    s = nb % 3
                    buckets[s, counts[s]] = v
                    counts[s] += 1
            v = u + o3
            old = dist[v]
            if nd < old:
                dist[v] = nd
                nb = int(nd)
                if old == math.inf or int(old) != nb:
                    s = nb % 3
                    buckets[s, counts[s]] = v
                    counts[s] += 1
            if diagonal:
                nd = du + sqrt2
                v = u + e0
                old = dist[v]
                if nd < old:
                    dist[v] = nd
                    nb = int(nd)
                    if old == math.inf or int(old) != nb:
                        s = nb % 3
                        buckets[s, counts[s]] = v
                        counts[s] += 1
                v = u + e1
                old = dist[v]
                if nd < old:
                    dist[v] = nd
                    nb = int(nd)
                    if old == math.inf or int(old) != nb:
                        s = nb % 3
                        buckets[s, counts[s]] = v
                        counts[s] += 1
                v = u + e2
                old = dist[v]
                if nd < old:
                    dist[v] = nd
                    nb = int(nd)
                    if old == math.inf or int(old) != nb:
                        s = nb % 3
                        buckets[s, counts[s]] = v
                        counts[s] += 1
                v = u + e3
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


@numba.njit(cache=True)
def pairwise_sum(a: NDArray[np.float64], lo: int, n: int) -> float:  # pragma: no cover
    """Return ``a[lo:lo + n].sum()`` as NumPy computes it, to the bit (compiled).

    NumPy adds a contiguous float64 array pairwise: blocks of at most 128 values in eight
    interleaved partial sums, larger ones split in halves at a multiple of 8 and the two
    halves' sums added (``pairwise_sum`` in NumPy's ``loops_utils.h.src``). The halving
    runs on an explicit stack, not by recursion (a recursive function is best not cached by
    numba). ``tests/test_distances.py`` compares the two on arrays of 0 to 60000 values.
    """
    if n <= 128:
        return _pairwise_block(a, lo, n)
    # post-order walk of the halving tree: frames (lo, n, children pushed), partial sums
    f_lo = np.empty(64, dtype=np.int64)
    f_n = np.empty(64, dtype=np.int64)
    f_state = np.empty(64, dtype=np.int64)
    sums = np.empty(64, dtype=np.float64)
    top = 0
    n_sums = 0
    f_lo[0], f_n[0], f_state[0] = lo, n, 0
    while top >= 0:
        m = f_n[top]
        if m <= 128:
            sums[n_sums] = _pairwise_block(a, f_lo[top], m)
            n_sums += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if f_state[top] == 0:
            f_state[top] = 1
            top += 1
            f_lo[top], f_n[top], f_state[top] = f_lo[top - 1], half, 0
        elif f_state[top] == 1:
            f_state[top] = 2
            top += 1
            f_lo[top], f_n[top], f_state[top] = f_lo[top - 1] + half, m - half, 0
        else:
            n_sums -= 1
            sums[n_sums - 1] = sums[n_sums - 1] + sums[n_sums]
            top -= 1
    return sums[0]


@numba.njit(cache=True)
def _pairwise_block(a: NDArray[np.float64], lo: int, n: int) -> float:  # pragma: no cover
    """NumPy's sum of at most 128 values: eight interleaved partial sums, then the rest."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    m = n - n % 8
    while i < m:
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res
