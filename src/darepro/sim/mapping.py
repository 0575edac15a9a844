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
square edge the distance ``x / cos(phi)`` is convex in the angle ``phi``. The robot always
scans from a cell centre with the episode's fixed beam directions, so these farthest
radii are computed once per sensor (:func:`certification_table`) and each scan only
compares them with its ranges.
"""

from __future__ import annotations

import functools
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


@dataclass(frozen=True, eq=False)
class CertificationTable:
    """The geometry of free-cell certification around a sensor at a cell centre.

    The robot always stands at a cell centre and the beam directions are fixed for an
    episode, so for every cell of the patch around the sensor the beams its square overlaps,
    and the farthest radius of the square inside each, are the same for every scan. A cell
    is free iff ``radius + SLACK_M < ranges[beam]`` for all its entries.

    Parameters
    ----------
    radius : int
        Patch half-size ``P``, cells; the patch is ``(2P+1) x (2P+1)``.
    starts : ndarray of shape ((2P+1)**2 + 1,), int64
        CSR offsets of each patch cell's entries (row-major); a cell reaching beyond the
        maximum range has none and a ``-1`` in ``certifiable``.
    beams : ndarray of shape (E,), int64
        Beam index of each entry.
    radii : ndarray of shape (E,), float64
        Farthest distance (metres) of the grown square within that beam's sector.
    certifiable : ndarray of shape (2P+1, 2P+1), bool
        Cells whose square lies within the maximum range.

    """

    radius: int
    starts: NDArray[np.int64]
    beams: NDArray[np.int64]
    radii: NDArray[np.float64]
    certifiable: NDArray[np.bool_]


@functools.lru_cache(maxsize=16)
def certification_table(
    cell_size: float,
    n_rays: int,
    theta0: float,
    max_range: float,
    dx: float = 0.0,
    dy: float = 0.0,
) -> CertificationTable:
    """Return the :class:`CertificationTable` of a sensor (cached per argument tuple).

    ``(dx, dy)``, metres, is the sensor's offset from the centre of its cell (zero for the
    paper protocol's robot, which always scans from a cell centre; line-of-sight motion
    scans from anywhere).
    """
    p = int(math.ceil(max_range / cell_size)) + 1
    size = 2 * p + 1
    counts = np.zeros(size * size, dtype=np.int64)
    cert = np.zeros((size, size), dtype=np.bool_)
    _table_kernel(
        cell_size,
        p,
        n_rays,
        theta0,
        max_range,
        counts,
        np.zeros(0, np.int64),
        np.zeros(0),
        cert,
        True,
        dx,
        dy,
    )
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    beams = np.zeros(int(starts[-1]), dtype=np.int64)
    radii = np.zeros(int(starts[-1]), dtype=np.float64)
    _table_kernel(
        cell_size, p, n_rays, theta0, max_range, starts, beams, radii, cert, False, dx, dy
    )
    for arr in (starts, beams, radii, cert):
        arr.setflags(write=False)
    return CertificationTable(p, starts, beams, radii, cert)


def footprint(scan: Scan, frame: GridFrame, known: NDArray[np.uint8] | None = None) -> Footprint:
    """Return the cells certified free or occupied by one scan.

    Parameters
    ----------
    scan : Scan
        Taken from any point of ``frame`` (the paper protocol's robot scans from cell centres).
    frame : GridFrame
    known : ndarray of shape frame.shape, uint8, optional
        The robot's map; cells already known are skipped (left ``UNKNOWN`` in the patch),
        which is only a saving of time. Without it the full footprint is returned.

    Returns
    -------
    Footprint

    """
    table, row0, col0 = footprint_table(scan, frame)
    p = table.radius
    patch = np.zeros((2 * p + 1, 2 * p + 1), dtype=np.uint8)
    grid = known if known is not None else np.zeros((0, 0), dtype=np.uint8)
    bad = footprint_kernel(
        scan.ranges,
        scan.hit,
        scan.hit_xy,
        frame.origin_xy[0],
        frame.origin_xy[1],
        frame.cell_size,
        frame.shape[0],
        frame.shape[1],
        row0,
        col0,
        grid,
        known is not None,
        table.starts,
        table.beams,
        table.radii,
        table.certifiable,
        patch,
    )
    if bad:
        raise RuntimeError(BROKEN_GUARANTEE)
    return Footprint(patch, row0, col0)


BROKEN_GUARANTEE = (
    "internal error: a lidar hit fell inside a cell the map holds as free; "
    "the conservative mapping guarantee is broken"
)


def footprint_table(scan: Scan, frame: GridFrame) -> tuple[CertificationTable, int, int]:
    """Return the certification table of a scan and the grid cell of its patch's corner.

    The table of a scan from its cell's centre (the paper protocol's robot), or of its
    offset from that centre (line-of-sight motion).
    """
    rc = frame.cell_of(scan.origin_xy)
    centre = frame.center_of(rc)
    off_x = float(scan.origin_xy[0] - centre[0])
    off_y = float(scan.origin_xy[1] - centre[1])
    if max(abs(off_x), abs(off_y)) > 1e-9:  # off a cell centre (line-of-sight motion)
        table = certification_table(
            frame.cell_size, scan.n_rays, scan.theta0, scan.max_range, off_x, off_y
        )
    else:
        table = certification_table(frame.cell_size, scan.n_rays, scan.theta0, scan.max_range)
    p = table.radius
    return table, int(rc[0]) - p, int(rc[1]) - p


def integrate(
    grid: NDArray[np.uint8], fp: Footprint
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Write a footprint into the robot's map, in place; only unknown cells change.

    Parameters
    ----------
    grid : ndarray of shape (H, W), uint8
        The robot's map, modified in place.
    fp : Footprint

    Returns
    -------
    new_free, new_occupied : ndarray of shape (K, 2), int64
        Cells ``(row, col)`` that turned free and occupied, in row-major order.

    """
    p = np.ascontiguousarray(fp.patch, dtype=np.uint8)
    n = p.shape[0] * p.shape[1]
    free = np.empty((n, 2), dtype=np.int64)
    occ = np.empty((n, 2), dtype=np.int64)
    n_free, n_occ = integrate_kernel(grid, p, fp.row0, fp.col0, free, occ)
    return free[:n_free].copy(), occ[:n_occ].copy()


