"""The naive estimator's rays: the cells each ray crosses, the same from every cell centre.

Rays start at a cell centre with fixed directions, so the sequence of cell offsets each one
crosses is the same for every viewpoint (:class:`RayTable`, built once per ray count, first
angle and range). A naive footprint (:func:`naive_footprint`) is how far along its
sequence each ray gets before its first occupied cell; :func:`cast_trie` casts them all at
once along the trie of the sequences.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

Trie = tuple[
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
    NDArray[np.int64],
]
"""A ray trie's arrays (``RayTable.trie``): cell rows and columns, depths, subtree ends,
and the CSR lists of the rays through each node."""


@dataclass(frozen=True, eq=False)
class RayTable:
    """The cells each ray of a naive scan crosses, the same from every cell centre.

    Rays start at a cell centre with fixed directions, so the sequence of cell offsets each
    one crosses (up to its range and the patch edge) is the same for every viewpoint; a
    footprint is then just how far along its sequence each ray got.

    Parameters
    ----------
    dr, dc : ndarray of shape (n_rays, L), int64
        Offsets of the cells ray ``k`` crosses after the centre, in order.
    length : ndarray of shape (n_rays,), int64
        Number of cells in each sequence.
    prefix : ndarray of shape (n_rays, L + 1, 2p+1), uint64
        Row words of the centre plus the first ``m`` cells of ray ``k``.
    cell_start : ndarray of shape ((2p+1)**2 + 1,), int64
        CSR offsets, per patch cell, into ``cell_ray`` and ``cell_index``.
    cell_ray, cell_index : ndarray of shape (E,), int64
        The rays crossing each patch cell, and where along them it lies.
    row_lo, row_hi : ndarray of shape (n_rays,), int64
        Patch rows ``row_lo .. row_hi - 1`` hold every cell of ray ``k`` (and the centre):
        its prefixes' other row words are zero.
    trie_dr, trie_dc, trie_depth, trie_skip : ndarray of shape (T,), int64
        The rays as a trie of their cell sequences (rays that cross the same first ``m``
        cells share ``m`` nodes), in depth-first preorder: node ``i`` is the cell at offset
        ``(trie_dr[i], trie_dc[i])``, index ``trie_depth[i]`` along each of its rays, and
        its subtree ends before node ``trie_skip[i]``.
    trie_ray_start, trie_rays : ndarray of shape (T + 1,) and (sum of lengths,), int64
        CSR lists of the rays through each node.

    """

    dr: NDArray[np.int64]
    dc: NDArray[np.int64]
    length: NDArray[np.int64]
    prefix: NDArray[np.uint64]
    cell_start: NDArray[np.int64]
    cell_ray: NDArray[np.int64]
    cell_index: NDArray[np.int64]
    row_lo: NDArray[np.int64]
    row_hi: NDArray[np.int64]
    trie_dr: NDArray[np.int64]
    trie_dc: NDArray[np.int64]
    trie_depth: NDArray[np.int64]
    trie_skip: NDArray[np.int64]
    trie_ray_start: NDArray[np.int64]
    trie_rays: NDArray[np.int64]

    @property
    def trie(self) -> Trie:
        """The trie's arrays in the order :func:`cast_trie` takes them."""
        return (
            self.trie_dr,
            self.trie_dc,
            self.trie_depth,
            self.trie_skip,
            self.trie_ray_start,
            self.trie_rays,
        )


def _ray_trie(dr: NDArray[np.int64], dc: NDArray[np.int64], length: NDArray[np.int64]) -> Trie:
    """Build the trie of the rays' cell sequences (see :class:`RayTable`), preorder."""
    children: list[dict[tuple[int, int], int]] = [{}]  # node 0: the centre (not stored)
    cell: list[tuple[int, int]] = [(0, 0)]
    rays: list[list[int]] = [[]]
    for k in range(dr.shape[0]):
        node = 0
        for m in range(int(length[k])):
            key = (int(dr[k, m]), int(dc[k, m]))
            nxt = children[node].get(key)
            if nxt is None:
                nxt = len(cell)
                children[node][key] = nxt
                children.append({})
                cell.append(key)
                rays.append([])
            rays[nxt].append(k)
            node = nxt
    order: list[int] = []
    depth: list[int] = []
    skip: list[int] = []
    stack = [(child, 0) for child in reversed(list(children[0].values()))]
    while stack:
        node, d = stack.pop()
        if node < 0:  # the end of the subtree that starts at position ~node
            skip[~node] = len(order)
            continue
        pos = len(order)
        order.append(node)
        depth.append(d)
        skip.append(-1)
        stack.append((~pos, d))
        stack.extend((child, d + 1) for child in reversed(list(children[node].values())))
    t_dr = np.array([cell[v][0] for v in order], dtype=np.int64)
    t_dc = np.array([cell[v][1] for v in order], dtype=np.int64)
    counts = np.array([len(rays[v]) for v in order], dtype=np.int64)
    ray_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    flat = [k for v in order for k in rays[v]]
    return (
        t_dr,
        t_dc,
        np.array(depth, dtype=np.int64),
        np.array(skip, dtype=np.int64),
        ray_start,
        np.array(flat, dtype=np.int64),
    )


