"""The office environment (paper, Fig. 3a): a floor plan of thin walls with doors.

The paper's office comes from a real floor plan: 4755 m2 of interior in a 132 x 44 m
bounding box, "small cubicles and large lecture halls", "rooms-within-rooms, looping
corridors, and wide-open spaces". darepro draws one in the same spirit (all lengths metres,
y up)::

    +-----------------------------------------------------------------------+  y = 44
    | north band: rows of offices, suites, labs and lounges                  |
    +-----------------------------------------------------------------------+
    |                       corridor C2                                      |
    +--+------------+--+-------------+--+------------+--+----------+--+-----+
    |  | lecture    |  | open plan   |  | rooms      |  | ...      |  |     |
    |  | hall       |  | + cubicles  |  | back to    |  |          |  |     |
    +--+------------+--+-------------+--+------------+--+----------+--+-----+
    |                       corridor C1                                      |
    +-----------------------------------------------------------------------+
    | south band                                                             |
    +-----------------------------------------------------------------------+  y = 0

The two long corridors and the vertical corridors between the middle blocks form loops.
Middle blocks are lecture halls (a hall with doors on both corridors and a strip of small
rooms), open-plan areas (wide openings, pods of cubicles and a meeting room inside) and room
clusters (two rows of rooms back to back, some with a store room inside). Each band is a row
of units of random width: two stacked offices, a suite (front room and back rooms behind
it), a lab with two doors or a lounge open to the corridor; neighbouring units are
sometimes joined by a door. Every door is ``door_min_m``-``door_max_m`` wide and kept clear
of wall junctions, so the conservative map sees at least two free cells across it.
Positions are on a 5 cm lattice, so walls meet exactly.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import box

from darepro.config import spec
from darepro.world.generators.geometry import check_seed, quantize
from darepro.world.mapfile import WallMap, segments_from_geometry

_STREAM = 0x0FF1CE
"""Seed-sequence key of the office generator's random stream."""

LATTICE_M = 0.05
"""Every wall end and door edge lies on this lattice, metres."""

DOOR_MARGIN_M = 0.4
"""Smallest distance from a door to the end of its wall, metres."""


@dataclass(frozen=True)
class OfficeConfig:
    """Shape of the generated office."""

    width_m: float = field(default=132.0, metadata=spec("bounding box width", unit="m", gt=40.0))
    height_m: float = field(default=44.0, metadata=spec("bounding box height", unit="m", gt=30.0))
    corridor_m: float = field(
        default=2.4, metadata=spec("corridor width", unit="m", ge=1.2, le=6.0)
    )
    band_m: float = field(
        default=11.0, metadata=spec("depth of the north and south rows of rooms", unit="m", ge=6.0)
    )
    middle_blocks: int = field(
        default=6, metadata=spec("blocks between the two corridors", ge=4, le=12)
    )
    lecture_halls: int = field(default=2, metadata=spec("middle blocks that are halls", ge=0))
    open_plans: int = field(default=2, metadata=spec("middle blocks that are open plan", ge=0))
    door_min_m: float = field(
        default=0.9, metadata=spec("narrowest door", unit="m", ge=0.9, le=3.0)
    )
    door_max_m: float = field(default=1.2, metadata=spec("widest door", unit="m", ge=0.9, le=3.0))
    notch_min_m: float = field(
        default=26.0, metadata=spec("narrowest recess of the outline", unit="m", ge=3.0)
    )
    notch_max_m: float = field(
        default=36.0, metadata=spec("widest recess of the outline", unit="m", ge=3.0)
    )
    unit_max_m: float = field(
        default=8.0, metadata=spec("widest unit of the north and south bands", unit="m", ge=6.0)
    )


