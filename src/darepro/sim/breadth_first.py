"""Breadth-first search with unit steps: the public code's paths and distances.

``protocol.ties = "public"`` (with ``protocol.connectivity = 4``). From a source cell the
search visits passable cells level by level over 4-neighbour steps (the source counts as
passable) and stops as soon as every target cell has been taken off its queue, or when
nothing more is reachable. What the public code reads of it, and so what this module
returns, does not depend on the order cells are visited within a level:

* the number of steps to each target taken off the queue (every reachable one);
* which targets were reached;
* the path to a target: from the target back to the source, each step goes to the
  4-neighbour one step nearer with the largest ``(col, row)`` (:meth:`BfsResult.path_to`);
* the targets in the public code's order of preference: by steps, then by ``(col, row)``
  (it stores its grids indexed ``[x, y]``; :attr:`BfsResult.targets_found`);
* whether its queue would have overflowed: the public code keeps the queue in a ring of
  twice the grid's longer side and raises (an ``AssertionError``) when it fills up; the
  search visits cells in its order (x - 1, x + 1, y - 1, y + 1 from each), so the queue
  holds as many cells as the public code's at every step (:attr:`BfsResult.peak_queue`,
  :func:`queue_limit`).

:class:`BreadthFirst` keeps its work arrays from search to search, and a search costs time
in proportion to the cells it visits.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.errors import DareproError


class StaleBfsError(DareproError):
    """A :class:`BfsResult` was read after its :class:`BreadthFirst` ran another search."""


def queue_limit(shape: tuple[int, int]) -> int:
    """Return the size of the public code's queue: twice the grid's longer side.

    A search of the public code that holds that many cells at once raises there.
    """
    return 2 * max(shape)


class BfsResult:
    """One search's outcome (module docstring); valid until the next search of its owner.

    Attributes
    ----------
    source : int
        Flat (row-major) index of the source.
    targets_found : ndarray of shape (K,), int64
        Flat indices of the reached targets, nearest first, ties by ``(col, row)``.
    steps_found : ndarray of shape (K,), int64
        Their steps from the source.

    """

    __slots__ = (
        "_owner",
        "_stamp",
        "n_targets",
        "peak_queue",
        "source",
        "steps_found",
        "targets_found",
        "width",
    )

    def __init__(
        self,
        owner: BreadthFirst | _Kept,
        source: int,
        targets_found: NDArray[np.int64],
        steps_found: NDArray[np.int64],
        n_targets: int,
        peak_queue: int = 0,
    ) -> None:
        self._owner = owner
        self._stamp = owner._stamp
        self.source = source
        self.targets_found = targets_found
        self.steps_found = steps_found
        self.n_targets = n_targets
        self.peak_queue = peak_queue
        self.width = owner.shape[1]

    @property
    def all_found(self) -> bool:
        """Whether every target was reached."""
        return len(self.targets_found) == self.n_targets

    def _check(self) -> None:
        if self._owner._stamp != self._stamp:
            raise StaleBfsError(
                f"breadth-first result from cell {divmod(self.source, self.width)} read after "
                "its search ran again; search again"
            )

    def steps(self, idx: NDArray[np.int64] | int) -> NDArray[np.int64]:
        """Return the steps from the source to flat cells ``idx`` (-1 where not reached)."""
        self._check()
        o = self._owner
        i = np.asarray(idx, dtype=np.int64)
        p = (i // self.width + 1) * (self.width + 2) + i % self.width + 1
        return np.where(o._mark[p] == o._stamp, o._dist[p], -1).astype(np.int64)

    def length(self, idx: NDArray[np.int64] | int) -> NDArray[np.float64]:
        """Return path lengths (cells) to flat cells ``idx``, like a Dijkstra result."""
        return self.steps(idx).astype(np.float64)

    def reached(self, mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """Return ``mask`` restricted to the cells this search reached (full grid)."""
        self._check()
        o = self._owner
        h, w = o.shape
        seen = o._mark.reshape(h + 2, w + 2)[1:-1, 1:-1] == o._stamp
        return np.asarray(mask & seen)

    @property
    def n_orth(self) -> NDArray[np.int32]:
        """Steps to every flat cell (0 where not reached), as a Dijkstra result's field."""
        self._check()
        o = self._owner
        h, w = o.shape
        seen = o._mark.reshape(h + 2, w + 2)[1:-1, 1:-1] == o._stamp
        steps = o._dist.reshape(h + 2, w + 2)[1:-1, 1:-1]
        return np.where(seen, steps, 0).astype(np.int32).ravel()

    @property
    def n_diag(self) -> NDArray[np.int32]:
        """Diagonal steps to every flat cell: none (4-connected)."""
        return np.zeros(self.width * self._owner.shape[0], dtype=np.int32)

    @property
    def pred(self) -> NDArray[np.int64]:
        """Parent of every reached flat cell on its path (:meth:`path_to`); -1 elsewhere."""
        self._check()
        o = self._owner
        out = np.full(o.shape[0] * o.shape[1], -1, dtype=np.int64)
        _pred_kernel(o._mark, o._dist, o._stamp, self.source, self.width, out)
        return out

    def path_to(self, idx: int) -> NDArray[np.int64]:
        """Cells ``(row, col)`` from the source to reached cell ``idx``, shape (K, 2)."""
        self._check()
        o = self._owner
        return _path_kernel(o._mark, o._dist, o._stamp, self.source, int(idx), self.width)

    def detached(self) -> BfsResult:
        """Return a copy that owns its arrays and so stays valid after later searches."""
        self._check()
        o = self._owner
        kept = _Kept(o.shape, o._mark.copy(), o._dist.copy(), o._stamp)
        return BfsResult(
            kept,
            self.source,
            self.targets_found,
            self.steps_found,
            self.n_targets,
            self.peak_queue,
        )