@functools.lru_cache(maxsize=8)
def ray_table(n_rays: int, theta0: float, max_range_cells: float, p: int) -> RayTable:
    """Return the :class:`RayTable` of ``n_rays`` rays (cached per argument tuple)."""
    size = 2 * p + 1
    cap = 4 * p + 8
    seqs = np.zeros((n_rays, cap, 2), dtype=np.int64)
    length = np.zeros(n_rays, dtype=np.int64)
    _ray_offsets(n_rays, theta0, max_range_cells, p, seqs, length)
    L = int(length.max()) if n_rays else 0
    dr = np.ascontiguousarray(seqs[:, :L, 0])
    dc = np.ascontiguousarray(seqs[:, :L, 1])
    one = np.uint64(1)
    prefix = np.zeros((n_rays, L + 1, size), dtype=np.uint64)
    prefix[:, :, p] = one << np.uint64(p)
    for k in range(n_rays):
        for m in range(int(length[k])):
            prefix[k, m + 1] = prefix[k, m]
            prefix[k, m + 1, dr[k, m] + p] |= one << np.uint64(int(dc[k, m]) + p)
        prefix[k, int(length[k]) + 1 :] = prefix[k, int(length[k])]
    ks, ms = np.nonzero(np.arange(L)[None, :] < length[:, None])
    cells = (dr[ks, ms] + p) * size + (dc[ks, ms] + p)
    order = np.lexsort((ms, ks, cells))
    counts = np.bincount(cells, minlength=size * size)
    cell_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    rows_used = prefix[:, -1, :] != 0  # the full ray's rows (the centre row included)
    row_lo = np.argmax(rows_used, axis=1).astype(np.int64)
    row_hi = (size - np.argmax(rows_used[:, ::-1], axis=1)).astype(np.int64)
    trie = _ray_trie(dr, dc, length)
    table = RayTable(
        dr,
        dc,
        length,
        prefix,
        cell_start,
        ks[order].astype(np.int64),
        ms[order].astype(np.int64),
        row_lo,
        row_hi,
        *trie,
    )
    for arr in (dr, dc, length, prefix, cell_start, table.cell_ray, table.cell_index, *trie):
        arr.setflags(write=False)
    row_lo.setflags(write=False)
    row_hi.setflags(write=False)
    return table


@numba.njit(cache=True)
def _ray_offsets(
    n_rays: int,
    theta0: float,
    rng: float,
    p: int,
    seqs: NDArray[np.int64],
    lengths: NDArray[np.int64],
) -> None:  # pragma: no cover - compiled
    """Write the cell offsets (dr, dc) each ray crosses after the centre (Amanatides-Woo)."""
    for k in range(n_rays):
        a = theta0 + 2.0 * math.pi * k / n_rays
        dx = math.cos(a)
        dy = math.sin(a)
        cx = 0
        cy = 0
        step_x = 1 if dx > 0 else -1
        step_y = 1 if dy > 0 else -1
        t_max_x = (0.5 / abs(dx)) if dx != 0 else math.inf
        t_max_y = (0.5 / abs(dy)) if dy != 0 else math.inf
        t_dx = (1.0 / abs(dx)) if dx != 0 else math.inf
        t_dy = (1.0 / abs(dy)) if dy != 0 else math.inf
        n = 0
        while True:
            if t_max_x < t_max_y:
                t = t_max_x
                cx += step_x
                t_max_x += t_dx
            else:
                t = t_max_y
                cy += step_y
                t_max_y += t_dy
            if t >= rng or abs(cx) > p or abs(cy) > p:
                break
            seqs[k, n, 0] = cy
            seqs[k, n, 1] = cx
            n += 1
        lengths[k] = n


@numba.njit(cache=True)
def walk(
    occ: NDArray[np.bool_],
    or0: int,
    oc0: int,
    h: int,
    w: int,
    r: int,
    c: int,
    dr: NDArray[np.int64],
    dc: NDArray[np.int64],
    length: int,
    j: int,
) -> int:  # pragma: no cover - compiled
    """Walk one ray from index ``j``; return how many of its cells it crosses.

    The ray stops after the first occupied cell, or before the first cell outside the
    ``(h, w)`` grid. ``occ`` holds the grid's rows ``or0 ..`` and columns ``oc0 ..``; it
    must cover every grid cell within the patch around ``(r, c)``.
    """
    while j < length:
        rr = r + dr[j]
        cc = c + dc[j]
        if rr < 0 or cc < 0 or rr >= h or cc >= w:
            return j
        j += 1
        if occ[rr - or0, cc - oc0]:
            return j
    return j


