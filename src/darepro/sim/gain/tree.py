"""The gain along a tree of paths: every candidate's union of footprints, one walk.

The paths from the robot to the candidate goals form a tree (:func:`tree_of_paths`); its
nodes and the region within a footprint's reach of them are gathered in one pass
(:class:`TreeInRegion`, :func:`region_layers`). :func:`tree_gains` walks the tree depth
first, OR-ing footprints into a union and undoing them on the way back, so every
candidate's gain costs only the nodes of its own branch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.grid import OCCUPIED, UNKNOWN


def tree_of_paths(
    pred: NDArray[np.int64],
    source: int,
    goals: NDArray[np.int64],
    index: NDArray[np.int64] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_], NDArray[np.int64]]:
    """Return the union of the paths from ``source`` to ``goals`` as a tree.

    Parameters
    ----------
    pred : ndarray of shape (N,), int64
        Predecessor of each settled cell (flat indices); ``pred[source] == source``.
    source : int
    goals : ndarray of shape (K,), int64
        Settled flat indices.
    index : ndarray of shape (N,), int64, optional
        Work array, all -1, returned all -1 again (saves allocating one per call).

    Returns
    -------
    nodes : ndarray of shape (M,), int64
        Flat indices of the tree's cells; ``nodes[0]`` is the source; parents come first.
    parent : ndarray of shape (M,), int64
        Index into ``nodes`` of each node's parent (-1 for the source).
    is_goal : ndarray of shape (M,), bool
    goal_node : ndarray of shape (K,), int64
        Index into ``nodes`` of each goal.

    """
    if index is None:
        index = np.full(pred.shape[0], -1, dtype=np.int64)
    nodes, parent, is_goal = _tree_kernel(pred, source, goals, index)
    goal_node = index[goals]
    index[nodes] = -1
    return nodes, parent, is_goal, goal_node


@numba.njit(cache=True)
def _tree_kernel(
    pred: NDArray[np.int64], source: int, goals: NDArray[np.int64], index: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:  # pragma: no cover
    cap = 4096  # (an office IG plan's tree has about 1600 nodes)
    nodes = np.empty(cap, dtype=np.int64)
    parent = np.empty(cap, dtype=np.int64)
    chain = np.empty(cap, dtype=np.int64)
    nodes[0] = source
    parent[0] = -1
    index[source] = 0
    n = 1
    for g in goals:
        k = 0
        v = g
        while index[v] < 0:
            if k >= chain.shape[0]:
                chain = np.concatenate((chain, np.empty(chain.shape[0], dtype=np.int64)))
            chain[k] = v
            k += 1
            v = pred[v]
        for j in range(k - 1, -1, -1):
            u = chain[j]
            if n >= nodes.shape[0]:
                nodes = np.concatenate((nodes, np.empty(nodes.shape[0], dtype=np.int64)))
                parent = np.concatenate((parent, np.empty(parent.shape[0], dtype=np.int64)))
            index[u] = n
            parent[n] = index[pred[u]]
            nodes[n] = u
            n += 1
    is_goal = np.zeros(n, dtype=np.bool_)
    for g in goals:
        is_goal[index[g]] = True
    return nodes[:n].copy(), parent[:n].copy(), is_goal


@dataclass(frozen=True, eq=False)
class TreeInRegion:
    """The tree of paths (:func:`tree_of_paths`) and what the gain along it needs.

    Parameters
    ----------
    nodes, parent, is_goal, goal_node : ndarray
        The tree, as :func:`tree_of_paths` gives it.
    depth : ndarray of shape (M,), int64
        Each node's path length in steps.
    rows, cols : ndarray of shape (M,), int64
        Each node's cell relative to ``box``.
    use : ndarray of shape (M,), bool
        Nodes that are sampled (``depth % stride == 0`` and depth > 0) or goals.
    box : tuple of int
        ``(r0, r1, c0, c1)``, half-open bounds of the cells within ``p`` of a node, clipped
        to the grid.

    """

    nodes: NDArray[np.int64]
    parent: NDArray[np.int64]
    is_goal: NDArray[np.bool_]
    goal_node: NDArray[np.int64]
    depth: NDArray[np.int64]
    rows: NDArray[np.int64]
    cols: NDArray[np.int64]
    use: NDArray[np.bool_]
    box: tuple[int, int, int, int]


def tree_in_region(
    pred: NDArray[np.int64],
    n_orth: NDArray[np.int32],
    n_diag: NDArray[np.int32],
    source: int,
    goals: NDArray[np.int64],
    stride: int,
    p: int,
    shape: tuple[int, int],
    index: NDArray[np.int64],
) -> TreeInRegion:
    """Return the :class:`TreeInRegion` of the paths to ``goals``, in one compiled pass.

    ``pred``, ``n_orth`` and ``n_diag`` are a search's (:class:`~darepro.sim.paths.SearchResult`),
    ``shape`` the grid's, ``p`` the footprints' radius; ``index`` is a work array, all -1,
    returned all -1 (:func:`tree_of_paths`).
    """
    nodes, parent, is_goal, goal_node, depth = _tree_depth_kernel(
        pred, n_orth, n_diag, source, goals, index
    )
    return tree_region(nodes, parent, is_goal, goal_node, depth, stride, p, shape)


def tree_region(
    nodes: NDArray[np.int64],
    parent: NDArray[np.int64],
    is_goal: NDArray[np.bool_],
    goal_node: NDArray[np.int64],
    depth: NDArray[np.int64],
    stride: int,
    p: int,
    shape: tuple[int, int],
) -> TreeInRegion:
    """Return the :class:`TreeInRegion` of a given tree (its region read in one compiled pass)."""
    rows, cols, use, b = _region_kernel(nodes, is_goal, depth, stride, p, shape[0], shape[1])
    box = (int(b[0]), int(b[1]), int(b[2]), int(b[3]))
    return TreeInRegion(nodes, parent, is_goal, goal_node, depth, rows, cols, use, box)


@numba.njit(cache=True)
def _tree_depth_kernel(
    pred: NDArray[np.int64],
    n_orth: NDArray[np.int32],
    n_diag: NDArray[np.int32],
    source: int,
    goals: NDArray[np.int64],
    index: NDArray[np.int64],
) -> tuple[
    NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_], NDArray[np.int64], NDArray[np.int64]
]:  # pragma: no cover - compiled
    """Run :func:`_tree_kernel`; also return each goal's node and each node's depth in steps.

    ``index`` is cleared again.
    """
    nodes, parent, is_goal = _tree_kernel(pred, source, goals, index)
    goal_node = np.empty(goals.shape[0], dtype=np.int64)
    for k in range(goals.shape[0]):
        goal_node[k] = index[goals[k]]
    depth = np.empty(nodes.shape[0], dtype=np.int64)
    for i in range(nodes.shape[0]):
        v = nodes[i]
        index[v] = -1
        depth[i] = np.int64(n_orth[v]) + np.int64(n_diag[v])
    return nodes, parent, is_goal, goal_node, depth


@numba.njit(cache=True)
def _region_kernel(
    nodes: NDArray[np.int64],
    is_goal: NDArray[np.bool_],
    depth: NDArray[np.int64],
    stride: int,
    p: int,
    h: int,
    w: int,
) -> tuple[
    NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_], NDArray[np.int64]
]:  # pragma: no cover - compiled
    """Each node's row and column relative to the region, its sampling flag, the region."""
    m = nodes.shape[0]
    rows = np.empty(m, dtype=np.int64)
    cols = np.empty(m, dtype=np.int64)
    use = np.empty(m, dtype=np.bool_)
    rmin, rmax, cmin, cmax = h, -1, w, -1
    for i in range(m):
        d = depth[i]
        use[i] = is_goal[i] or (d > 0 and d % stride == 0)
        r = nodes[i] // w
        c = nodes[i] - r * w
        rows[i] = r
        cols[i] = c
        rmin, rmax = min(rmin, r), max(rmax, r)
        cmin, cmax = min(cmin, c), max(cmax, c)
    r0, r1 = max(0, rmin - p), min(h, rmax + p + 1)
    c0, c1 = max(0, cmin - p), min(w, cmax + p + 1)
    for i in range(m):
        rows[i] -= r0
        cols[i] -= c0
    return rows, cols, use, np.array([r0, r1, c0, c1], dtype=np.int64)