@numba.njit(cache=True)
def integrate_kernel(
    grid: NDArray[np.uint8],
    patch: NDArray[np.uint8],
    row0: int,
    col0: int,
    free: NDArray[np.int64],
    occ: NDArray[np.int64],
) -> tuple[int, int]:  # pragma: no cover - compiled
    """Write the patch's known cells into unknown ones: the compiled loop of :func:`integrate`.

    ``patch``'s element ``[0, 0]`` is grid cell ``(row0, col0)``; the cells turned free and
    occupied go to ``free`` and ``occ`` (rows ``(row, col)``), their numbers are returned.
    Public for the robot map's one-pass scan update (:mod:`darepro.sim.robot_map`).
    """
    h, w = grid.shape
    n_free = 0
    n_occ = 0
    for i in range(patch.shape[0]):
        r = row0 + i
        if r < 0 or r >= h:
            continue
        for j in range(patch.shape[1]):
            c = col0 + j
            if c < 0 or c >= w or grid[r, c] != UNKNOWN:
                continue
            v = patch[i, j]
            if v == FREE:
                grid[r, c] = FREE
                free[n_free, 0] = r
                free[n_free, 1] = c
                n_free += 1
            elif v == OCCUPIED:
                grid[r, c] = OCCUPIED
                occ[n_occ, 0] = r
                occ[n_occ, 1] = c
                n_occ += 1
    return n_free, n_occ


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
def _table_kernel(
    s: float,
    p: int,
    n: int,
    theta0: float,
    max_range: float,
    starts: NDArray[np.int64],
    beams: NDArray[np.int64],
    radii: NDArray[np.float64],
    cert: NDArray[np.bool_],
    count_only: bool,
    dx: float,
    dy: float,
) -> None:  # pragma: no cover - compiled
    """Fill the certification table (first pass: count entries per cell into ``starts``)."""
    delta = 2.0 * math.pi / n
    size = 2 * p + 1
    cang = np.empty(4, dtype=np.float64)
    crad = np.empty(4, dtype=np.float64)
    g = GROW_M
    for i in range(size):
        for j in range(size):
            cell = i * size + j
            # The sensor is at the centre of cell (p, p) plus (dx, dy): at the centre the
            # offsets are exact multiples of s/2 (x - 0.0 is x exactly).
            x0 = (j - p - 0.5) * s - g - dx
            x1 = (j - p + 0.5) * s + g - dx
            y0 = (i - p - 0.5) * s - g - dy
            y1 = (i - p + 0.5) * s + g - dy
            far = math.sqrt(max(x0 * x0, x1 * x1) + max(y0 * y0, y1 * y1))
            if far + SLACK_M >= max_range:
                continue
            cert[i, j] = True
            cang[0] = math.atan2(y0, x0)
            cang[1] = math.atan2(y0, x1)
            cang[2] = math.atan2(y1, x1)
            cang[3] = math.atan2(y1, x0)
            crad[0] = math.sqrt(x0 * x0 + y0 * y0)
            crad[1] = math.sqrt(x1 * x1 + y0 * y0)
            crad[2] = math.sqrt(x1 * x1 + y1 * y1)
            crad[3] = math.sqrt(x0 * x0 + y1 * y1)
            if x0 <= 0.0 <= x1 and y0 <= 0.0 <= y1:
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
            q = starts[cell]
            for kk in range(k_lo, k_hi + 1):
                a = max(theta0 + (kk - 0.5) * delta, lo)
                b = min(theta0 + (kk + 0.5) * delta, hi)
                if a > b:
                    continue
                if count_only:
                    starts[cell] += 1
                else:
                    beams[q] = kk % n
                    radii[q] = _sector_max_radius(x0, x1, y0, y1, a, b, cang, crad)
                    q += 1


