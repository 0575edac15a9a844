"""The robot's map: occupancy grid plus the layers derived from it, kept in step.

:class:`RobotMap` owns the occupancy grid (paper: the map M), the unobservable-cell layer,
the frontier layer and the wall penalty used to break path ties. Its only mutator,
:meth:`RobotMap.observe`, integrates one scan and updates the derived layers locally, in
the box the scan changed, so a step costs the same on a small map as on a large one.
Planners receive the map read-only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.grid import FREE, UNKNOWN, GridFrame
from darepro.sim.frontiers import (
    update_adjacent8,
    update_frontiers,
)
from darepro.sim.lidar import Scan
from darepro.sim.mapping import (
    BROKEN_GUARANTEE,
    Footprint,
    footprint,
    footprint_kernel,
    footprint_table,
    integrate,
    integrate_kernel,
)
from darepro.sim.paths import clearance, update_penalty, update_penalty_kernel, wall_penalty
from darepro.sim.ray_mapping import RayUpdate


@dataclass(frozen=True)
class MapUpdate:
    """What one scan changed.

    Parameters
    ----------
    new_free, new_occupied : ndarray of shape (K, 2), int64
        Cells ``(row, col)`` that turned free / occupied.
    new_unobservable : int
        Unknown cells newly marked unobservable.
    turned_occupied : ndarray of shape (K, 2), int64, or None
        Free cells that turned occupied (only the ray-traversal rule does this).

    """

    new_free: NDArray[np.int64]
    new_occupied: NDArray[np.int64]
    new_unobservable: int
    turned_occupied: NDArray[np.int64] | None = None

    @property
    def n_new_known(self) -> int:
        """Cells that turned from unknown to known."""
        return int(self.new_free.shape[0] + self.new_occupied.shape[0])

    def n_known_in(self, mask: NDArray[np.bool_] | None) -> int:
        """Cells of ``mask`` among those that turned from unknown to known (0 without one)."""
        if mask is None:
            return 0
        n = 0
        for cells in (self.new_free, self.new_occupied):
            if len(cells):
                n += int(mask[cells[:, 0], cells[:, 1]].sum())
        return n

    @property
    def n_changed(self) -> int:
        """Cells whose state changed (unknown to known, and free to occupied)."""
        extra = 0 if self.turned_occupied is None else int(self.turned_occupied.shape[0])
        return self.n_new_known + extra

    @property
    def changed(self) -> bool:
        """Whether any cell's state changed (``n_changed > 0``; the drivers ask at every step)."""
        turned = self.turned_occupied
        return (
            self.new_free.shape[0] > 0
            or self.new_occupied.shape[0] > 0
            or (turned is not None and turned.shape[0] > 0)
        )