class _Kept:
    """The arrays of one search, copied: the owner of a detached :class:`BfsResult`."""

    def __init__(
        self, shape: tuple[int, int], mark: NDArray[np.int32], dist: NDArray[np.int32], stamp: int
    ) -> None:
        self.shape = shape
        self._mark = mark
        self._dist = dist
        self._stamp = stamp


class BreadthFirst:
    """Breadth-first searches on one grid size, reusing work arrays (module docstring)."""

    def __init__(self, shape: tuple[int, int]) -> None:
        self.shape = shape
        h, w = shape
        n = (h + 2) * (w + 2)
        self._mark = np.zeros(n, dtype=np.int32)
        self._dist = np.zeros(n, dtype=np.int32)
        self._queue = np.zeros(h * w + 1, dtype=np.int32)
        self._found = np.zeros((h * w, 2), dtype=np.int64)
        self._passable = np.zeros(n, dtype=np.bool_)
        self._targets = np.zeros(n, dtype=np.bool_)
        self._role = np.zeros(n, dtype=np.uint8)  # per search: 1 stop there, 2 report it
        self._n_targets = 0
        self.last_peak = 0
        """The largest number of cells the queue held in the last :meth:`advantage_sums`."""
        self._stamp = 0

    def set_passable(self, passable: NDArray[np.bool_]) -> None:
        """Use ``passable`` (shape (H, W), bool) for the searches that follow."""
        h, w = self.shape
        self._passable.reshape(h + 2, w + 2)[1:-1, 1:-1] = passable

    def _next_stamp(self) -> int:
        self._stamp += 1
        if self._stamp >= 2**31 - 1:
            self._mark[:] = 0
            self._stamp = 1
        return self._stamp

    def search(
        self,
        source: tuple[int, int],
        targets: NDArray[np.bool_],
        connectivity: int = 4,
        also: NDArray[np.bool_] | None = None,
    ) -> BfsResult:
        """Search from ``source`` until every cell of ``targets`` (shape (H, W)) is reached.

        ``also`` (shape (H, W)): more cells to reach before stopping, not reported among
        the targets found. ``connectivity`` 8 adds the diagonal steps (only to tell what
        is reachable: paths and steps then mean nothing to the public code).

        Returns
        -------
        BfsResult

        """
        w = self.shape[1]
        src = (source[0] + 1) * (w + 2) + source[1] + 1
        wp = w + 2
        offsets = np.array(
            [-1, 1, -wp, wp] + ([-wp - 1, -wp + 1, wp - 1, wp + 1] if connectivity == 8 else []),
            dtype=np.int64,
        )
        counts = np.zeros(2, dtype=np.int64)
        stamp = self._next_stamp()
        t_idx = np.flatnonzero(targets)
        a_idx = np.flatnonzero(also & ~targets) if also is not None else t_idx[:0]
        n_found = _bfs_kernel(
            offsets,
            self._passable,
            t_idx,
            a_idx,
            w,
            self._role,
            src,
            stamp,
            self._mark,
            self._dist,
            self._queue,
            self._found,
            counts,
        )
        found = self._found[:n_found]
        p, steps = found[:, 0], found[:, 1]
        rows, cols = p // (w + 2) - 1, p % (w + 2) - 1
        order = np.lexsort((rows, cols, steps))
        flat = (rows * w + cols)[order]
        n_targets, peak = int(counts[0]), int(counts[1])
        return BfsResult(
            self, source[0] * w + source[1], flat, steps[order].copy(), n_targets, peak
        )

    def set_targets(self, targets: NDArray[np.bool_]) -> int:
        """Use ``targets`` (shape (H, W), bool) for :meth:`advantage_sums`; return their number."""
        h, w = self.shape
        self._targets.reshape(h + 2, w + 2)[1:-1, 1:-1] = targets
        self._n_targets = int(np.count_nonzero(targets))
        return self._n_targets

    def advantage_sums(
        self, sources: NDArray[np.int64], d_robot: NDArray[np.float64], slack: float = 1e-9
    ) -> NDArray[np.int64]:
        """Sum over the targets of (steps + 1), for every source that can still win.

        The public code's count starts at one at the source, hence the ``+ 1`` per target;
        each search stops once it has taken every target off its queue.

        Distance advantage's score of a source ``t`` is ``S_t / n - D_t``, ``S_t`` its sum
        over the ``n`` targets (:meth:`set_targets`) and ``D_t`` = ``d_robot``, its
        distance from the robot as the public code counts it. The sources are searched in
        order; a search from ``t_i`` bounds every later one by the triangle inequality,
        ``S_j <= S_i + n d(t_i, t_j)``, ``d(t_i, t_j)`` from that search (or, where it
        stopped before ``t_j``, through the robot: ``D_i + D_j - 2``), and a source whose
        bound stays below the best score found by more than ``slack`` (relative) is not
        searched, since it cannot have the best score or tie it.

        Returns
        -------
        ndarray of shape (K,), int64
            The sums, -1 for a source left out. :attr:`last_peak`: the largest queue of
            any search.

        """
        w = self.shape[1]
        src = (sources[:, 0] + 1) * (w + 2) + sources[:, 1] + 1
        out = np.full(len(sources), -1, dtype=np.int64)
        self.last_peak = int(
            _advantage_kernel(
                self._passable,
                self._targets,
                self._n_targets,
                w + 2,
                np.ascontiguousarray(src, dtype=np.int64),
                np.ascontiguousarray(d_robot, dtype=np.float64),
                slack,
                self._stamp,
                self._mark,
                self._dist,
                self._queue,
                out,
            )
        )
        self._stamp += len(sources)  # the kernel used the stamps after the current one
        if self._stamp >= 2**31 - 1 - len(sources):
            self._mark[:] = 0
            self._stamp = 1
        return out


