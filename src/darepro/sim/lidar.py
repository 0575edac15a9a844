"""The 360-degree lidar: 720 beams, 4.5 m range, exact geometry against the wall segments.

Beam ``j`` points at ``theta_j = theta0 + j * delta`` with ``delta = 2 pi / n`` and covers
the closed angular sector ``[theta_j - delta/2, theta_j + delta/2]``, so the beams tile the
full circle without gaps. Its range is the exact distance from the sensor to the nearest
wall point inside that sector (segment clipped to the sector, then point-to-segment
distance); the hit point is that wall point. A beam whose sector holds no wall closer than
the maximum range reports no hit and the maximum range.

Why beams and not infinitely thin rays: the paper requires that no cell the robot marks free
touches a wall. With thin rays this cannot be guaranteed, since a zero-thickness wall seen
end-on can lie between two adjacent rays and be missed by both. Because the beams tile the
circle, every point closer than a beam's range inside its sector is certainly wall-free, which
is what the conservative mapping in :mod:`darepro.sim.mapping` relies on. For a beam that
hits a wall straight on, the range equals the thin-ray intersection along its centre line;
the two differ only where a wall's nearest point lies off the centre line within 0.25 degrees.

``theta0``, the first beam's angle, comes from the episode seed
(:func:`first_ray_angle`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.config import SensorConfig
from darepro.world.truth import SegmentIndex

_CONE_TOL = 1e-12
"""Relative widening of each beam's sector when clipping walls, so that a wall exactly on a
sector boundary counts for both neighbouring beams (the conservative side)."""


@dataclass(frozen=True, eq=False)
class Scan:
    """One lidar scan.

    Parameters
    ----------
    origin_xy : ndarray of shape (2,), float64
        Sensor position, metres.
    theta0 : float
        Angle of beam 0, radians.
    ranges : ndarray of shape (n,), float64
        Range of each beam, metres; the maximum range where there is no hit.
    hit : ndarray of shape (n,), bool
        Whether the beam found a wall closer than the maximum range.
    hit_xy : ndarray of shape (n, 2), float64
        The nearest wall point of each beam (NaN where there is no hit), metres.
    max_range : float
        Maximum range, metres.

    """

    origin_xy: NDArray[np.float64]
    theta0: float
    ranges: NDArray[np.float64]
    hit: NDArray[np.bool_]
    hit_xy: NDArray[np.float64]
    max_range: float

    @property
    def n_rays(self) -> int:
        """Number of beams."""
        return int(self.ranges.shape[0])

    @property
    def angles(self) -> NDArray[np.float64]:
        """Centre angle of each beam, radians."""
        step = 2.0 * math.pi / self.n_rays
        return np.asarray(self.theta0 + np.arange(self.n_rays) * step, dtype=np.float64)

    def endpoints(self) -> NDArray[np.float64]:
        """Return the end of each beam's centre line at its range, shape (n, 2), metres."""
        a = self.angles
        return self.origin_xy + self.ranges[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1)


def first_ray_angle(seed: int) -> float:
    """Return the angle of beam 0 (radians in ``[0, 2 pi)``) drawn from the episode seed."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x11DA2]))
    return float(rng.uniform(0.0, 2.0 * math.pi))


def scan(
    index: SegmentIndex, origin_xy: NDArray[np.float64], theta0: float, sensor: SensorConfig
) -> Scan:
    """Cast one scan from ``origin_xy`` against the walls near it.

    Parameters
    ----------
    index : SegmentIndex
        The map's walls; only those listed for the sensor's bucket are tested.
    origin_xy : ndarray of shape (2,)
        Sensor position, metres; must not lie on a wall.
    theta0 : float
        Angle of beam 0, radians.
    sensor : SensorConfig

    Returns
    -------
    Scan

    """
    o = np.asarray(origin_xy, dtype=np.float64)
    cand = index.candidates(float(o[0]), float(o[1]))
    n = sensor.n_rays
    ranges = np.full(n, sensor.max_range_m, dtype=np.float64)
    hit_xy = np.full((n, 2), np.nan, dtype=np.float64)
    hit = np.zeros(n, dtype=np.bool_)
    bx, by, cx, cy = beam_directions(n, float(theta0))
    scan_kernel(
        index.segments,
        cand,
        o[0],
        o[1],
        theta0,
        n,
        sensor.max_range_m,
        bx,
        by,
        cx,
        cy,
        ranges,
        hit_xy,
        hit,
    )
    return Scan(o.copy(), float(theta0), ranges, hit, hit_xy, sensor.max_range_m)


@functools.lru_cache(maxsize=16)
def beam_directions(
    n: int, theta0: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Return unit vectors of the beams' sector boundaries and centres (cached).

    Returns ``(bx, by, cx, cy)``, each of shape (n,): boundary ``k`` at angle
    ``theta0 + (k - 1/2) delta`` (the start of beam ``k``'s sector; beam ``k`` ends at
    boundary ``k + 1 mod n``) and centre ``k`` at ``theta0 + k delta``.
    """
    delta = 2.0 * math.pi / n
    k = np.arange(n, dtype=np.float64)
    b = theta0 + (k - 0.5) * delta
    c = theta0 + k * delta
    out = (np.cos(b), np.sin(b), np.cos(c), np.sin(c))
    for arr in out:
        arr.setflags(write=False)
    return out


