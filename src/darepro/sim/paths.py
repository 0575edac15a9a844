"""Shortest 8-connected paths through known free cells, with the paper's tie-breaking.

Paths step between 8-adjacent free cells; an orthogonal step is one cell long and a
diagonal step sqrt(2) cells (paper, Section V-B). Among equally short paths the one that
keeps most distance from walls is chosen. Exactly:

1. **Length** first: ``n_orth + sqrt(2) * n_diag``. Step counts are kept as integers, so
   equal lengths compare equal exactly and different lengths never tie by rounding.
2. **Wall penalty** second: the sum, over every cell the path enters, of
   ``round(16 * (K - min(clearance, K)))``, where ``clearance`` is the Euclidean distance
   (cells) from the cell to the nearest cell that is not known free, and ``K`` is
   :attr:`~darepro.config.PathConfig.clearance_cap_cells`. Integer sums, so exact.
3. **Settle order** last: the search (Dijkstra's algorithm on the pair above) pops cells in
   increasing ``(length, penalty, row-major index)``; a cell keeps the first predecessor that
   reached it with its final ``(length, penalty)``; neighbours are relaxed in the order of
   :data:`~darepro.grid.NEIGHBOURS_8`.

In a corridor wide enough, rule 2 keeps the path on the centre line.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numba
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from darepro.errors import DareproError
from darepro.grid import FREE, NEIGHBOURS_8, SQRT2

PENALTY_SCALE = 16
"""Wall penalty resolution: 1/16 cell of clearance."""


def clearance(grid: NDArray[np.uint8], cap: int) -> NDArray[np.float64]:
    """Return each cell's Euclidean distance (cells) to the nearest cell not known free.

    Parameters
    ----------
    grid : ndarray of shape (H, W), uint8
        The robot's map.
    cap : int
        Values are clipped to ``cap``; 0 for non-free cells.

    Returns
    -------
    ndarray of shape (H, W), float64

    Examples
    --------
    >>> g = np.full((1, 7), 1, np.uint8); g[0, 0] = g[0, 6] = 0
    >>> clearance(g, 8).tolist()
    [[0.0, 1.0, 2.0, 3.0, 2.0, 1.0, 0.0]]

    """
    free = grid == FREE
    if not free.any():
        return np.zeros(grid.shape, dtype=np.float64)
    if free.all():
        return np.full(grid.shape, float(cap), dtype=np.float64)
    d = ndimage.distance_transform_edt(free)
    return np.minimum(d, cap)


def wall_penalty(clear: NDArray[np.float64], cap: int) -> NDArray[np.int64]:
    """Return the integer per-cell wall penalty ``round(16 * (cap - clearance))``."""
    return np.rint(PENALTY_SCALE * (cap - np.minimum(clear, cap))).astype(np.int64)


def update_penalty(
    penalty: NDArray[np.int64], grid: NDArray[np.uint8], box: tuple[int, int, int, int], cap: int
) -> None:
    """Recompute, in place, the wall penalty of cells whose clearance a change may affect.

    Parameters
    ----------
    penalty : ndarray of shape (H, W), int64
        Modified in place.
    grid : ndarray of shape (H, W), uint8
    box : tuple of int
        ``(r0, r1, c0, c1)``, half-open bounds of the cells that changed.
    cap : int
        Clearance cap, cells.

    """
    r0, r1, c0, c1 = box
    update_penalty_kernel(grid, penalty, r0, r1, c0, c1, cap)


@numba.njit(cache=True)
def update_penalty_kernel(
    grid: NDArray[np.uint8],
    penalty: NDArray[np.int64],
    r0: int,
    r1: int,
    c0: int,
    c1: int,
    cap: int,
) -> None:  # pragma: no cover - compiled
    """:func:`update_penalty` for the changed box ``r0..r1, c0..c1`` (half-open), compiled.

    Public for the robot map's one-pass scan update (:mod:`darepro.sim.robot_map`).
    """
    h, w = grid.shape
    k = cap + 1
    # Cells within `cap` of the change may see a new nearest obstacle; the kernel reads
    # the cells within `cap` of those, as farther obstacles do not matter.
    wr0, wr1 = max(0, r0 - k), min(h, r1 + k)
    wc0, wc1 = max(0, c0 - k), min(w, c1 + k)
    _penalty_kernel(grid, penalty, wr0, wr1, wc0, wc1, cap)


@numba.njit(cache=True)
def _penalty_kernel(
    grid: NDArray[np.uint8],
    penalty: NDArray[np.int64],
    wr0: int,
    wr1: int,
    wc0: int,
    wc1: int,
    cap: int,
) -> None:  # pragma: no cover - compiled
    """Write ``round(16 * (cap - min(clearance, cap)))`` over rows wr0..wr1, columns wc0..wc1.

    The squared Euclidean distance to the nearest cell that is not free, exactly, in two
    passes: per column, the distance to the nearest such cell in that column (capped at
    ``cap``); per cell, the minimum of ``dc^2 + v^2`` over the columns less than ``cap``
    away. A squared distance of at least ``cap^2`` clips to ``cap``. The square root of the
    exact integer is what :func:`scipy.ndimage.distance_transform_edt` returns, so the
    penalty equals :func:`wall_penalty` of :func:`clearance` bit for bit (a test).
    """
    h, w = grid.shape
    cr0, cr1 = max(0, wr0 - cap), min(h, wr1 + cap)
    cc0, cc1 = max(0, wc0 - cap + 1), min(w, wc1 + cap - 1)
    nr = wr1 - wr0
    col = np.empty((nr, max(cc1 - cc0, 0)), dtype=np.int64)
    up = np.empty(cr1 - cr0, dtype=np.int64)
    for c in range(cc0, cc1):
        d = cap
        for r in range(cr0, cr1):
            d = 0 if grid[r, c] != FREE else min(d + 1, cap)
            up[r - cr0] = d
        d = cap
        for r in range(cr1 - 1, cr0 - 1, -1):
            d = 0 if grid[r, c] != FREE else min(d + 1, cap)
            if wr0 <= r < wr1:
                col[r - wr0, c - cc0] = min(d, up[r - cr0])
    cap2 = cap * cap
    full = np.int64(np.rint(PENALTY_SCALE * float(cap)))
    for r in range(wr0, wr1):
        for c in range(wc0, wc1):
            if grid[r, c] != FREE:
                penalty[r, c] = full
                continue
            best = cap2
            for cj in range(max(cc0, c - cap + 1), min(cc1, c + cap)):
                dc = cj - c
                v = col[r - wr0, cj - cc0]
                d2 = dc * dc + v * v
                if d2 < best:
                    best = d2
            if best >= cap2:
                penalty[r, c] = 0
            else:
                penalty[r, c] = np.int64(
                    np.rint(PENALTY_SCALE * (float(cap) - math.sqrt(float(best))))
                )


class SearchTree(Protocol):
    """What a search from the robot returns, under either tie rule.

    :class:`SearchResult` (Dijkstra, the paper's ties) and
    :class:`~darepro.sim.breadth_first.BfsResult` (breadth-first, the public code's) both
    are one: the cells reached, their path lengths, and the tree of their paths. Both share
    their search's work arrays until :meth:`detached`.
    """

    source: int
    targets_found: NDArray[np.int64]

    def length(self, idx: NDArray[np.int64] | int) -> NDArray[np.float64]:
        """Path lengths (cells) to flat cells ``idx``."""

    def path_to(self, idx: int) -> NDArray[np.int64]:
        """Cells ``(row, col)`` from the source to flat cell ``idx``, shape (K, 2)."""

    @property
    def pred(self) -> NDArray[np.int64]:
        """Predecessor of each reached flat cell on its path."""

    @property
    def n_orth(self) -> NDArray[np.int32]:
        """Orthogonal steps of each reached cell's path (index by flat cell)."""

    @property
    def n_diag(self) -> NDArray[np.int32]:
        """Diagonal steps of each reached cell's path (index by flat cell)."""

    def detached(self) -> SearchTree:
        """Return a copy that stays valid after later searches."""


def kernels_cached() -> bool:
    """Whether numba has compiled and cached the path search's kernel (after a first episode).

    Reads numba's cache index path of :func:`_dijkstra_kernel`, which is not numba's public
    API: with a numba that lays its cache out otherwise the answer is True.
    """
    import os

    try:
        kernel: Any = _dijkstra_kernel
        index = kernel._cache._cache_file._index_path
    except AttributeError:
        return True
    return os.path.exists(index)


class StaleSearchError(DareproError):
    """A :class:`SearchResult` was read after its :class:`PathSearch` ran another search."""


class SearchResult:
    """Cells settled by one search from ``source``, in settle order.

    Lengths are in cells; multiply by the cell size for metres. Only cells in ``settled``
    have valid lengths and predecessors.

    ``settled`` and ``targets_found`` are the result's own arrays. The per-cell arrays
    (``n_orth``, ``n_diag``, ``penalty``, ``pred``, and so :meth:`length` and
    :meth:`path_to`) are the search's work arrays, shared to keep a search's cost
    proportional to the cells it settles: they hold this result only until the search
    runs again. Reading them after that raises :class:`StaleSearchError` instead of
    returning another search's numbers; :meth:`detached` copies them to keep a result.
    """

    __slots__ = (
        "_n_diag",
        "_n_orth",
        "_owner",
        "_pen",
        "_pred",
        "_stamp",
        "settled",
        "source",
        "targets_found",
        "width",
    )

    def __init__(
        self,
        source: int,
        settled: NDArray[np.int64],
        n_orth: NDArray[np.int32],
        n_diag: NDArray[np.int32],
        penalty: NDArray[np.int64],
        pred: NDArray[np.int64],
        width: int,
        targets_found: NDArray[np.int64],
        owner: PathSearch | None = None,
    ) -> None:
        self.source = source
        self.settled = settled
        self._n_orth = n_orth
        self._n_diag = n_diag
        self._pen = penalty
        self._pred = pred
        self.width = width
        self.targets_found = targets_found
        self._owner = owner
        self._stamp = owner._stamp if owner is not None else 0

    def _check(self) -> None:
        owner = self._owner
        if owner is not None and owner._stamp != self._stamp:
            raise StaleSearchError(
                f"search result from cell {divmod(self.source, self.width)} read after search "
                f"{owner._stamp} replaced it (it was search {self._stamp}); keep a result "
                "across searches with SearchResult.detached(), or search again"
            )

    @property
    def valid(self) -> bool:
        """Whether the per-cell arrays still hold this result."""
        return self._owner is None or self._owner._stamp == self._stamp

    @property
    def n_orth(self) -> NDArray[np.int32]:
        """Orthogonal steps of each settled cell's path (index by flat cell)."""
        self._check()
        return self._n_orth

    @property
    def n_diag(self) -> NDArray[np.int32]:
        """Diagonal steps of each settled cell's path (index by flat cell)."""
        self._check()
        return self._n_diag

    @property
    def penalty(self) -> NDArray[np.int64]:
        """Wall penalty of each settled cell's path (index by flat cell)."""
        self._check()
        return self._pen

    @property
    def pred(self) -> NDArray[np.int64]:
        """Predecessor of each settled cell (index by flat cell)."""
        self._check()
        return self._pred

    def detached(self) -> SearchResult:
        """Return a copy that owns its arrays and so stays valid after later searches."""
        self._check()
        return SearchResult(
            self.source,
            self.settled,
            self._n_orth.copy(),
            self._n_diag.copy(),
            self._pen.copy(),
            self._pred.copy(),
            self.width,
            self.targets_found,
        )

    def length(self, idx: NDArray[np.int64] | int) -> NDArray[np.float64]:
        """Return path lengths (cells) to settled flat indices."""
        self._check()
        i = np.asarray(idx, dtype=np.int64)
        return self._n_orth[i].astype(np.float64) + SQRT2 * self._n_diag[i].astype(np.float64)

    def path_to(self, idx: int) -> NDArray[np.int64]:
        """Return the cells ``(row, col)`` from the source to settled cell ``idx``, shape (K, 2)."""
        self._check()
        return _path_kernel(self._pred, self.source, int(idx), self.width)


BUCKETS_PER_CELL = 32
"""Width of the search's distance buckets: 1/32 cell (see :class:`PathSearch`)."""

_RING = 64
"""Buckets the search keeps at once; a power of two above ``sqrt(2) * BUCKETS_PER_CELL + 1``,
the widest span of pending distances (no step is longer than sqrt 2)."""


_STAMP_LIMIT = 2**30
"""Searches before :class:`PathSearch` clears its int32 state array (``2 * stamp + 1`` must fit)."""


class PathSearch:
    """Dijkstra searches on one grid size, reusing work arrays between searches.

    Each search costs time in proportion to the cells it settles, not to the grid, because
    arrays are stamped rather than cleared. Results of a search stay valid until the next
    (a later read raises :class:`StaleSearchError`; see :class:`SearchResult`).

    The priority queue is a ring of distance buckets, :data:`BUCKETS_PER_CELL` to a cell,
    and a binary heap for the current bucket only. Every step is at least one cell long,
    so when a bucket comes up no cell in it can still improve (the tie-breaking penalty
    included, since an equal-length path ends with a step from an earlier bucket too): its
    cells go into the heap, which orders them by the full label ``(length, penalty,
    index)``. A step that rounding puts into the current bucket goes into the heap
    directly. Cells thus settle in exactly the order of a single heap, at a fraction of its
    cost, since the heap never holds more than one bucket.
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        self.shape = shape
        n = shape[0] * shape[1]
        self._n_orth = np.zeros(n, dtype=np.int32)
        self._n_diag = np.zeros(n, dtype=np.int32)
        self._pen = np.zeros(n, dtype=np.int64)
        self._pred = np.full(n, -1, dtype=np.int64)
        self._state = np.zeros(n, dtype=np.int32)  # 2 * stamp: reached, + 1: settled
        self._settled = np.zeros(n, dtype=np.int64)
        self._dist = np.zeros(n, dtype=np.float64)
        self._ring = np.zeros(_RING, dtype=np.int32)
        self._grow_queue(max(64, n // 8))
        self._stamp = 0  # searches run (what results check their validity against)
        self._stamp_base = 0  # the kernel's stamp is _stamp - _stamp_base, below 2**30

    def _grow_queue(self, cap: int) -> None:
        """(Re)allocate the heap (inline keys) and the bucket entries' pool."""
        self._heap_d = np.zeros(cap, dtype=np.float64)
        self._heap_p = np.zeros(cap, dtype=np.int64)
        self._heap_v = np.zeros(cap, dtype=np.int64)
        self._pool_cell = np.zeros(2 * cap, dtype=np.int32)
        self._pool_next = np.zeros(2 * cap, dtype=np.int32)

    def search(
        self,
        source: tuple[int, int],
        passable: NDArray[np.bool_],
        penalty: NDArray[np.int64],
        targets: NDArray[np.bool_] | None = None,
        stop_after: int = 0,
        max_length: float = math.inf,
        stop_mask: NDArray[np.bool_] | None = None,
        region: tuple[int, int, int, int] | None = None,
        connectivity: int = 8,
    ) -> SearchResult:
        """Run Dijkstra's algorithm from ``source`` over ``passable`` cells.

        Parameters
        ----------
        source : tuple of int
            ``(row, col)``; must be passable.
        passable : ndarray of shape (H, W), bool
            Cells the path may enter (known free).
        penalty : ndarray of shape (H, W), int64
            Wall penalty of entering each cell (:func:`wall_penalty`).
        targets : ndarray of shape (H, W), bool, optional
            Cells whose settling is counted.
        stop_after : int
            Stop once this many cells of ``stop_mask`` are settled (0: never stop early).
        max_length : float
            Stop before settling a cell farther than this, cells.
        stop_mask : ndarray of shape (H, W), bool, optional
            Cells counted for ``stop_after``; defaults to ``targets``.
        region : tuple of int, optional
            ``(r0, r1, c0, c1)``: half-open bounds the search may not leave (default: the
            whole grid), which caps its cost.
        connectivity : int
            8 (the paper protocol) or 4: only the orthogonal steps, so the search is a
            breadth-first search with unit steps (the authors' public code), ties still
            broken by the wall penalty and the settle order.

        Returns
        -------
        SearchResult

        """
        h, w = self.shape
        r0, r1, c0, c1 = region if region is not None else (0, h, 0, w)
        tgt = targets.ravel() if targets is not None else np.zeros(0, dtype=np.bool_)
        stop = stop_mask.ravel() if stop_mask is not None else tgt
        src = source[0] * w + source[1]
        while True:
            self._stamp += 1
            if self._stamp - self._stamp_base >= _STAMP_LIMIT:  # int32 states: start over
                self._state[:] = 0
                self._stamp_base = self._stamp - 1
            n_settled = _dijkstra_kernel(
                passable.ravel(),
                penalty.ravel(),
                stop,
                w,
                max(r0, 0),
                min(r1, h),
                max(c0, 0),
                min(c1, w),
                src,
                stop_after,
                max_length,
                self._stamp - self._stamp_base,
                self._n_orth,
                self._n_diag,
                self._pen,
                self._pred,
                self._state,
                self._settled,
                self._dist,
                self._heap_d,
                self._heap_p,
                self._heap_v,
                self._ring,
                self._pool_cell,
                self._pool_next,
                NEIGHBOURS_8,
                8 if connectivity == 8 else 4,
                float(BUCKETS_PER_CELL),
            )
            if n_settled >= 0:
                break
            self._grow_queue(2 * len(self._heap_v))  # the queue filled up: again, larger
        settled = self._settled[:n_settled].copy()
        found = settled[tgt[settled]] if targets is not None else np.zeros(0, dtype=np.int64)
        return SearchResult(
            source=src,
            settled=settled,
            n_orth=self._n_orth,
            n_diag=self._n_diag,
            penalty=self._pen,
            pred=self._pred,
            width=w,
            targets_found=found,
            owner=self,
        )


@numba.njit(cache=True)
def _path_kernel(
    pred: NDArray[np.int64], source: int, idx: int, width: int
) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """Follow predecessors from ``idx`` back to ``source``; return the cells in path order."""
    n = 1
    v = idx
    while v != source:
        v = pred[v]
        n += 1
    out = np.empty((n, 2), dtype=np.int64)
    v = idx
    for i in range(n - 1, -1, -1):
        out[i, 0] = v // width
        out[i, 1] = v - (v // width) * width
        v = pred[v]
    return out


@numba.njit(cache=True, inline="always")
def _before(
    da: float, pa: int, va: int, db: float, pb: int, vb: int
) -> bool:  # pragma: no cover - compiled
    """Whether label ``(da, pa, va)`` comes before ``(db, pb, vb)``: length, penalty, index."""
    if da != db:
        return da < db
    if pa != pb:
        return pa < pb
    return va < vb


@numba.njit(cache=True, inline="always")
def _heap_push(
    hd: NDArray[np.float64],
    hp: NDArray[np.int64],
    hv: NDArray[np.int64],
    size: int,
    d: float,
    p: int,
    v: int,
) -> None:  # pragma: no cover - compiled
    """Sift label ``(d, p, v)`` up from position ``size`` (the caller counts it in)."""
    i = size
    while i > 0:
        q = (i - 1) >> 1
        if not _before(d, p, v, hd[q], hp[q], hv[q]):
            break
        hd[i] = hd[q]
        hp[i] = hp[q]
        hv[i] = hv[q]
        i = q
    hd[i] = d
    hp[i] = p
    hv[i] = v


@numba.njit(cache=True)
def _dijkstra_kernel(
    passable: NDArray[np.bool_],
    penalty: NDArray[np.int64],
    stop: NDArray[np.bool_],
    w: int,
    r0: int,
    r1: int,
    c0: int,
    c1: int,
    src: int,
    stop_after: int,
    max_length: float,
    stamp: int,
    n_orth: NDArray[np.int32],
    n_diag: NDArray[np.int32],
    pen: NDArray[np.int64],
    pred: NDArray[np.int64],
    state: NDArray[np.int32],
    settled: NDArray[np.int64],
    dist: NDArray[np.float64],
    hd: NDArray[np.float64],
    hp: NDArray[np.int64],
    hv: NDArray[np.int64],
    ring: NDArray[np.int32],
    pool_cell: NDArray[np.int32],
    pool_next: NDArray[np.int32],
    nbr: NDArray[np.int64],
    n_nbr: int,
    per_cell: float,
) -> int:  # pragma: no cover - compiled
    """Return the number of settled cells, or -1 if the queue's arrays filled up.

    Cells settle in exactly increasing label order ``(dist, pen, index)``, the order
    the plain reference of the tests defines (``tests/oracles.py``) (see :class:`PathSearch` for the
    queue). Bucket ``k`` holds distances in ``[k, k + 1) / per_cell``; ``ring[k % R]``
    heads a linked list of the cells pushed into it (``pool_cell``, ``pool_next``). A cell
    is listed once per bucket: an improvement that keeps it in its bucket does not list it
    again (distances only fall, so it cannot come back to a bucket it left). Entries may be
    stale: a cell counts in bucket ``k`` only if its current distance is there and it is not
    settled. Heap entries carry their label, so an entry whose cell improved since (or
    settled) is skipped when popped. The per-cell state is int32 (stamps) and the pool's
    links int32, to keep the work arrays small in the cache.
    """
    sqrt2 = math.sqrt(2.0)
    use_stop = stop.shape[0] > 0
    reached = 2 * stamp
    done = reached + 1
    mask = ring.shape[0] - 1
    cap = hv.shape[0]
    pool_cap = pool_cell.shape[0]
    offset = np.empty(8, dtype=np.int64)
    for k in range(n_nbr):
        offset[k] = nbr[k, 0] * w + nbr[k, 1]
    for q in range(ring.shape[0]):
        ring[q] = -1
    n_orth[src] = 0
    n_diag[src] = 0
    pen[src] = 0
    pred[src] = src
    state[src] = reached
    dist[src] = 0.0
    hd[0] = 0.0
    hp[0] = 0
    hv[0] = src
    size = 1
    cur = 0  # the bucket the heap holds
    pending = 0  # pool entries in later buckets
    n_pool = 0
    n_settled = 0
    n_found = 0
    while True:
        if size == 0:
            if pending == 0:
                break
            while True:  # the next bucket with entries; its labels are final
                cur += 1
                if ring[cur & mask] >= 0:
                    break
            e = ring[cur & mask]
            ring[cur & mask] = -1
            while e >= 0:
                pending -= 1
                v = pool_cell[e]
                e = pool_next[e]
                if state[v] == done:
                    continue
                dv = dist[v]
                if int(dv * per_cell) != cur:
                    continue  # improved into an earlier bucket since it was pushed here
                if size >= cap:
                    return -1
                _heap_push(hd, hp, hv, size, dv, pen[v], v)
                size += 1
            continue
        u = hv[0]
        du = hd[0]
        pu = hp[0]
        size -= 1
        if size > 0:  # move the last entry to the root and sift it down
            xd = hd[size]
            xp = hp[size]
            xv = hv[size]
            i = 0
            while True:
                m = 2 * i + 1
                if m >= size:
                    break
                if m + 1 < size and _before(hd[m + 1], hp[m + 1], hv[m + 1], hd[m], hp[m], hv[m]):
                    m += 1
                if not _before(hd[m], hp[m], hv[m], xd, xp, xv):
                    break
                hd[i] = hd[m]
                hp[i] = hp[m]
                hv[i] = hv[m]
                i = m
            hd[i] = xd
            hp[i] = xp
            hv[i] = xv
        if state[u] == done or du != dist[u] or pu != pen[u]:
            continue  # a stale entry
        if du > max_length:
            break
        state[u] = done
        settled[n_settled] = u
        n_settled += 1
        if use_stop and stop[u]:
            n_found += 1
            if stop_after > 0 and n_found >= stop_after:
                break
        ur = u // w
        uc = u - ur * w
        inner = ur > r0 and ur < r1 - 1 and uc > c0 and uc < c1 - 1
        au = n_orth[u]
        bu = n_diag[u]
        for k in range(n_nbr):
            if not inner:
                vr = ur + nbr[k, 0]
                vc = uc + nbr[k, 1]
                if vr < r0 or vr >= r1 or vc < c0 or vc >= c1:
                    continue
            v = u + offset[k]
            if not passable[v]:
                continue
            sv = state[v]
            if sv == done:
                continue
            diag = k >= 4
            a = au + (0 if diag else 1)
            b = bu + (1 if diag else 0)
            dv = a + sqrt2 * b
            pv = pu + penalty[v]
            bucket = int(dv * per_cell)
            if sv == reached:
                old = dist[v]
                if not (dv < old or (dv == old and pv < pen[v])):
                    continue
                listed = int(old * per_cell) == bucket  # already in that bucket's list
            else:
                state[v] = reached
                listed = False
            n_orth[v] = a
            n_diag[v] = b
            pen[v] = pv
            pred[v] = u
            dist[v] = dv
            if bucket == cur:  # rounding: still this bucket
                if size >= cap:
                    return -1
                _heap_push(hd, hp, hv, size, dv, pv, v)
                size += 1
            elif not listed:
                if n_pool >= pool_cap:
                    return -1
                slot = bucket & mask
                pool_cell[n_pool] = v
                pool_next[n_pool] = ring[slot]
                ring[slot] = n_pool
                n_pool += 1
                pending += 1
    return n_settled