def region_layers(
    grid: NDArray[np.uint8],
    predicted: NDArray[np.uint8] | None,
    window: tuple[int, int, int, int] | None,
    box: tuple[int, int, int, int],
) -> tuple[NDArray[np.uint64], NDArray[np.bool_]]:
    """Return the region's unknown cells bit-packed by row, and its occluders.

    What ``pack_rows(grid[box] == UNKNOWN)`` and :func:`occluders_of` give, in one compiled
    pass over ``box = (r0, r1, c0, c1)``.
    """
    r0, r1, c0, c1 = box
    unknown = np.empty((r1 - r0, (c1 - c0 + 63) // 64), dtype=np.uint64)
    occ = np.empty((r1 - r0, c1 - c0), dtype=np.bool_)
    if predicted is None or window is None:
        pred, win = np.zeros((0, 0), dtype=np.uint8), (0, 0, 0, 0)
    else:
        pred, win = predicted, window
    _region_layers_kernel(grid, pred, win[0], win[1], win[2], win[3], r0, c0, unknown, occ)
    return unknown, occ


@numba.njit(cache=True)
def _region_layers_kernel(
    grid: NDArray[np.uint8],
    predicted: NDArray[np.uint8],
    w0: int,
    w1: int,
    v0: int,
    v1: int,
    r0: int,
    c0: int,
    unknown: NDArray[np.uint64],
    occ: NDArray[np.bool_],
) -> None:  # pragma: no cover - compiled
    n, m = occ.shape
    j0, j1 = max(v0 - c0, 0), min(v1 - c0, m)  # the window's columns, in region columns
    occ8 = occ.view(np.uint8)  # (numba vectorises OR-ing uint8, not bool)
    for i in range(n):
        r = r0 + i
        g_row = grid[r, c0 : c0 + m]
        o_row = occ8[i]
        for j in range(m):
            o_row[j] = np.uint8(g_row[j] == OCCUPIED)
        if w0 <= r < w1 and j0 < j1:
            p_row = predicted[r - w0, c0 + j0 - v0 : c0 + j1 - v0]
            o_win = o_row[j0:j1]
            for j in range(j1 - j0):
                o_win[j] |= np.uint8(p_row[j] == OCCUPIED)
        for k in range(unknown.shape[1]):
            word = np.uint64(0)
            for j in range(64 * k, min(64 * k + 64, m)):
                word |= np.uint64(g_row[j] == UNKNOWN) << np.uint64(j - 64 * k)
            unknown[i, k] = word


def tree_gains(
    parent: NDArray[np.int64],
    depth: NDArray[np.int64],
    is_goal: NDArray[np.bool_],
    use: NDArray[np.bool_],
    rows: NDArray[np.int64],
    cols: NDArray[np.int64],
    footprints: NDArray[np.uint64],
    unknown: NDArray[np.uint64],
    stride: int,
    footprint_row: NDArray[np.int64] | None = None,
) -> NDArray[np.int64]:
    """Return the gain (cells) of the path to every goal node of a tree.

    Parameters
    ----------
    parent, depth, is_goal : ndarrays of shape (M,)
        The tree (:func:`tree_of_paths`); parents come before their children.
    use : ndarray of shape (M,), bool
        Nodes whose footprint is given (sampled path cells and goals).
    rows, cols : ndarray of shape (M,), int64
        Each node's cell in region coordinates.
    footprints : ndarray of shape (F, 2P+1), uint64
        Row words of footprints: node ``i``'s is row ``footprint_row[i]`` (only read where
        ``use`` is True).
    unknown : ndarray of shape (R, W64), uint64
        Unknown cells of the region, bit-packed by row (64 columns per word).
    stride : int
        A node contributes to its descendants when ``depth % stride == 0`` (and depth > 0);
        a goal always counts for itself.
    footprint_row : ndarray of shape (M,), int64, optional
        Default: row ``i`` for node ``i`` (``F == M``).

    Returns
    -------
    ndarray of shape (M,), int64
        Gain of each goal node's path; -1 for other nodes.

    """
    m = len(parent)
    start = np.empty(m + 1, dtype=np.int64)
    order = np.empty(max(m - 1, 0), dtype=np.int64)
    _children(np.asarray(parent, dtype=np.int64), start, order)
    out = np.full(m, -1, dtype=np.int64)
    fp_row = np.arange(m, dtype=np.int64) if footprint_row is None else footprint_row
    _tree_gain_kernel(
        start,
        order,
        depth,
        is_goal,
        use,
        rows,
        cols,
        footprints,
        fp_row,
        unknown,
        stride,
        out,
    )
    return out


@numba.njit(cache=True)
def _children(
    parent: NDArray[np.int64], start: NDArray[np.int64], order: NDArray[np.int64]
) -> None:  # pragma: no cover - compiled
    """Children lists of a tree: node ``v``'s are ``order[start[v]:start[v + 1]]``.

    Children in increasing index (a stable counting sort of ``parent[1:]``: what
    ``np.argsort(parent[1:], kind="stable") + 1`` gives, with ``np.bincount``'s offsets).
    """
    m = parent.shape[0]
    for v in range(m + 1):
        start[v] = 0
    for i in range(1, m):
        start[parent[i] + 1] += 1
    for v in range(m):
        start[v + 1] += start[v]
    fill = start[:m].copy()
    for i in range(1, m):
        u = parent[i]
        order[fill[u]] = i
        fill[u] += 1


@numba.njit(cache=True, inline="always")
def _popcount(x: np.uint64) -> int:  # pragma: no cover - compiled
    x = x - ((x >> np.uint64(1)) & np.uint64(0x5555555555555555))
    x = (x & np.uint64(0x3333333333333333)) + ((x >> np.uint64(2)) & np.uint64(0x3333333333333333))
    x = (x + (x >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return int((x * np.uint64(0x0101010101010101)) >> np.uint64(56))


@numba.njit(cache=True)
def _apply(
    fp: NDArray[np.uint64],
    r: int,
    c: int,
    p: int,
    unknown: NDArray[np.uint64],
    union: NDArray[np.uint64],
    undo_idx: NDArray[np.int64],
    undo_val: NDArray[np.uint64],
    top: int,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """OR a footprint centred at region cell (r, c) into the union; return (gain, new top)."""
    n_rows, n_words = unknown.shape
    gained = 0
    zero = np.uint64(0)
    for i in range(fp.shape[0]):
        bits = fp[i]
        if bits == zero:
            continue
        rr = r - p + i
        if rr < 0 or rr >= n_rows:
            continue
        c0 = c - p  # region column of patch bit 0
        if c0 >= 0:
            w0 = c0 // 64
            sh = c0 - w0 * 64
            lo = bits << np.uint64(sh)
            hi = (bits >> np.uint64(64 - sh)) if sh > 0 else zero
        else:
            w0 = 0
            lo = bits >> np.uint64(-c0)
            hi = zero
        for q in range(2):
            word = w0 + q
            val = lo if q == 0 else hi
            if val == zero or word >= n_words:
                continue
            new = val & unknown[rr, word] & ~union[rr, word]
            if new != zero:
                undo_idx[top] = rr * n_words + word
                undo_val[top] = union[rr, word]
                top += 1
                union[rr, word] |= new
                gained += _popcount(new)
    return gained, top


@numba.njit(cache=True)
def _restore(
    union: NDArray[np.uint64],
    undo_idx: NDArray[np.int64],
    undo_val: NDArray[np.uint64],
    top: int,
    to: int,
) -> None:  # pragma: no cover - compiled
    n_words = union.shape[1]
    for k in range(top - 1, to - 1, -1):
        idx = undo_idx[k]
        union[idx // n_words, idx % n_words] = undo_val[k]


@numba.njit(cache=True)
def _tree_gain_kernel(
    start: NDArray[np.int64],
    order: NDArray[np.int64],
    depth: NDArray[np.int64],
    is_goal: NDArray[np.bool_],
    use: NDArray[np.bool_],
    rows: NDArray[np.int64],
    cols: NDArray[np.int64],
    footprints: NDArray[np.uint64],
    fp_row: NDArray[np.int64],
    unknown: NDArray[np.uint64],
    stride: int,
    out: NDArray[np.int64],
) -> None:  # pragma: no cover - compiled
    m = depth.shape[0]
    p = footprints.shape[1] // 2
    union = np.zeros_like(unknown)
    cap = m * footprints.shape[1] * 2 + 16
    # Every entry below is written before it is read, so none is zeroed first (the undo
    # log alone is about 2 MB a plan).
    undo_idx = np.empty(cap, dtype=np.int64)
    undo_val = np.empty(cap, dtype=np.uint64)
    # explicit DFS stack: node, next child, undo mark, gain before
    stack_node = np.empty(m, dtype=np.int64)
    stack_child = np.empty(m, dtype=np.int64)
    mark = np.empty(m, dtype=np.int64)
    gain_before = np.empty(m, dtype=np.int64)
    top = 0
    gain = 0
    sp = 0
    stack_node[0] = 0
    stack_child[0] = -1
    while sp >= 0:
        v = stack_node[sp]
        if stack_child[sp] == -1:
            # entering v
            mark[sp] = top
            gain_before[sp] = gain
            sampled = depth[v] > 0 and depth[v] % stride == 0 and use[v]
            fp = footprints[fp_row[v]]  # (only read where use[v])
            if sampled:
                g, top = _apply(fp, rows[v], cols[v], p, unknown, union, undo_idx, undo_val, top)
                gain += g
            if is_goal[v]:
                if sampled or not use[v]:
                    out[v] = gain
                else:
                    t0 = top
                    g, top = _apply(fp, rows[v], cols[v], p, unknown, union, undo_idx, undo_val, t0)
                    out[v] = gain + g
                    _restore(union, undo_idx, undo_val, top, t0)
                    top = t0
            stack_child[sp] = start[v]
        k = stack_child[sp]
        if k < start[v + 1]:
            stack_child[sp] = k + 1
            sp += 1
            stack_node[sp] = order[k]
            stack_child[sp] = -1
        else:
            # leaving v
            _restore(union, undo_idx, undo_val, top, mark[sp])
            top = mark[sp]
            gain = gain_before[sp]
            sp -= 1