class RobotMap:
    """Occupancy grid of the robot with frontier, unobservable and wall-penalty layers.

    Parameters
    ----------
    shape : tuple of int
        ``(rows, cols)`` of the grid (the world's frame).
    clearance_cap : int
        Clearance cap of the wall penalty, cells (see :mod:`darepro.sim.paths`).
    frontier_rule : str
        See :data:`darepro.sim.frontiers.FRONTIER_RULES`.
    mark_unobservable : bool
        Whether unknown cells next to the robot's scans turn unobservable
        (``protocol.unobservable``; see :mod:`darepro.sim.frontiers`).

    Attributes
    ----------
    grid : ndarray of shape (H, W), uint8
        ``UNKNOWN`` / ``FREE`` / ``OCCUPIED``.
    free : ndarray of shape (H, W), bool
        ``grid == FREE``, kept up to date (paths search it).
    unobservable : ndarray of shape (H, W), bool
        Unknown cells that stopped counting for frontiers.
    frontier : ndarray of shape (H, W), bool
    raw_frontier : ndarray of shape (H, W), bool, or None
        For ``adjacent4_decimated``: the frontier cells before thinning.
    penalty : ndarray of shape (H, W), int64
    n_frontier : int
        Number of frontier cells.

    """

    def __init__(
        self,
        shape: tuple[int, int],
        clearance_cap: int,
        frontier_rule: str = "adjacent8",
        mark_unobservable: bool = True,
    ) -> None:
        self.frontier_rule = frontier_rule
        self.mark_unobservable = mark_unobservable
        self.grid = np.zeros(shape, dtype=np.uint8)
        self.free = np.zeros(shape, dtype=np.bool_)
        self.unobservable = np.zeros(shape, dtype=np.bool_)
        self.frontier = np.zeros(shape, dtype=np.bool_)
        self.raw_frontier = (
            np.zeros(shape, dtype=np.bool_) if frontier_rule == "adjacent4_decimated" else None
        )
        self.clearance_cap = clearance_cap
        self.penalty = wall_penalty(clearance(self.grid, clearance_cap), clearance_cap)
        self.n_frontier = 0
        # work arrays of observe_scan: the footprint's patch, its new free and occupied cells
        self._patch = np.empty((0, 0), dtype=np.uint8)
        self._cells = np.empty((2, 0, 2), dtype=np.int64)

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (int(self.grid.shape[0]), int(self.grid.shape[1]))

    def mark_free(self, cell: tuple[int, int]) -> None:
        """Mark one unknown cell free (the start cell, which the robot stands in)."""
        r, c = cell
        if self.grid[r, c] == UNKNOWN:
            self.grid[r, c] = FREE
            self.free[r, c] = True
            self._refresh((r, r + 1, c, c + 1), free_changed=True)

    def observe(self, fp: Footprint, robot: tuple[int, int]) -> MapUpdate:
        """Integrate a scan's footprint taken at cell ``robot``; update derived layers.

        Only unknown cells change. Afterwards, unknown cells among the robot's 8 neighbours
        are marked unobservable (see :mod:`darepro.sim.frontiers`).

        Returns
        -------
        MapUpdate

        """
        free_cells, occ_cells = integrate(self.grid, fp)
        return self._after_scan(free_cells, occ_cells, None, robot)

    def observe_scan(
        self,
        scan: Scan,
        frame: GridFrame,
        robot: tuple[int, int],
        interior: NDArray[np.bool_] | None = None,
    ) -> tuple[MapUpdate, int]:
        """Certify a scan's footprint and integrate it: :func:`footprint` then :meth:`observe`.

        For the paper's frontier rule the footprint, the integration and every derived
        layer are updated in one compiled pass (the same operations in the same order, and
        no :class:`Footprint` built); a test compares the two. Also returns how many of the
        cells that became known lie in ``interior`` (0 without it).
        """
        if self.frontier_rule != "adjacent8":
            upd = self.observe(footprint(scan, frame, self.grid), robot)
            return upd, upd.n_known_in(interior)
        table, row0, col0 = footprint_table(scan, frame)
        size = 2 * table.radius + 1
        if self._patch.shape[0] != size:
            self._patch = np.empty((size, size), dtype=np.uint8)
            self._cells = np.empty((2, size * size, 2), dtype=np.int64)
        counts = np.empty(5, dtype=np.int64)
        inside = interior if interior is not None else np.zeros((0, 0), dtype=np.bool_)
        _observe_kernel(
            scan.ranges,
            scan.hit,
            scan.hit_xy,
            frame.origin_xy[0],
            frame.origin_xy[1],
            frame.cell_size,
            row0,
            col0,
            table.starts,
            table.beams,
            table.radii,
            table.certifiable,
            self.grid,
            self.free,
            self.unobservable,
            self.frontier,
            self.penalty,
            self.clearance_cap,
            robot[0],
            robot[1],
            inside,
            self._patch,
            self._cells,
            counts,
        )
        n_free, n_occ, n_unobs, d_frontier, n_inside = counts.tolist()
        if n_free < 0:
            raise RuntimeError(BROKEN_GUARANTEE)
        self.n_frontier += d_frontier
        free_cells = self._cells[0, :n_free].copy()
        occ_cells = self._cells[1, :n_occ].copy()
        return MapUpdate(free_cells, occ_cells, n_unobs), n_inside

    def observe_rays(self, upd: RayUpdate, robot: tuple[int, int]) -> MapUpdate:
        """Update the derived layers after :func:`~darepro.sim.ray_mapping.integrate`.

        ``upd`` has already been written into :attr:`grid`; free cells that turned occupied
        leave the free layer. Otherwise as :meth:`observe`.
        """
        turned = upd.turned_occupied
        if len(turned):
            self.free[turned[:, 0], turned[:, 1]] = False
        return self._after_scan(upd.new_free, upd.new_occupied, turned, robot)

    def _after_scan(
        self,
        free_cells: NDArray[np.int64],
        occ_cells: NDArray[np.int64],
        turned: NDArray[np.int64] | None,
        robot: tuple[int, int],
    ) -> MapUpdate:
        h, w = self.shape
        self.free[free_cells[:, 0], free_cells[:, 1]] = True

        rr, rc = robot
        nr0, nr1 = max(rr - 1, 0), min(rr + 2, h)
        nc0, nc1 = max(rc - 1, 0), min(rc + 2, w)
        n_unobs = 0
        if self.mark_unobservable:
            n_unobs = _mark_unobservable(self.grid, self.unobservable, nr0, nr1, nc0, nc1)

        free_box = _bbox(free_cells)
        boxes = [free_box, _bbox(occ_cells)]
        if n_unobs:
            boxes.append((nr0, nr1, nc0, nc1))
        if turned is not None and len(turned):
            turned_box = _bbox(turned)
            boxes.append(turned_box)
            free_box = _union([free_box, turned_box])
        box = _union(boxes)
        if box is not None:
            self.n_frontier += update_frontiers(
                self.frontier,
                self.grid,
                self.unobservable,
                box,
                self.frontier_rule,
                self.raw_frontier,
            )
        if free_box is not None:
            update_penalty(self.penalty, self.grid, free_box, self.clearance_cap)
        if turned is not None and len(turned):
            return MapUpdate(free_cells, occ_cells, n_unobs, turned)
        return MapUpdate(free_cells, occ_cells, n_unobs)

    def forget(self, cells: NDArray[np.int64]) -> None:
        """Turn known free cells ``(K, 2)`` unknown again (the public code's unreachable frontiers).

        ``protocol.unreachable_frontiers = "forget"``: frontier cells that the robot's
        search cannot reach are forgotten, so their neighbourhood is searched afresh.
        """
        if len(cells) == 0:
            return
        r, c = cells[:, 0], cells[:, 1]
        self.grid[r, c] = UNKNOWN
        self.free[r, c] = False
        box = _bbox(cells)
        assert box is not None
        self._refresh(box, free_changed=True)

    def _refresh(self, box: tuple[int, int, int, int], free_changed: bool) -> None:
        self.n_frontier += update_frontiers(
            self.frontier,
            self.grid,
            self.unobservable,
            box,
            self.frontier_rule,
            self.raw_frontier,
        )
        if free_changed:
            update_penalty(self.penalty, self.grid, box, self.clearance_cap)


