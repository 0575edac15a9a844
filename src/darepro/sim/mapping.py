"""Conservative occupancy mapping: the paper's guarantee that free means collision-free.

The robot's map has three states per cell (:data:`~darepro.grid.UNKNOWN`,
:data:`~darepro.grid.FREE`, :data:`~darepro.grid.OCCUPIED`). A scan turns a cell

* **occupied** when the cell's closed square contains a beam's hit point (a point on a
  wall, so the cell certainly touches a wall), and
* **free** when every point of its closed square (grown by :data:`GROW_M`) lies, within some
  beam's sector, closer to the sensor than that beam's range minus :data:`SLACK_M`. The
  beams tile the circle and each range is the distance to the nearest wall in its sector,
  so such a square holds no wall point and touches no wall.

No cell marked free touches a wall, hence every 8-connected path through free cells is
collision-free (a diagonal step passes through the corner the two cells share). Only
unknown cells are updated: known cells are never wrong, so they never change.

The test for one cell and one beam is exact: the farthest point of the square inside the
sector lies at a sector boundary or at a square corner inside the sector, because along a
square edge the distance ``x / cos(phi)`` is convex in the angle ``phi``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.grid import FREE, OCCUPIED, UNKNOWN, GridFrame
from darepro.sim.lidar import Scan

GROW_M = 1e-7
"""Each square is grown by this much, metres, before it is certified free."""
SLACK_M = 1e-6
"""A certified square stays this far, metres, inside every beam's range."""
HIT_EPS_M = 1e-10
"""A hit point marks occupied every cell whose square, grown by this, contains it."""


@dataclass(frozen=True, eq=False)
class Footprint:
    """What one scan certifies, as a patch of cells around the sensor.

    Parameters
    ----------
    patch : ndarray of shape (P, P), uint8
        ``FREE`` or ``OCCUPIED`` where the scan certifies the cell, ``UNKNOWN`` elsewhere.
    row0, col0 : int
        Grid cell of ``patch[0, 0]``; the patch may extend beyond the grid, whose outside
        cells are never certified.

    """

    patch: NDArray[np.uint8]
    row0: int
    col0: int

    def cells(self, state: np.uint8) -> NDArray[np.int64]:
        """Return the grid cells ``(row, col)`` the scan certifies as ``state``, shape (K, 2)."""
        rr, cc = np.nonzero(self.patch == state)
        return np.stack([rr + self.row0, cc + self.col0], axis=1).astype(np.int64)


def patch_radius(frame: GridFrame, max_range_m: float) -> int:
    """Half-size, in cells, of the patch that holds every cell a scan can certify."""
    return int(math.ceil(max_range_m / frame.cell_size)) + 1


def footprint(scan: Scan, frame: GridFrame, known: NDArray[np.uint8] | None = None) -> Footprint:
    """Return the cells certified free or occupied by one scan.

    Parameters
    ----------
    scan : Scan
        Taken from a cell centre of ``frame``.
    frame : GridFrame
    known : ndarray of shape frame.shape, uint8, optional
        The robot's map; cells already known are skipped (left ``UNKNOWN`` in the patch),
        which is only a saving of time. Without it the full footprint is returned.

    Returns
    -------
    Footprint

    """
    p = patch_radius(frame, scan.max_range)
    rc = frame.cell_of(scan.origin_xy)
    row0, col0 = int(rc[0]) - p, int(rc[1]) - p
    patch = np.zeros((2 * p + 1, 2 * p + 1), dtype=np.uint8)
    grid = known if known is not None else np.zeros((0, 0), dtype=np.uint8)
    bad = _footprint_kernel(
        scan.origin_xy[0],
        scan.origin_xy[1],
        scan.theta0,
        scan.ranges,
        scan.hit,
        scan.hit_xy,
        scan.max_range,
        frame.origin_xy[0],
        frame.origin_xy[1],
        frame.cell_size,
        frame.shape[0],
        frame.shape[1],
        row0,
        col0,
        grid,
        known is not None,
        patch,
    )
    if bad:
        raise RuntimeError(
            "internal error: a lidar hit fell inside a cell the map holds as free; "
            "the conservative mapping guarantee is broken"
        )
    return Footprint(patch, row0, col0)


def integrate(grid: NDArray[np.uint8], fp: Footprint) -> tuple[int, int]:
    """Write a footprint into the robot's map, in place; only unknown cells change.

    Parameters
    ----------
    grid : ndarray of shape (H, W), uint8
        The robot's map, modified in place.
    fp : Footprint

    Returns
    -------
    n_free, n_occupied : int
        Numbers of cells that turned free and occupied.

    """
    h, w = grid.shape
    p = fp.patch
    r0, c0 = max(fp.row0, 0), max(fp.col0, 0)
    r1, c1 = min(fp.row0 + p.shape[0], h), min(fp.col0 + p.shape[1], w)
    if r0 >= r1 or c0 >= c1:
        return 0, 0
    sub = grid[r0:r1, c0:c1]
    ps = p[r0 - fp.row0 : r1 - fp.row0, c0 - fp.col0 : c1 - fp.col0]
    unknown = sub == UNKNOWN
    new_free = unknown & (ps == FREE)
    new_occ = unknown & (ps == OCCUPIED)
    sub[new_free] = FREE
    sub[new_occ] = OCCUPIED
    return int(new_free.sum()), int(new_occ.sum())