@numba.njit(cache=True)
def _advantage_kernel(
    passable: NDArray[np.bool_],
    targets: NDArray[np.bool_],
    n_targets: int,
    wp: int,
    src: NDArray[np.int64],
    d_robot: NDArray[np.float64],
    slack: float,
    stamp0: int,
    mark: NDArray[np.int32],
    dist: NDArray[np.int32],
    queue: NDArray[np.int32],
    out: NDArray[np.int64],
) -> int:  # pragma: no cover - compiled
    """:meth:`BreadthFirst.advantage_sums`; returns the largest queue of its searches."""
    offsets = (-1, 1, -wp, wp)
    k_n = src.shape[0]
    n = float(n_targets)
    upper = np.full(k_n, np.inf)
    best = -np.inf
    peak = 1
    for i in range(k_n):
        if upper[i] < best - slack * max(1.0, abs(best)):
            continue
        stamp = stamp0 + 1 + i
        s = src[i]
        mark[s] = stamp
        dist[s] = 0
        queue[0] = s
        head, tail = 0, 1
        left = n_targets
        total = 0
        while head < tail and left > 0:
            u = queue[head]
            head += 1
            if targets[u]:
                total += dist[u] + 1
                left -= 1
                if left == 0:
                    break
            d = dist[u] + 1
            for k in range(4):
                v = u + offsets[k]
                if passable[v] and mark[v] != stamp:
                    mark[v] = stamp
                    dist[v] = d
                    queue[tail] = v
                    tail += 1
                    if tail - head > peak:
                        peak = tail - head
        if left > 0:
            continue  # a target out of reach: no score (the caller never asks for one)
        out[i] = total
        far = total / n
        score = far - d_robot[i]
        if score > best:
            best = score
        for j in range(i + 1, k_n):
            t = src[j]
            # d(t_i, t_j) from this search, else through the robot (triangle inequality)
            d_ij = float(dist[t]) if mark[t] == stamp else d_robot[i] + d_robot[j] - 2.0
            bound = far + d_ij - d_robot[j]
            if bound < upper[j]:
                upper[j] = bound
    return peak