@numba.njit(cache=True)
def _observe_kernel(
    ranges: NDArray[np.float64],
    hit: NDArray[np.bool_],
    hit_xy: NDArray[np.float64],
    gx: float,
    gy: float,
    s: float,
    row0: int,
    col0: int,
    t_starts: NDArray[np.int64],
    t_beams: NDArray[np.int64],
    t_radii: NDArray[np.float64],
    t_cert: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    free_layer: NDArray[np.bool_],
    unobservable: NDArray[np.bool_],
    frontier: NDArray[np.bool_],
    penalty: NDArray[np.int64],
    cap: int,
    rr: int,
    rc: int,
    interior: NDArray[np.bool_],
    patch: NDArray[np.uint8],
    cells: NDArray[np.int64],
    counts: NDArray[np.int64],
) -> None:  # pragma: no cover - compiled
    """:func:`~darepro.sim.mapping.footprint`, then :meth:`RobotMap.observe`, compiled.

    ``counts`` receives (new free, new occupied, new unobservable, change in frontier
    cells, new known cells in ``interior``); new free = -1 if a hit fell in a free cell.
    """
    h, w = grid.shape
    patch[:, :] = 0
    if footprint_kernel(
        ranges,
        hit,
        hit_xy,
        gx,
        gy,
        s,
        h,
        w,
        row0,
        col0,
        grid,
        True,
        t_starts,
        t_beams,
        t_radii,
        t_cert,
        patch,
    ):
        counts[0] = -1
        return
    free = cells[0]
    occ = cells[1]
    n_free, n_occ = integrate_kernel(grid, patch, row0, col0, free, occ)
    use_interior = interior.shape[0] > 0
    n_inside = 0
    for k in range(n_free):
        free_layer[free[k, 0], free[k, 1]] = True
        if use_interior and interior[free[k, 0], free[k, 1]]:
            n_inside += 1
    if use_interior:
        for k in range(n_occ):
            if interior[occ[k, 0], occ[k, 1]]:
                n_inside += 1
    nr0, nr1 = max(rr - 1, 0), min(rr + 2, h)
    nc0, nc1 = max(rc - 1, 0), min(rc + 2, w)
    n_unobs = _mark_unobservable(grid, unobservable, nr0, nr1, nc0, nc1)
    # the changed box, as _after_scan's _bbox and _union give it: the new cells' bounds,
    # and the robot's neighbours if any turned unobservable
    b0, b1, e0, e1 = h, -1, w, -1
    if n_free:
        b0, b1, e0, e1 = _bbox_kernel(free[:n_free])
    f0, f1, g0, g1 = b0, b1, e0, e1  # the free cells' box, for the wall penalty
    if n_occ:
        o0, o1, q0, q1 = _bbox_kernel(occ[:n_occ])
        b0, b1, e0, e1 = min(b0, o0), max(b1, o1), min(e0, q0), max(e1, q1)
    if n_unobs:
        b0, b1, e0, e1 = min(b0, nr0), max(b1, nr1), min(e0, nc0), max(e1, nc1)
    d_frontier = 0
    if n_free or n_occ or n_unobs:
        d_frontier = update_adjacent8(frontier, grid, unobservable, b0, b1, e0, e1)
    if n_free:
        update_penalty_kernel(grid, penalty, f0, f1, g0, g1, cap)
    counts[0] = n_free
    counts[1] = n_occ
    counts[2] = n_unobs
    counts[3] = d_frontier
    counts[4] = n_inside