def generate(seed: int, config: OfficeConfig | None = None) -> WallMap:
    """Generate the office for ``seed`` (see the module docstring).

    Parameters
    ----------
    seed : int
        Seed, ``0 <= seed < 2**63``.
    config : OfficeConfig, optional

    Returns
    -------
    WallMap
        Quantized walls, sorted; bounding box ``[0, width_m] x [0, height_m]``.

    """
    cfg = config if config is not None else OfficeConfig()
    rng = np.random.default_rng(np.random.SeedSequence([check_seed(seed), _STREAM]))
    plan = _Plan(rng, cfg)
    w, h, c, b = cfg.width_m, cfg.height_m, cfg.corridor_m, cfg.band_m
    south, north = _notch(plan), _notch(plan)
    outline = box(0.0, 0.0, w, h).difference(
        shapely.union_all(
            [box(south[0], 0.0, south[1], south[2]), box(north[0], h - north[2], north[1], h)]
        )
    )
    for x0, y0, x1, y1 in segments_from_geometry(outline).tolist():
        plan.wall(x0, y0, x1, y1)
    _band(plan, 0.0, w, 0.0, b, corridor_above=True, notch=south)
    _band(plan, 0.0, w, h - b, h, corridor_above=False, notch=north)
    _middle(plan, b + c, h - b - c)
    return WallMap(plan.segments(), name=f"office(seed={seed})")


def _notch(plan: _Plan) -> tuple[float, float, float]:
    """Return ``(x0, x1, depth)`` of a recess in the building's outline on one long side."""
    cfg = plan.cfg
    width = plan.uniform(cfg.notch_min_m, cfg.notch_max_m)
    x0 = plan.uniform(12.0, cfg.width_m - 12.0 - width)
    depth = plan.uniform(0.45 * cfg.band_m, 0.6 * cfg.band_m)
    return (x0, _snap(x0 + width), depth)


def _snap(v: float) -> float:
    return round(round(v / LATTICE_M) * LATTICE_M, 2)


class _Plan:
    """Walls and door openings being drawn; doors are cut out of the walls at the end."""

    def __init__(self, rng: np.random.Generator, cfg: OfficeConfig) -> None:
        self.rng = rng
        self.cfg = cfg
        self.walls: list[tuple[float, float, float, float]] = []
        self.cuts: list[tuple[float, float, float, float]] = []

    def wall(self, x0: float, y0: float, x1: float, y1: float) -> None:
        self.walls.append((_snap(x0), _snap(y0), _snap(x1), _snap(y1)))

    def rect(self, x0: float, y0: float, x1: float, y1: float) -> None:
        self.wall(x0, y0, x1, y0)
        self.wall(x1, y0, x1, y1)
        self.wall(x1, y1, x0, y1)
        self.wall(x0, y1, x0, y0)

    def uniform(self, lo: float, hi: float) -> float:
        return _snap(float(self.rng.uniform(lo, hi)))

    def door(
        self, horizontal: bool, at: float, lo: float, hi: float, width: float | None = None
    ) -> None:
        """Cut a door in the wall ``y = at`` (``horizontal``) or ``x = at``, within [lo, hi]."""
        wd = width if width is not None else self.uniform(self.cfg.door_min_m, self.cfg.door_max_m)
        a = self.uniform(lo + DOOR_MARGIN_M, hi - DOOR_MARGIN_M - wd)
        self.opening(horizontal, at, a, a + wd)

    def opening(self, horizontal: bool, at: float, a: float, b: float) -> None:
        """Cut the wall ``y = at`` (or ``x = at``) between ``a`` and ``b``."""
        e = LATTICE_M / 2
        if horizontal:
            self.cuts.append((_snap(a), _snap(at) - e, _snap(b), _snap(at) + e))
        else:
            self.cuts.append((_snap(at) - e, _snap(a), _snap(at) + e, _snap(b)))

    def segments(self) -> NDArray[np.float64]:
        lines = shapely.union_all(shapely.linestrings(np.array(self.walls).reshape(-1, 2, 2)))
        cut = shapely.union_all([box(*c) for c in self.cuts])
        walls = shapely.line_merge(lines.difference(cut))
        seg = quantize(segments_from_geometry(walls))
        flip = (seg[:, 0] > seg[:, 2]) | ((seg[:, 0] == seg[:, 2]) & (seg[:, 1] > seg[:, 3]))
        seg[flip] = seg[flip][:, [2, 3, 0, 1]]
        order = np.lexsort((seg[:, 3], seg[:, 2], seg[:, 1], seg[:, 0]))
        return np.ascontiguousarray(seg[order])


# --------------------------------------------------------------------------------------
# The north and south bands: a row of units along a corridor