@numba.njit(cache=True)
def _bfs_kernel(
    offsets: NDArray[np.int64],
    passable: NDArray[np.bool_],
    targets: NDArray[np.int64],
    also: NDArray[np.int64],
    w: int,
    role: NDArray[np.uint8],
    src: int,
    stamp: int,
    mark: NDArray[np.int32],
    dist: NDArray[np.int32],
    queue: NDArray[np.int32],
    found: NDArray[np.int64],
    counts: NDArray[np.int64],
) -> int:  # pragma: no cover - compiled
    """Breadth-first search on the padded grid; return how many targets it took off.

    ``offsets``: the public code's order, x - 1, x + 1, y - 1, y + 1 (then the diagonals).
    ``targets`` and ``also``: flat indices (grid of width ``w``) of the targets and of the
    other cells to reach. ``role`` (padded, all zero between searches) marks the cells to
    stop at (1) and the targets to report (3); ``counts`` receives the number of targets
    and the largest number of cells the queue held at once.
    """
    wp = w + 2
    for i in range(targets.shape[0]):
        role[(targets[i] // w + 1) * wp + targets[i] % w + 1] = 3
    for i in range(also.shape[0]):
        role[(also[i] // w + 1) * wp + also[i] % w + 1] = 1
    n_stop = targets.shape[0] + also.shape[0]
    counts[0] = targets.shape[0]
    mark[src] = stamp
    dist[src] = 0
    queue[0] = src
    head, tail, n_found = 0, 1, 0
    peak = 1
    left = n_stop
    k_off = offsets.shape[0]
    while head < tail and left > 0:
        u = queue[head]
        head += 1
        ru = role[u]
        if ru:
            if ru == 3:
                found[n_found, 0] = u
                found[n_found, 1] = dist[u]
                n_found += 1
            left -= 1
            if left == 0:
                break
        d = dist[u] + 1
        for k in range(k_off):
            v = u + offsets[k]
            if passable[v] and mark[v] != stamp:
                mark[v] = stamp
                dist[v] = d
                queue[tail] = v
                tail += 1
                if tail - head > peak:
                    peak = tail - head
    counts[1] = peak
    # leave the roles blank for the next search
    for i in range(targets.shape[0]):
        role[(targets[i] // w + 1) * wp + targets[i] % w + 1] = 0
    for i in range(also.shape[0]):
        role[(also[i] // w + 1) * wp + also[i] % w + 1] = 0
    return n_found


@numba.njit(cache=True)
def _path_kernel(
    mark: NDArray[np.int32],
    dist: NDArray[np.int32],
    stamp: int,
    source: int,
    idx: int,
    width: int,
) -> NDArray[np.int64]:  # pragma: no cover - compiled
    """Walk back from ``idx`` to ``source``, each step to the largest-(col, row) parent."""
    wp = width + 2
    p = (idx // width + 1) * wp + idx % width + 1
    n = dist[p] + 1
    out = np.empty((n, 2), dtype=np.int64)
    # neighbours in decreasing (col, row): col + 1, then (same col) row + 1, row - 1, col - 1
    offsets = (1, wp, -wp, -1)
    for k in range(n - 1, -1, -1):
        out[k, 0] = p // wp - 1
        out[k, 1] = p % wp - 1
        if k == 0:
            break
        want = dist[p] - 1
        for m in range(4):
            q = p + offsets[m]
            if mark[q] == stamp and dist[q] == want:
                p = q
                break
    return out


@numba.njit(cache=True)
def _pred_kernel(
    mark: NDArray[np.int32],
    dist: NDArray[np.int32],
    stamp: int,
    source: int,
    width: int,
    out: NDArray[np.int64],
) -> None:  # pragma: no cover - compiled
    wp = width + 2
    offsets = (1, wp, -wp, -1)
    h = out.shape[0] // width
    for r in range(h):
        for c in range(width):
            p = (r + 1) * wp + c + 1
            if mark[p] != stamp or r * width + c == source:
                continue
            want = dist[p] - 1
            for m in range(4):
                q = p + offsets[m]
                if mark[q] == stamp and dist[q] == want:
                    out[r * width + c] = (q // wp - 1) * width + q % wp - 1
                    break


__all__ = ["BfsResult", "BreadthFirst", "StaleBfsError"]
