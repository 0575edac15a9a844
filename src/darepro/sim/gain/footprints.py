"""Footprints of would-be scans, and the per-episode cache that keeps them.

* **true** (:func:`true_footprint`): the real scan against the true environment through
  the episode's lidar and conservative mapping; it depends only on the viewpoint, so each
  is computed once per episode.
* **naive** (:func:`~darepro.sim.gain.ray_table.naive_footprint`): rays on the robot's map
  with predictions applied, unknown cells not occluding; cached per viewpoint and brought
  up to date when an occluder within range changes.

:class:`FootprintCache` holds both kinds in compiled-friendly arrays indexed by cell.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.config import SensorConfig
from darepro.grid import UNKNOWN, GridFrame
from darepro.sim.gain.bits import bits_of_patch, pack_rows, patch_bits
from darepro.sim.gain.ray_table import Trie, cast_trie, ray_table, walk
from darepro.sim.lidar import beam_directions, scan, scan_kernel
from darepro.sim.mapping import certification_table, footprint, footprint_kernel, patch_radius
from darepro.world.truth import World


def true_footprint(
    world: World, cell: tuple[int, int], theta0: float, sensor: SensorConfig
) -> NDArray[np.uint64]:
    """Return the cells a real scan from ``cell`` would certify, as patch row words."""
    sc = scan(world.index, world.frame.center_of(cell), theta0, sensor)
    fp = footprint(sc, world.frame)
    return bits_of_patch(fp.patch != UNKNOWN)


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
        patch_bits(occ_bits, r - or0, c - oc0, p, tmp)
        if slot < 0:
            if n_slots >= fp_store.shape[0]:
                return -1 - n_slots, walked
            slot = n_slots
            n_slots += 1
            slot_of[v] = slot
            cast_trie(occ, or0, oc0, h, w, r, c, p, trie, length, stop_store[slot], fp_store[slot])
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
                        new = walk(occ, or0, oc0, h, w, r, c, dr[k], dc[k], length[k], first[k])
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
        scan_kernel(
            seg, cand, ox, oy, theta0, n_rays, max_range, bx, by, cx, cy, ranges, hit_xy, hit
        )
        patch[:, :] = 0
        footprint_kernel(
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
        office's size it never grows (the robot's viewpoints are interior cells): its arrays
        are allocated zeroed, and the operating system maps the pages in as slots are first
        written, so unused capacity costs no resident memory, while a growth copies the
        whole store. One per interior cell, not per grid cell, keeps the address space
        (what ``ulimit -v`` limits) free of the cells outside the walls.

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