def _band(
    plan: _Plan,
    x0: float,
    x1: float,
    y0: float,
    y1: float,
    corridor_above: bool,
    notch: tuple[float, float, float],
) -> None:
    """Fill the band ``[x0, x1] x [y0, y1]`` with units, doors facing the corridor.

    Units over the recess ``notch = (xa, xb, depth)`` of the outline are ``depth`` shallower.
    """
    hi = plan.cfg.unit_max_m
    edges = _split(plan, x0, notch[0], 3.0, hi)[:-1] + _split(plan, notch[0], notch[1], 3.0, hi)
    edges = edges[:-1] + _split(plan, notch[1], x1, 3.0, hi)
    cy = y1 if corridor_above else y0  # the corridor-side wall
    previous_front: tuple[float, float] | None = None
    for ua, ub in itertools.pairwise(edges):
        in_notch = notch[0] <= ua and ub <= notch[1]
        depth = (y1 - y0) - (notch[2] if in_notch else 0.0)
        far = cy - depth if corridor_above else cy + depth
        plan.rect(ua, min(cy, far), ub, max(cy, far))
        width = ub - ua
        kind = _unit_kind(plan, width, depth)
        front = None  # y-range of the room touching the corridor, if the unit has one
        if kind == "lounge":
            plan.opening(True, cy, ua + 0.6, ub - 0.6)
        elif kind == "lab":
            plan.door(True, cy, ua, ua + width / 2)
            plan.door(True, cy, ua + width / 2, ub)
            front = (min(cy, far), max(cy, far))
        elif kind == "single":
            plan.door(True, cy, ua, ub)
            front = (min(cy, far), max(cy, far))
        else:
            d_front = plan.uniform(3.8, 5.5) if kind == "suite" else plan.uniform(4.5, depth - 4.5)
            fy = cy - d_front if corridor_above else cy + d_front
            plan.wall(ua, fy, ub, fy)
            plan.door(True, cy, ua, ub)
            front = (min(cy, fy), max(cy, fy))
            if kind == "pair":
                plan.door(True, fy, ua, ub)
            else:  # a suite: back rooms behind the front room
                back = _split(plan, ua, ub, lo=3.0, hi=5.0)
                for ba, bb in itertools.pairwise(back):
                    plan.wall(ba, fy, ba, far)
                    plan.door(True, fy, ba, bb)
        if front is not None and previous_front is not None and plan.rng.random() < 0.35:
            lo = max(front[0], previous_front[0])
            hi = min(front[1], previous_front[1])
            if hi - lo >= plan.cfg.door_max_m + 2 * DOOR_MARGIN_M + 0.1:
                plan.door(False, ua, lo, hi)
        previous_front = front


def _unit_kind(plan: _Plan, width: float, depth: float) -> str:
    """Pick what a band unit of ``width`` x ``depth`` metres is."""
    if depth < 9.0:
        return "single" if width < 6.0 or plan.rng.random() < 0.5 else "lab"
    if width < 6.0:
        return "pair"
    kinds = ["suite", "lab", "lounge", "pair"]
    p = [0.4, 0.3, 0.15, 0.15]
    return kinds[int(plan.rng.choice(len(kinds), p=p))]


def _split(plan: _Plan, x0: float, x1: float, lo: float, hi: float) -> list[float]:
    """Cut ``[x0, x1]`` into pieces of random width in ``[lo, hi]`` (the last one may be wider)."""
    edges = [x0]
    while x1 - edges[-1] > hi:
        edges.append(edges[-1] + plan.uniform(lo, hi))
        if x1 - edges[-1] < lo:
            edges.pop()
            break
    edges.append(x1)
    return edges


# --------------------------------------------------------------------------------------
# The middle band: blocks between the two corridors, vertical corridors between them


def _middle(plan: _Plan, y0: float, y1: float) -> None:
    cfg = plan.cfg
    c = cfg.corridor_m
    n = cfg.middle_blocks
    total = cfg.width_m - 2 * c - (n - 1) * c
    weights = plan.rng.uniform(0.8, 1.2, n)
    widths = [_snap(v) for v in total * weights / weights.sum()]
    widths[-1] = _snap(total - sum(widths[:-1]))
    kinds = ["hall"] * cfg.lecture_halls + ["open"] * cfg.open_plans
    kinds += ["rooms"] * (n - len(kinds))
    kinds = [kinds[int(i)] for i in plan.rng.permutation(n)]
    x = c
    for wd, kind in zip(widths, kinds, strict=True):
        {"hall": _hall, "open": _open_plan, "rooms": _room_cluster}[kind](plan, x, y0, x + wd, y1)
        x += wd + c


