"""Information gain along paths: what following a path would reveal (paper, eq. 4).

The gain ``G(s, t)`` of frontier ``t`` is the number of cells, unknown to the robot now,
that the scans taken along the shortest path from ``s`` to ``t`` would make known: the
*union* of the scans' footprints, counted once, not only the scan at ``t``. Two estimators
of a scan's footprint:

* **true** (:func:`true_footprint`): the real would-be scan against the true environment,
  through the same lidar and conservative mapping as the episode, so the footprint is
  exactly what the robot would map from there. It depends only on the viewpoint, so each is
  computed once per episode and cached.
* **naive** (:func:`naive_footprint`): rays cast on the robot's map with predictions
  applied, unknown cells treated as empty (they do not occlude); every cell a ray crosses,
  up to and including the first occupied one within range, counts. Cached per viewpoint and
  recomputed when an occluder within range changes.

Footprints are bit masks, one 64-bit word per row of the ``(2P+1) x (2P+1)`` patch around
the viewpoint (``P`` = sensor range in cells, plus one). :func:`tree_gains` walks the
shortest-path tree of all candidate paths depth first, OR-ing footprints into a union and
undoing them on the way back, so every candidate's gain costs only the nodes of its own
branch. Gain is evaluated at every ``stride``-th cell of a path (counted from the robot,
which has just scanned) and at its goal; ``stride = 1`` is exact.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.config import SensorConfig
from darepro.grid import OCCUPIED, UNKNOWN, GridFrame
from darepro.sim.lidar import _scan_kernel, beam_directions, scan
from darepro.sim.mapping import _footprint_kernel, certification_table, footprint, patch_radius
from darepro.world.truth import World


def bits_of_patch(mask: NDArray[np.bool_]) -> NDArray[np.uint64]:
    """Pack a ``(n, n)`` boolean patch (``n <= 64``) into ``n`` row words, bit ``j`` = column ``j``.

    >>> bits_of_patch(np.array([[1, 0, 1], [0, 1, 0]], bool)).tolist()
    [5, 2]
    """
    n = mask.shape[1]
    weights = np.left_shift(np.uint64(1), np.arange(n, dtype=np.uint64))
    return (mask.astype(np.uint64) * weights).sum(axis=1, dtype=np.uint64)


def true_footprint(
    world: World, cell: tuple[int, int], theta0: float, sensor: SensorConfig
) -> NDArray[np.uint64]:
    """Return the cells a real scan from ``cell`` would certify, as patch row words."""
    sc = scan(world.index, world.frame.center_of(cell), theta0, sensor)
    fp = footprint(sc, world.frame)
    return bits_of_patch(fp.patch != UNKNOWN)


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
    _walk_all(occluders, 0, 0, h, w, cell[0], cell[1], t.dr, t.dc, t.length, stops)
    _union(t.prefix, t.row_lo, t.row_hi, stops, out)
    return out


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
        """The trie's arrays in the order :func:`_cast_trie` takes them."""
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
def _walk(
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
def _cast_trie(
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

    The same result as :func:`_walk_all` then :func:`_union`: a cell shared by several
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
def _walk_all(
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
    for k in range(dr.shape[0]):
        stops[k] = _walk(occ, or0, oc0, h, w, r, c, dr[k], dc[k], length[k], 0)


@numba.njit(cache=True)
def _union(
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


@numba.njit(cache=True)
def _patch_bits(
    bits: NDArray[np.uint64], r: int, c: int, p: int, out: NDArray[np.uint64]
) -> None:  # pragma: no cover
    """Row words of the (2p+1)^2 patch centred on (r, c) of a row-packed mask; outside is 0."""
    h, n_words = bits.shape
    size = 2 * p + 1
    keep = (np.uint64(1) << np.uint64(size)) - np.uint64(1)
    zero = np.uint64(0)
    c0 = c - p
    for i in range(size):
        rr = r - p + i
        if rr < 0 or rr >= h:
            out[i] = zero
            continue
        if c0 >= 0:
            w0 = c0 // 64
            sh = c0 - 64 * w0
            val = (bits[rr, w0] >> np.uint64(sh)) if w0 < n_words else zero
            if sh > 0 and w0 + 1 < n_words:
                val |= bits[rr, w0 + 1] << np.uint64(64 - sh)
        else:
            val = bits[rr, 0] << np.uint64(-c0)
        out[i] = val & keep


@numba.njit(cache=True)
def _gather_naive(
    nodes: NDArray[np.int64],
    h: int,
    w: int,
    occ: NDArray[np.bool_],
    or0: int,
    oc0: int,
    occ_bits: NDArray[np.uint64],
    p: int,
    dr: NDArray[np.int64],
    dc: NDArray[np.int64],
    length: NDArray[np.int64],
    cell_start: NDArray[np.int64],
    cell_ray: NDArray[np.int64],
    cell_index: NDArray[np.int64],
    trie: Trie,
    slot_of: NDArray[np.int64],
    occ_store: NDArray[np.uint64],
    fp_store: NDArray[np.uint64],
    stop_store: NDArray[np.uint8],
    seen_store: NDArray[np.int64],
    epoch: int,
    changes: NDArray[np.int32],
    n_slots: int,
    out: NDArray[np.int64],
) -> tuple[int, int]:  # pragma: no cover - compiled
    """Set ``out[i]`` to the row of ``fp_store`` holding node ``i``'s naive footprint.

    Footprints not cached yet are cast; cached ones are brought up to date.

    A viewpoint last seen by the previous call (``seen_store[slot] == epoch - 1``) whose
    patch holds no cell of ``changes`` (the occluders that changed since that call, as
    2-D prefix sums over ``occ``'s cells: :func:`_change_sums`) keeps its footprint as it
    is, without reading its patch. Any other cached viewpoint keeps how far each ray got:
    only the rays that cross a cell whose occluder state changed are walked again, from the
    first such cell on (a ray's traversal only reads the cells it crosses). The cells a
    longer ray now reaches join the footprint; a cell a shorter ray no longer reaches
    leaves it unless another ray still reaches it. ``occ`` and ``occ_bits`` hold the
    grid's rows ``or0 ..`` and columns ``oc0 ..``, every cell within ``p`` of a node.
    Returns (slots used, rays walked), or (-1 - slots used, rays walked) when the
    store filled up (grow it and call again).
    """
    size = 2 * p + 1
    n_rays = dr.shape[0]
    tmp = np.zeros(size, dtype=np.uint64)
    first = np.full(n_rays, -1, dtype=np.int64)
    cut = np.empty(n_rays * dr.shape[1], dtype=np.int64)
    walked = 0
    zero = np.uint64(0)
    one = np.uint64(1)
    n_rows = changes.shape[0] - 1
    n_cols = changes.shape[1] - 1
    for i in range(nodes.shape[0]):
        v = nodes[i]
        r = v // w
        c = v - r * w
        slot = slot_of[v]
        if slot >= 0 and seen_store[slot] == epoch - 1:
            a0 = max(r - or0 - p, 0)
            a1 = min(r - or0 + p + 1, n_rows)
            b0 = max(c - oc0 - p, 0)
            b1 = min(c - oc0 + p + 1, n_cols)
            inside = changes[a1, b1] - changes[a0, b1] - changes[a1, b0] + changes[a0, b0]
            if inside == 0:  # nothing in the patch changed: neither has the footprint
                seen_store[slot] = epoch
                out[i] = slot
                continue
        _patch_bits(occ_bits, r - or0, c - oc0, p, tmp)
        if slot < 0:
            if n_slots >= fp_store.shape[0]:
                return -1 - n_slots, walked
            slot = n_slots
            n_slots += 1
            slot_of[v] = slot
            _cast_trie(occ, or0, oc0, h, w, r, c, p, trie, length, stop_store[slot], fp_store[slot])
            walked += n_rays
        else:
            changed = False
            for q in range(size):
                diff = (tmp[q] ^ occ_store[slot, q]) & fp_store[slot, q]
                while diff != zero:
                    low = diff & (~diff + one)  # lowest set bit
                    j = 0
                    while (low >> np.uint64(j)) != one:
                        j += 1
                    diff ^= low
                    cell = q * size + j
                    for e in range(cell_start[cell], cell_start[cell + 1]):
                        k = cell_ray[e]
                        m = cell_index[e]
                        if m < stop_store[slot, k] and (first[k] < 0 or m < first[k]):
                            first[k] = m
                            changed = True
            if changed:
                n_cut = 0
                for k in range(n_rays):
                    if first[k] >= 0:
                        old = stop_store[slot, k]
                        new = _walk(occ, or0, oc0, h, w, r, c, dr[k], dc[k], length[k], first[k])
                        stop_store[slot, k] = new
                        walked += 1
                        first[k] = -1
                        for m in range(new, old):  # cells the ray no longer reaches
                            cut[n_cut] = (dr[k, m] + p) * size + dc[k, m] + p
                            n_cut += 1
                        for m in range(old, new):  # cells it now reaches
                            fp_store[slot, dr[k, m] + p] |= one << np.uint64(dc[k, m] + p)
                # A cell cut from one ray stays in the footprint if another ray reaches it.
                for e0 in range(n_cut):
                    cell = cut[e0]
                    reached = False
                    for e in range(cell_start[cell], cell_start[cell + 1]):
                        if cell_index[e] < stop_store[slot, cell_ray[e]]:
                            reached = True
                            break
                    if not reached:
                        q = cell // size
                        fp_store[slot, q] &= ~(one << np.uint64(cell - q * size))
        seen_store[slot] = epoch
        for q in range(size):
            occ_store[slot, q] = tmp[q]
        out[i] = slot
    return n_slots, walked


@numba.njit(cache=True)
def _change_sums(
    last: NDArray[np.bool_], occ: NDArray[np.bool_], or0: int, oc0: int, sums: NDArray[np.int32]
) -> None:  # pragma: no cover - compiled
    """Write the 2-D prefix sums of ``occ != last`` over ``occ``'s cells, then update ``last``.

    ``occ`` holds the grid's rows ``or0 ..`` and columns ``oc0 ..``; ``last`` is the whole
    grid. ``sums[i, j]`` counts the changed cells of rows ``< i`` and columns ``< j``.
    """
    n, m = occ.shape
    o8 = occ.view(np.uint8)  # (numba vectorises uint8 arithmetic, not bool)
    l8 = last.view(np.uint8)
    for j in range(m + 1):
        sums[0, j] = 0
    for i in range(n):
        sums[i + 1, 0] = 0
        o_row = o8[i]
        l_row = l8[or0 + i, oc0 : oc0 + m]
        s_prev = sums[i]
        s_row = sums[i + 1]
        row = np.int32(0)
        for j in range(m):
            row += np.int32(o_row[j] ^ l_row[j])
            s_row[j + 1] = s_prev[j + 1] + row
        for j in range(m):
            l_row[j] = o_row[j]


@numba.njit(cache=True)
def _true_batch(
    cells: NDArray[np.int64],
    w: int,
    h: int,
    gx: float,
    gy: float,
    s: float,
    seg: NDArray[np.float64],
    b_x0: float,
    b_y0: float,
    b_m: float,
    b_rows: int,
    b_cols: int,
    b_starts: NDArray[np.int64],
    b_items: NDArray[np.int64],
    theta0: float,
    n_rays: int,
    max_range: float,
    bx: NDArray[np.float64],
    by: NDArray[np.float64],
    cx: NDArray[np.float64],
    cy: NDArray[np.float64],
    t_starts: NDArray[np.int64],
    t_beams: NDArray[np.int64],
    t_radii: NDArray[np.float64],
    t_cert: NDArray[np.bool_],
    p: int,
    out: NDArray[np.uint64],
) -> None:  # pragma: no cover - compiled
    """Compute true footprints of many viewpoints with the episode's scan and mapping kernels."""
    size = 2 * p + 1
    ranges = np.empty(n_rays, dtype=np.float64)
    hit_xy = np.empty((n_rays, 2), dtype=np.float64)
    hit = np.empty(n_rays, dtype=np.bool_)
    patch = np.empty((size, size), dtype=np.uint8)
    no_grid = np.zeros((0, 0), dtype=np.uint8)
    everything = np.arange(seg.shape[0])
    one = np.uint64(1)
    for k in range(cells.shape[0]):
        v = cells[k]
        r = v // w
        c = v - r * w
        ox = gx + (c + 0.5) * s
        oy = gy + (r + 0.5) * s
        br = int(math.floor((oy - b_y0) / b_m))
        bc = int(math.floor((ox - b_x0) / b_m))
        if 0 <= br < b_rows and 0 <= bc < b_cols:
            b = br * b_cols + bc
            cand = b_items[b_starts[b] : b_starts[b + 1]]
        else:
            cand = everything
        ranges[:] = max_range
        hit[:] = False
        _scan_kernel(
            seg, cand, ox, oy, theta0, n_rays, max_range, bx, by, cx, cy, ranges, hit_xy, hit
        )
        patch[:, :] = 0
        _footprint_kernel(
            ranges,
            hit,
            hit_xy,
            gx,
            gy,
            s,
            h,
            w,
            r - p,
            c - p,
            no_grid,
            False,
            t_starts,
            t_beams,
            t_radii,
            t_cert,
            patch,
        )
        for i in range(size):
            word = np.uint64(0)
            for j in range(size):
                if patch[i, j] != 0:
                    word |= one << np.uint64(j)
            out[k, i] = word


@numba.njit(cache=True)
def _gather_true(
    nodes: NDArray[np.int64], slot_of: NDArray[np.int64], out: NDArray[np.int64]
) -> int:  # pragma: no cover - compiled
    """Set ``out[i]`` to node ``i``'s row of the store; return the number not cached."""
    missing = 0
    for i in range(nodes.shape[0]):
        slot = slot_of[nodes[i]]
        out[i] = slot
        if slot < 0:
            missing += 1
    return missing


DEFAULT_CAPACITY = 1 << 17
"""Most viewpoints a :class:`FootprintCache` allocates for at first (about 130 MB of
address space at the defaults, mapped in only as it fills)."""


class FootprintCache:
    """Per-episode cache of footprints, in compiled-friendly arrays indexed by cell.

    Parameters
    ----------
    world : World
        The true environment (for the true estimator).
    frame : GridFrame
    theta0 : float
        First ray angle of the episode, radians.
    sensor : SensorConfig
        Sensor of the would-be scans (its ``n_rays`` may be a subsample of the lidar's).
    capacity : int, optional
        Initial number of viewpoints the store holds (it grows as needed). Default: one per
        interior cell of ``world``, up to :data:`DEFAULT_CAPACITY`, so that on maps of an
        office's size it never grows (the robot's viewpoints are interior cells; an office
        IG episode fills 93% of them): its arrays are allocated zeroed, and the operating
        system maps the pages in as slots are first written, so unused capacity costs no
        resident memory, while each growth copied the whole store (2.5% of an office IG
        episode in five doublings). Reserving one per grid cell cost address space (what
        ``ulimit -v`` limits) for the cells outside the walls: 21 of the maze's 41 MB.

    """

    def __init__(
        self,
        world: World,
        frame: GridFrame,
        theta0: float,
        sensor: SensorConfig,
        capacity: int | None = None,
    ) -> None:
        self.world = world
        self.frame = frame
        self.theta0 = theta0
        self.sensor = sensor
        self.radius = patch_radius(frame, sensor.max_range_m)
        self._slot_of = np.full(frame.shape[0] * frame.shape[1], -1, dtype=np.int64)
        self._n = 0
        self._fp: NDArray[np.uint64] = np.zeros((0, 2 * self.radius + 1), dtype=np.uint64)
        self._occ: NDArray[np.uint64] = np.zeros((0, 2 * self.radius + 1), dtype=np.uint64)
        self._stops: NDArray[np.uint8] = np.zeros((0, sensor.n_rays), dtype=np.uint8)
        # The naive estimator's calls: each viewpoint's last one, and the occluders then.
        self._seen: NDArray[np.int64] = np.zeros(0, dtype=np.int64)
        self._epoch = 0
        self._last_occ = np.zeros(frame.shape, dtype=np.bool_)
        cells = int(np.count_nonzero(world.interior)) or frame.shape[0] * frame.shape[1]
        self._grow(min(cells, DEFAULT_CAPACITY) if capacity is None else capacity)
        self.computed = 0
        self.rays_walked = 0

    def _grow(self, cap: int) -> None:
        size = 2 * self.radius + 1
        fp = np.zeros((cap, size), dtype=np.uint64)
        occ = np.zeros((cap, size), dtype=np.uint64)
        stops = np.zeros((cap, self.sensor.n_rays), dtype=np.uint8)
        seen = np.full(cap, -1, dtype=np.int64)
        if self._n:
            fp[: self._n] = self._fp[: self._n]
            occ[: self._n] = self._occ[: self._n]
            stops[: self._n] = self._stops[: self._n]
            seen[: self._n] = self._seen[: self._n]
        self._fp, self._occ, self._stops, self._seen = fp, occ, stops, seen

    @property
    def store(self) -> NDArray[np.uint64]:
        """The footprints, one row of patch row words per cached viewpoint.

        Rows are what :meth:`true_rows` and :meth:`naive_rows` return; the array is replaced
        when the store grows, so read it after those calls.
        """
        return self._fp

    def true(self, nodes: NDArray[np.int64]) -> NDArray[np.uint64]:
        """Footprints of the real scans from cells ``nodes`` (flat indices), each computed once."""
        rows = self.true_rows(nodes)  # first: it may grow the store
        return self._fp[rows]

    def true_rows(self, nodes: NDArray[np.int64]) -> NDArray[np.int64]:
        """Rows of :attr:`store` holding the true footprints of cells ``nodes`` (flat)."""
        out = np.empty(len(nodes), dtype=np.int64)
        if _gather_true(nodes, self._slot_of, out):
            new = np.unique(nodes[self._slot_of[nodes] < 0])
            while self._n + len(new) > len(self._fp):
                self._grow(2 * len(self._fp))
            f, idx, sen = self.frame, self.world.index, self.sensor
            bx, by, cx, cy = beam_directions(sen.n_rays, self.theta0)
            tab = certification_table(f.cell_size, sen.n_rays, self.theta0, sen.max_range_m)
            _true_batch(
                new,
                f.shape[1],
                f.shape[0],
                f.origin_xy[0],
                f.origin_xy[1],
                f.cell_size,
                idx.segments,
                idx.origin_xy[0],
                idx.origin_xy[1],
                idx.bucket_m,
                idx.shape[0],
                idx.shape[1],
                idx.starts,
                idx.items,
                self.theta0,
                sen.n_rays,
                sen.max_range_m,
                bx,
                by,
                cx,
                cy,
                tab.starts,
                tab.beams,
                tab.radii,
                tab.certifiable,
                self.radius,
                self._fp[self._n : self._n + len(new)],
            )
            self._slot_of[new] = np.arange(self._n, self._n + len(new))
            self._n += len(new)
            self.computed += len(new)
            _gather_true(nodes, self._slot_of, out)
        return out

    def naive(
        self,
        nodes: NDArray[np.int64],
        occluders: NDArray[np.bool_],
        origin: tuple[int, int] = (0, 0),
    ) -> NDArray[np.uint64]:
        """Footprints of rays cast from cells ``nodes`` (flat indices of the full grid).

        ``occluders`` is the full grid's occluder mask, or the part of it from row and
        column ``origin`` on that holds every cell within :attr:`radius` of the nodes.
        """
        rows = self.naive_rows(nodes, occluders, origin)
        return self._fp[rows]

    def naive_rows(
        self,
        nodes: NDArray[np.int64],
        occluders: NDArray[np.bool_],
        origin: tuple[int, int] = (0, 0),
    ) -> NDArray[np.int64]:
        """Rows of :attr:`store` holding the naive footprints of ``nodes``; as :meth:`naive`.

        Calls are expected in plan order: a viewpoint seen by the previous call whose patch
        has no changed occluder since is not read again.
        """
        out = np.empty(len(nodes), dtype=np.int64)
        rng = self.sensor.max_range_m / self.frame.cell_size
        t = ray_table(self.sensor.n_rays, self.theta0, rng, self.radius)
        occ_bits = pack_rows(occluders)
        h, w = self.frame.shape
        self._epoch += 1
        changes = np.empty((occluders.shape[0] + 1, occluders.shape[1] + 1), dtype=np.int32)
        _change_sums(self._last_occ, occluders, origin[0], origin[1], changes)
        while True:
            n, walked = _gather_naive(
                nodes,
                h,
                w,
                occluders,
                origin[0],
                origin[1],
                occ_bits,
                self.radius,
                t.dr,
                t.dc,
                t.length,
                t.cell_start,
                t.cell_ray,
                t.cell_index,
                t.trie,
                self._slot_of,
                self._occ,
                self._fp,
                self._stops,
                self._seen,
                self._epoch,
                changes,
                self._n,
                out,
            )
            self.rays_walked += walked
            if n >= 0:
                self._n = n
                return out
            self._n = -1 - n  # slots handed out before the store filled up stay taken
            self._grow(2 * len(self._fp))


def pack_rows(mask: NDArray[np.bool_]) -> NDArray[np.uint64]:
    """Bit-pack each row of ``mask`` into 64-column words (bit j of word k = column 64k + j).

    >>> pack_rows(np.array([[1, 0, 1]], bool)).tolist()
    [[5]]
    """
    rows, cols = mask.shape
    out = np.empty((rows, (cols + 63) // 64), dtype=np.uint64)
    _pack_rows_kernel(np.ascontiguousarray(mask, dtype=np.bool_), out)
    return out


@numba.njit(cache=True)
def _pack_rows_kernel(mask: NDArray[np.bool_], out: NDArray[np.uint64]) -> None:  # pragma: no cover
    rows, cols = mask.shape
    one = np.uint64(1)
    for i in range(rows):
        for k in range(out.shape[1]):
            word = np.uint64(0)
            for j in range(64 * k, min(64 * k + 64, cols)):
                if mask[i, j]:
                    word |= one << np.uint64(j - 64 * k)
            out[i, k] = word


def occluders_of(
    grid: NDArray[np.uint8],
    predicted: NDArray[np.uint8] | None,
    window: tuple[int, int, int, int] | None,
    box: tuple[int, int, int, int] | None = None,
) -> NDArray[np.bool_]:
    """Occupied cells of the robot's map, with predicted occupied cells of the window added.

    Over the whole grid, or over ``box = (r0, r1, c0, c1)`` only (half-open bounds).
    """
    b0, b1, d0, d1 = box if box is not None else (0, grid.shape[0], 0, grid.shape[1])
    occ = grid[b0:b1, d0:d1] == OCCUPIED
    if predicted is not None and window is not None:
        r0, r1, c0, c1 = window
        i0, i1, j0, j1 = max(r0, b0), min(r1, b1), max(c0, d0), min(c1, d1)
        if i0 < i1 and j0 < j1:
            occ[i0 - b0 : i1 - b0, j0 - d0 : j1 - d0] |= (
                predicted[i0 - r0 : i1 - r0, j0 - c0 : j1 - c0] == OCCUPIED
            )
    return occ


# --------------------------------------------------------------------------------------
# Gains over a tree of paths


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
    occ8 = occ.view(np.uint8)  # (numba vectorises OR-ing uint8, not bool: 10x)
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
    # Every entry below is written before it is read, so none is zeroed first: the undo
    # log alone is about 2 MB a plan, and zeroing it took a sixth of the kernel's time.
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