@numba.njit(cache=True)
def _mark_unobservable(
    grid: NDArray[np.uint8], unobservable: NDArray[np.bool_], r0: int, r1: int, c0: int, c1: int
) -> int:  # pragma: no cover - compiled
    """Mark the unknown cells of the box unobservable; return how many were not already."""
    n = 0
    for r in range(r0, r1):
        for c in range(c0, c1):
            if grid[r, c] == UNKNOWN and not unobservable[r, c]:
                unobservable[r, c] = True
                n += 1
    return n


def _bbox(cells: NDArray[np.int64]) -> tuple[int, int, int, int] | None:
    """Half-open bounds ``(r0, r1, c0, c1)`` of cells ``(K, 2)``, None if there are none."""
    if len(cells) == 0:
        return None
    r0, r1, c0, c1 = _bbox_kernel(cells)
    return (r0, r1, c0, c1)


@numba.njit(cache=True)
def _bbox_kernel(cells: NDArray[np.int64]) -> tuple[int, int, int, int]:  # pragma: no cover
    r0, c0 = cells[0, 0], cells[0, 1]
    r1, c1 = r0 + 1, c0 + 1
    for i in range(1, cells.shape[0]):
        r0 = min(r0, cells[i, 0])
        r1 = max(r1, cells[i, 0] + 1)
        c0 = min(c0, cells[i, 1])
        c1 = max(c1, cells[i, 1] + 1)
    return r0, r1, c0, c1


def _union(
    boxes: list[tuple[int, int, int, int] | None],
) -> tuple[int, int, int, int] | None:
    """Return the smallest box holding every given box (None entries are ignored)."""
    real = [b for b in boxes if b is not None]
    if not real:
        return None
    return (
        min(b[0] for b in real),
        max(b[1] for b in real),
        min(b[2] for b in real),
        max(b[3] for b in real),
    )