def _hall(plan: _Plan, x0: float, y0: float, x1: float, y1: float) -> None:
    """Draw a lecture hall with two doors on each corridor and a strip of small rooms at one end."""
    plan.rect(x0, y0, x1, y1)
    strip = plan.uniform(4.0, 5.0)
    left = plan.rng.random() < 0.5
    sx = x0 + strip if left else x1 - strip
    plan.wall(sx, y0, sx, y1)
    ha, hb = (sx, x1) if left else (x0, sx)
    third = (y1 - y0) / 3
    ya, yb = _snap(y0 + third), _snap(y1 - third)
    sa, sb = (x0, sx) if left else (sx, x1)
    plan.wall(sa, ya, sb, ya)
    plan.wall(sa, yb, sb, yb)
    plan.door(True, y0, sa, sb)  # bottom strip room to corridor C1
    plan.door(True, y1, sa, sb)  # top strip room to corridor C2
    plan.door(False, sx, ya, yb)  # middle strip room into the hall
    mid = (ha + hb) / 2
    for y in (y0, y1):  # the hall's own doors, wide ones
        plan.door(True, y, ha, mid, width=plan.cfg.door_max_m)
        plan.door(True, y, mid, hb, width=plan.cfg.door_max_m)


def _open_plan(plan: _Plan, x0: float, y0: float, x1: float, y1: float) -> None:
    """Draw an open-plan area: wide openings, pods of cubicles and a meeting room inside."""
    plan.rect(x0, y0, x1, y1)
    w = x1 - x0
    for y in (y0, y1):  # two wide openings on each corridor
        for a, b in ((x0, x0 + w / 2), (x0 + w / 2, x1)):
            wd = plan.uniform(2.5, 4.0)
            s = plan.uniform(a + 1.0, b - 1.0 - wd)
            plan.opening(True, y, s, s + wd)
    aisle = 2.0
    cube = 2.4
    # meeting room in one inner corner
    mw, mh = plan.uniform(4.5, 6.0), plan.uniform(4.0, 5.0)
    left = plan.rng.random() < 0.5
    mx0 = x0 + aisle if left else x1 - aisle - mw
    my0 = y0 + aisle if plan.rng.random() < 0.5 else y1 - aisle - mh
    plan.rect(mx0, my0, mx0 + mw, my0 + mh)
    plan.door(False, mx0 + mw if left else mx0, my0, my0 + mh)
    # pods: two rows of cubicles back to back, open towards the aisles
    px0 = mx0 + mw + aisle if left else x0 + aisle
    px1 = x1 - aisle if left else mx0 - aisle
    pod_w = cube * int(plan.rng.integers(2, 4))
    y = y0 + aisle
    while y + 2 * cube <= y1 - aisle + 1e-9:
        x = px0
        while x + pod_w <= px1 + 1e-9:
            spine = y + cube
            plan.wall(x, spine, x + pod_w, spine)
            k = 0.0
            while k <= pod_w + 1e-9:
                plan.wall(x + k, y + 0.6, x + k, y + 2 * cube - 0.6)
                k += cube
            x += pod_w + aisle
        y += 2 * cube + aisle


def _room_cluster(plan: _Plan, x0: float, y0: float, x1: float, y1: float) -> None:
    """Draw two rows of rooms back to back, each room with a door to its corridor."""
    plan.rect(x0, y0, x1, y1)
    ym = _snap((y0 + y1) / 2)
    plan.wall(x0, ym, x1, ym)
    for ra, rb, cy in ((y0, ym, y0), (ym, y1, y1)):
        edges = _split(plan, x0, x1, lo=3.5, hi=6.5)
        for a, b in itertools.pairwise(edges):
            plan.wall(a, ra, a, rb)
            plan.door(True, cy, a, b)
            if b - a >= 4.5 and plan.rng.random() < 0.4:  # a store room inside
                sw, sd = plan.uniform(1.8, 2.2), plan.uniform(2.0, 2.6)
                far = rb if cy == ra else ra
                sy = far - sd if cy == ra else far + sd
                plan.wall(b - sw, far, b - sw, sy)
                plan.wall(b - sw, sy, b, sy)
                plan.door(False, b - sw, min(far, sy), max(far, sy), width=plan.cfg.door_min_m)