@numba.njit(cache=True)
def scan_kernel(
    seg: NDArray[np.float64],
    cand: NDArray[np.int64],
    ox: float,
    oy: float,
    theta0: float,
    n: int,
    max_range: float,
    bx: NDArray[np.float64],
    by: NDArray[np.float64],
    cx: NDArray[np.float64],
    cy: NDArray[np.float64],
    ranges: NDArray[np.float64],
    hit_xy: NDArray[np.float64],
    hit: NDArray[np.bool_],
) -> None:  # pragma: no cover - compiled
    """Fill ``ranges``, ``hit_xy`` and ``hit`` in place: the compiled loop of :func:`scan`.

    Walls ``seg[cand]`` (rows ``x0, y0, x1, y1``, metres), the sensor at ``(ox, oy)``,
    ``n`` beams from ``theta0`` with :func:`beam_directions`'s ``bx, by, cx, cy``; the
    outputs come in as ``max_range``, NaN and False. Public for compiled callers that scan
    many viewpoints at once (the true gain's footprints, :mod:`darepro.sim.gain`).
    """
    delta = 2.0 * math.pi / n
    for q in range(cand.shape[0]):
        k = cand[q]
        ax = seg[k, 0] - ox
        ay = seg[k, 1] - oy
        dx = seg[k, 2] - seg[k, 0]
        dy = seg[k, 3] - seg[k, 1]
        dd = dx * dx + dy * dy
        # Distance from the sensor to the whole segment: skip walls beyond range.
        t = -(ax * dx + ay * dy) / dd
        t = min(1.0, max(0.0, t))
        px = ax + t * dx
        py = ay + t * dy
        if px * px + py * py >= max_range * max_range:
            continue
        # Angular extent of the segment as seen from the sensor (less than pi, since the
        # sensor is not on it), unwrapped around the first end point.
        phi_a = math.atan2(ay, ax)
        phi_b = math.atan2(ay + dy, ax + dx)
        while phi_b - phi_a > math.pi:
            phi_b -= 2.0 * math.pi
        while phi_b - phi_a < -math.pi:
            phi_b += 2.0 * math.pi
        lo = min(phi_a, phi_b)
        hi = max(phi_a, phi_b)
        j_lo = int(math.floor((lo - theta0) / delta + 0.5)) - 1
        j_hi = int(math.floor((hi - theta0) / delta + 0.5)) + 1
        for jj in range(j_lo, j_hi + 1):
            j = jj % n
            j1 = (j + 1) % n
            ua_x = bx[j]
            ua_y = by[j]
            ub_x = bx[j1]
            ub_y = by[j1]
            # Inside the sector: cross(ua, p) >= 0 and cross(ub, p) <= 0, both linear in t.
            t0 = 0.0
            t1 = 1.0
            scale = math.sqrt(ax * ax + ay * ay) + math.sqrt(dd)
            tol = _CONE_TOL * scale
            # cross(ua, p(t)) = f0 + t f1 >= -tol
            f0 = ua_x * ay - ua_y * ax + tol
            f1 = ua_x * dy - ua_y * dx
            if f1 > 0.0:
                t0 = max(t0, -f0 / f1)
            elif f1 < 0.0:
                t1 = min(t1, -f0 / f1)
            elif f0 < 0.0:
                continue
            # -cross(ub, p(t)) = g0 + t g1 >= -tol
            g0 = -(ub_x * ay - ub_y * ax) + tol
            g1 = -(ub_x * dy - ub_y * dx)
            if g1 > 0.0:
                t0 = max(t0, -g0 / g1)
            elif g1 < 0.0:
                t1 = min(t1, -g0 / g1)
            elif g0 < 0.0:
                continue
            if t0 > t1:
                continue
            # Nearest point of the clipped sub-segment to the sensor.
            ts = -(ax * dx + ay * dy) / dd
            ts = min(t1, max(t0, ts))
            qx = ax + ts * dx
            qy = ay + ts * dy
            # Only the half of the sector's double cone in front of the sensor counts.
            if qx * cx[j] + qy * cy[j] <= 0.0:
                continue
            dist = math.sqrt(qx * qx + qy * qy)
            if dist < ranges[j]:
                ranges[j] = dist
                hit_xy[j, 0] = qx + ox
                hit_xy[j, 1] = qy + oy
                hit[j] = True