@numba.njit(cache=True)
def cast_trie(
    occ: NDArray[np.bool_],
    or0: int,
    oc0: int,
    h: int,
    w: int,
    r: int,
    c: int,
    p: int,
    trie: Trie,
    length: NDArray[np.int64],
    stops: NDArray[np.uint8],
    fp: NDArray[np.uint64],
) -> None:  # pragma: no cover - compiled
    """Cast every ray from ``(r, c)`` at once along the ray trie: stops and footprint.

    The same result as :func:`walk_all` then :func:`union_rays`: a cell shared by several
    rays' first cells is read once, and a blocked cell stops every ray through it (its
    subtree is skipped), so about half as many cells are visited as the rays cross, and the
    footprint's bits are set as the cells are reached instead of from the prefix table.
    """
    t_dr, t_dc, t_depth, t_skip, t_ray_start, t_rays = trie
    one = np.uint64(1)
    for q in range(fp.shape[0]):
        fp[q] = np.uint64(0)
    if length.shape[0] > 0:
        fp[p] = one << np.uint64(p)  # the centre (every ray's prefix holds it)
    for k in range(length.shape[0]):
        stops[k] = length[k]
    i = 0
    n = t_dr.shape[0]
    while i < n:
        rr = r + t_dr[i]
        cc = c + t_dc[i]
        if rr < 0 or cc < 0 or rr >= h or cc >= w:
            m = t_depth[i]  # outside the grid: the rays through it stop before it
        else:
            fp[t_dr[i] + p] |= one << np.uint64(t_dc[i] + p)
            if not occ[rr - or0, cc - oc0]:
                i += 1
                continue
            m = t_depth[i] + 1  # an occupied cell: crossed, then the rays stop
        for e in range(t_ray_start[i], t_ray_start[i + 1]):
            stops[t_rays[e]] = m
        i = t_skip[i]  # the whole subtree is blocked


@numba.njit(cache=True)
def walk_all(
    occ: NDArray[np.bool_],
    or0: int,
    oc0: int,
    h: int,
    w: int,
    r: int,
    c: int,
    dr: NDArray[np.int64],
    dc: NDArray[np.int64],
    length: NDArray[np.int64],
    stops: NDArray[np.uint8],
) -> None:  # pragma: no cover - compiled
    """Walk every ray of a table from cell ``(r, c)``: ``stops[k]``, the cells ray ``k`` crosses.

    As :func:`walk` from index 0 for each ray (the plain form of :func:`cast_trie`).
    """
    for k in range(dr.shape[0]):
        stops[k] = walk(occ, or0, oc0, h, w, r, c, dr[k], dc[k], length[k], 0)


@numba.njit(cache=True)
def union_rays(
    prefix: NDArray[np.uint64],
    row_lo: NDArray[np.int64],
    row_hi: NDArray[np.int64],
    stops: NDArray[np.uint8],
    out: NDArray[np.uint64],
) -> None:  # pragma: no cover
    """OR the crossed cells of every ray (its prefix up to its stop) into ``out``.

    Only the rows a ray can touch are read (its prefixes are zero elsewhere).
    """
    size = out.shape[0]
    for q in range(size):
        out[q] = np.uint64(0)
    for k in range(stops.shape[0]):
        pk = prefix[k, stops[k]]
        for q in range(row_lo[k], row_hi[k]):
            out[q] |= pk[q]


def naive_footprint(
    occluders: NDArray[np.bool_],
    cell: tuple[int, int],
    p: int,
    n_rays: int,
    theta0: float,
    max_range_cells: float,
) -> NDArray[np.uint64]:
    """Return the cells rays cast from the centre of ``cell`` would cross, as patch row words.

    Parameters
    ----------
    occluders : ndarray of shape (H, W), bool
        Occupied cells (known, or predicted); everything else lets rays through.
    cell : tuple of int
        The viewpoint.
    p : int
        Patch half-size, cells.
    n_rays : int
        Rays evenly spaced over 360 degrees.
    theta0 : float
        Angle of ray 0, radians.
    max_range_cells : float
        Range, cells.

    Returns
    -------
    ndarray of shape (2p+1,), uint64
        Row words of the crossed cells (the first occupied cell on a ray included; cells
        outside the grid never).

    """
    t = ray_table(n_rays, theta0, max_range_cells, p)
    stops = np.zeros(n_rays, dtype=np.uint8)
    out = np.zeros(2 * p + 1, dtype=np.uint64)
    h, w = occluders.shape
    walk_all(occluders, 0, 0, h, w, cell[0], cell[1], t.dr, t.dc, t.length, stops)
    union_rays(t.prefix, t.row_lo, t.row_hi, stops, out)
    return out