@numba.njit(cache=True)
def _far_exit(x0: float, x1: float, y0: float, y1: float, phi: float) -> float:  # pragma: no cover
    """Distance from the origin along angle ``phi`` to where the ray leaves the box."""
    c = math.cos(phi)
    s = math.sin(phi)
    tx = math.inf
    ty = math.inf
    if c > 1e-15:
        tx = x1 / c
    elif c < -1e-15:
        tx = x0 / c
    if s > 1e-15:
        ty = y1 / s
    elif s < -1e-15:
        ty = y0 / s
    return min(tx, ty)


@numba.njit(cache=True)
def _sector_max_radius(
    x0: float,
    x1: float,
    y0: float,
    y1: float,
    a: float,
    b: float,
    cang: NDArray[np.float64],
    crad: NDArray[np.float64],
) -> float:  # pragma: no cover - compiled
    """Farthest distance from the origin of the box's points with angle in ``[a, b]``."""
    m = max(_far_exit(x0, x1, y0, y1, a), _far_exit(x0, x1, y0, y1, b))
    tol = 1e-12
    two_pi = 2.0 * math.pi
    for k in range(4):
        phi = cang[k]
        for shift in (-two_pi, 0.0, two_pi):
            q = phi + shift
            if a - tol <= q <= b + tol:
                m = max(m, crad[k])
    return m


@numba.njit(cache=True)
def _footprint_kernel(
    ox: float,
    oy: float,
    theta0: float,
    ranges: NDArray[np.float64],
    hit: NDArray[np.bool_],
    hit_xy: NDArray[np.float64],
    max_range: float,
    gx: float,
    gy: float,
    s: float,
    rows: int,
    cols: int,
    row0: int,
    col0: int,
    grid: NDArray[np.uint8],
    use_grid: bool,
    patch: NDArray[np.uint8],
) -> bool:  # pragma: no cover - compiled
    n = ranges.shape[0]
    delta = 2.0 * math.pi / n
    size = patch.shape[0]
    cang = np.empty(4, dtype=np.float64)
    crad = np.empty(4, dtype=np.float64)
    g = GROW_M
    # Free cells.
    for i in range(size):
        r = row0 + i
        if r < 0 or r >= rows:
            continue
        for j in range(size):
            c = col0 + j
            if c < 0 or c >= cols:
                continue
            if use_grid and grid[r, c] != UNKNOWN:
                continue
            x0 = gx + c * s - ox - g
            x1 = gx + (c + 1) * s - ox + g
            y0 = gy + r * s - oy - g
            y1 = gy + (r + 1) * s - oy + g
            # Nearest point of the box to the sensor: skip boxes reaching beyond range.
            far = math.sqrt(max(x0 * x0, x1 * x1) + max(y0 * y0, y1 * y1))
            if far + SLACK_M >= max_range:
                continue
            cang[0] = math.atan2(y0, x0)
            cang[1] = math.atan2(y0, x1)
            cang[2] = math.atan2(y1, x1)
            cang[3] = math.atan2(y1, x0)
            crad[0] = math.sqrt(x0 * x0 + y0 * y0)
            crad[1] = math.sqrt(x1 * x1 + y0 * y0)
            crad[2] = math.sqrt(x1 * x1 + y1 * y1)
            crad[3] = math.sqrt(x0 * x0 + y1 * y1)
            inside = x0 <= 0.0 <= x1 and y0 <= 0.0 <= y1
            if inside:
                k_lo = 0
                k_hi = n - 1
                lo = -math.inf
                hi = math.inf
            else:
                phc = math.atan2(0.5 * (y0 + y1), 0.5 * (x0 + x1))
                lo = math.inf
                hi = -math.inf
                for k in range(4):
                    d = cang[k] - phc
                    while d > math.pi:
                        d -= 2.0 * math.pi
                    while d <= -math.pi:
                        d += 2.0 * math.pi
                    cang[k] = phc + d
                    lo = min(lo, cang[k])
                    hi = max(hi, cang[k])
                k_lo = int(math.floor((lo - theta0) / delta + 0.5)) - 1
                k_hi = int(math.floor((hi - theta0) / delta + 0.5)) + 1
            ok = True
            for kk in range(k_lo, k_hi + 1):
                a = theta0 + (kk - 0.5) * delta
                b = theta0 + (kk + 0.5) * delta
                a = max(a, lo)
                b = min(b, hi)
                if a > b:
                    continue
                m = _sector_max_radius(x0, x1, y0, y1, a, b, cang, crad)
                if not (m + SLACK_M < ranges[kk % n]):
                    ok = False
                    break
            if ok:
                patch[i, j] = FREE
    # Occupied cells: every cell whose closed square contains a hit point.
    bad = False
    for q in range(n):
        if not hit[q]:
            continue
        hx = (hit_xy[q, 0] - gx) / s
        hy = (hit_xy[q, 1] - gy) / s
        e = HIT_EPS_M / s
        for c in range(int(math.floor(hx - e)), int(math.floor(hx + e)) + 1):
            for r in range(int(math.floor(hy - e)), int(math.floor(hy + e)) + 1):
                i = r - row0
                j = c - col0
                if r < 0 or r >= rows or c < 0 or c >= cols:
                    continue
                if i < 0 or i >= size or j < 0 or j >= size:
                    continue
                if patch[i, j] == FREE:
                    bad = True
                if use_grid:
                    if grid[r, c] == FREE:
                        bad = True
                    if grid[r, c] != UNKNOWN:
                        continue
                patch[i, j] = OCCUPIED
    return bad