@numba.njit(cache=True)
def footprint_kernel(
    ranges: NDArray[np.float64],
    hit: NDArray[np.bool_],
    hit_xy: NDArray[np.float64],
    gx: float,
    gy: float,
    s: float,
    rows: int,
    cols: int,
    row0: int,
    col0: int,
    grid: NDArray[np.uint8],
    use_grid: bool,
    starts: NDArray[np.int64],
    beams: NDArray[np.int64],
    radii: NDArray[np.float64],
    cert: NDArray[np.bool_],
    patch: NDArray[np.uint8],
) -> bool:  # pragma: no cover - compiled
    """Certify a scan into ``patch`` (zeros on entry): the compiled loop of :func:`footprint`.

    A scan's ranges, hits and hit points (metres), the grid's origin ``(gx, gy)``, cell
    size ``s`` and shape, the patch's first cell ``(row0, col0)``, the known map ``grid``
    (read where ``use_grid``), and the :class:`CertificationTable` arrays. Returns True
    when a hit falls in a cell the map knows free (:data:`BROKEN_GUARANTEE`). Public for
    compiled callers: the robot map's one-pass update and the true gain's footprints.
    """
    n = ranges.shape[0]
    size = patch.shape[0]
    # Free cells: every table entry of the cell must lie inside its beam's range.
    for i in range(size):
        r = row0 + i
        if r < 0 or r >= rows:
            continue
        for j in range(size):
            c = col0 + j
            if c < 0 or c >= cols or not cert[i, j]:
                continue
            if use_grid and grid[r, c] != UNKNOWN:
                continue
            ok = True
            cell = i * size + j
            for q in range(starts[cell], starts[cell + 1]):
                if not (radii[q] + SLACK_M < ranges[beams[q]]):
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


# --------------------------------------------------------------------------------------
# The authors' public code's rule: ray traversal (protocol.mapping = "ray_traversal")
