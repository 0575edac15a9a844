"""Where an image map's interior reaches the image's edge, and what closing a gap removes.

A SLAM map is judged as a robot (and map_server, and Nav2) reads it: free pixels are where
the robot may go, unknown and occupied pixels are not, and the image's edge bounds the
world. So an interior that reaches the image's edge is kept whole by default: the floor of
a map cropped at a glass façade, the free space round a building, the yard beyond an open
door are all explored, up to the edge, which is a wall to the robot.

A *gap* (a *leak*) is an opening up to :data:`LEAK_PROBE_M` wide (door-sized) in the walls
round the part of the interior that holds the start locations, through which the interior
reaches the image's edge. ``--close-gaps W`` closes every such gap up to ``W`` metres and
leaves out what lies beyond. A door to a room is such a gap too, so before a closure is
suggested or applied, :func:`measure_closure` measures the interior it removes, and a
closure that removes more than :data:`MAX_CLOSE_SHARE` of it is never suggested and is
refused unless forced (``--force-close-gaps``), naming the area.

The words, one meaning each (``darepro map-info``, ``show-map``, ``import-map``, the docs):

* **interior**: the simulator's free cells (0.25 m) that no wall touches, inside the walls:
  what the robot can come to know (``interior_area_m2``);
* **free area**: the free space the walls enclose, measured on the walls themselves
  (geometric, for an image its free pixels), larger than the interior by about half a
  cell along every wall;
* a **gap**: as above; **the image's edge**: the border of the image, a wall to the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from darepro.errors import ConfigError
from darepro.world.mapserver import OccupancyRaster

LEAK_PROBE_M = 1.0
"""Gaps up to this width through which the interior reaches the image's edge are located
and named (a door-sized opening); ``--close-gaps`` closes them."""

MAX_CLOSE_SHARE = 0.10
"""The largest share of the interior a gap closure may remove without
``--force-close-gaps``, and the largest a note ever suggests: closing the door of one
small room removes less, closing the doors of a row of rooms much more."""

MAX_CLOSE_GAPS_PX = 1000
"""Widest gap ``--close-gaps`` closes, pixels (the closing pads the image by as many)."""

GAPS_NAMED = 8
"""Gaps named in a note; the rest are counted."""

_FOUR = ndimage.generate_binary_structure(2, 1)
_EIGHT = np.ones((3, 3), bool)


@dataclass(frozen=True)
class Gap:
    """A gap in a map's walls through which the interior reaches the image's edge."""

    x_m: float
    y_m: float
    width_m: float
    rows: tuple[int, int]
    cols: tuple[int, int]

    def describe(self) -> str:
        """One phrase: where the gap is and how wide."""
        return (
            f"x={self.x_m:.2f}, y={self.y_m:.2f} m ({self.width_m:.2f} m wide; image rows "
            f"{self.rows[0]}-{self.rows[1]}, columns {self.cols[0]}-{self.cols[1]})"
        )


@dataclass(frozen=True)
class Closure:
    """What closing the gaps up to ``width_m`` does to the interior.

    Parameters
    ----------
    width_m : float
        The ``--close-gaps`` value, metres.
    gaps : tuple of Gap
        The gaps it closes.
    removed_m2 : float
        Interior it leaves out (beyond the gaps), square metres.
    interior_m2 : float
        The interior before closing, square metres.

    """

    width_m: float
    gaps: tuple[Gap, ...]
    removed_m2: float
    interior_m2: float

    @property
    def share(self) -> float:
        """The share of the interior removed, 0..1."""
        return self.removed_m2 / self.interior_m2 if self.interior_m2 > 0 else 0.0

    @property
    def small(self) -> bool:
        """Whether it removes at most :data:`MAX_CLOSE_SHARE` of the interior."""
        return self.share <= MAX_CLOSE_SHARE

    def removal(self) -> str:
        """``215.5 m² of the 430.7 m² interior (50.0%)``."""
        return (
            f"{self.removed_m2:.1f} m² of the {self.interior_m2:.1f} m² interior ({self.share:.1%})"
        )


def flag_value(width_m: float) -> str:
    """Return the ``--close-gaps`` value that closes gaps up to ``width_m``, as typed.

    >>> flag_value(0.9000000000000001), flag_value(0.825)
    ('0.9', '0.825')
    """
    return f"{round(width_m, 6):g}"


def closing(solid: NDArray[np.bool_], g: int) -> NDArray[np.bool_]:
    """Solid pixels closed with a (g + 1)-pixel square: gaps up to g pixels wide filled.

    For an even square the erosion's window is the dilation's mirrored (``origin=-1``), so
    that a straight wall stays where it is and a gap of exactly ``g`` pixels is filled.

    >>> wall = np.zeros((5, 12), bool); wall[2] = True; wall[2, 3:6] = False  # a 3-pixel gap
    >>> bool(closing(wall, 3)[2].all()), bool(closing(wall, 2)[2].all())
    (True, False)
    >>> box = np.ones((9, 9), bool); box[2:7, 2:7] = False
    >>> bool((closing(box, 3) == box).all())  # straight walls: nothing added
    True
    """
    pad = g + 1
    s = np.pad(solid.astype(np.uint8), pad)
    size = g + 1
    grown = ndimage.maximum_filter(s, size=size)
    closed = ndimage.minimum_filter(grown, size=size, origin=-1 if size % 2 == 0 else 0)
    return np.asarray(closed[pad:-pad, pad:-pad].astype(bool) | solid)


def leak_gaps(
    raster: OccupancyRaster,
    region: NDArray[np.bool_],
    core: NDArray[np.bool_],
    width: float,
    points: list[tuple[int, int]],
    min_width_m: float = 0.0,
) -> tuple[list[Gap], NDArray[np.bool_] | None]:
    """Find the gaps up to ``width`` through which the interior reaches the image's edge.

    The non-interior pixels are closed with ``width``; the interior's part that holds the
    start points (else its largest part) is the inside, the parts that reach the edge and
    hold free cells (core pixels) the outside. Returns the gaps between them at least
    ``min_width_m`` wide (narrower ones, holes of SLAM noise the simulator's cells close,
    are sealed but not named) and the interior with every gap sealed on the inside, or
    ``([], None)`` when the inside itself reaches the edge (a floor that runs out of the
    image is no gap).
    """
    res = raster.resolution_m
    g = max(1, math.ceil(width / res - 1e-9))
    if g > MAX_CLOSE_GAPS_PX:
        raise ConfigError(
            f"--close-gaps: {width:g} m is {g} pixels at {res:g} m per pixel; expected at most "
            f"{MAX_CLOSE_GAPS_PX} pixels"
        )
    closed = closing(~region, g)
    added = closed & region
    parts, n = ndimage.label(region & ~closed, structure=_FOUR)
    if n == 0:
        return [], None
    edge = np.unique(np.concatenate([parts[0], parts[-1], parts[:, 0], parts[:, -1]]))
    edge = edge[edge > 0]
    with_core = np.bincount(parts[core], minlength=n + 1) > 0
    inner_ids = np.unique([int(parts[r, c]) for r, c in points])
    inner_ids = inner_ids[inner_ids > 0]
    if inner_ids.size == 0:
        sizes = np.bincount(parts.ravel(), minlength=n + 1)
        sizes[0] = 0
        inner_ids = np.array([int(np.argmax(sizes))])
    if np.isin(inner_ids, edge).any():
        return [], None
    out_ids = edge[with_core[edge]]
    if out_ids.size == 0:
        return [], None
    inner = np.isin(parts, inner_ids)
    outside = np.isin(parts, out_ids)
    grow = ndimage.binary_dilation
    alabels, _ = ndimage.label(added, structure=_EIGHT)
    near_in = np.unique(alabels[grow(inner, _FOUR) & added])
    near_out = np.unique(alabels[grow(outside, _FOUR) & added])
    leaking = np.intersect1d(near_in, near_out)
    leaking = leaking[leaking > 0]
    seal = np.isin(alabels, leaking) & grow(inner, _FOUR)
    gaps = []
    for k in leaking.tolist():
        rr, cc = np.nonzero(seal & (alabels == k))
        if rr.size == 0:
            continue
        extent = max(int(rr.max() - rr.min()), int(cc.max() - cc.min())) + 1
        if extent * res < min_width_m - 1e-9:
            continue
        x, y = raster.pixel_center_m(int(round(rr.mean())), int(round(cc.mean())))
        gaps.append(
            Gap(
                x_m=x,
                y_m=y,
                width_m=extent * res,
                rows=(int(rr.min()), int(rr.max())),
                cols=(int(cc.min()), int(cc.max())),
            )
        )
    if not gaps:
        return [], None
    sealed, _ = ndimage.label(region & ~seal, structure=_FOUR)
    keep = np.unique(sealed[inner])
    return gaps, np.isin(sealed, keep[keep > 0])


def measure_closure(
    raster: OccupancyRaster, width_m: float, gaps: list[Gap], core: NDArray[np.bool_],
    closed_core: NDArray[np.bool_],
) -> Closure:  # fmt: skip
    """Return the :class:`Closure` of ``gaps``: the interior (core pixels) it removes."""
    px = raster.resolution_m**2
    before = float(core.sum()) * px
    return Closure(width_m, tuple(gaps), before - float(closed_core.sum()) * px, before)


def _places(gaps: tuple[Gap, ...] | list[Gap]) -> str:
    named = "; ".join(g.describe() for g in gaps[:GAPS_NAMED])
    more = len(gaps) - GAPS_NAMED
    return named + (f"; and {more} more" if more > 0 else "")


def _count(n: int) -> str:
    return "1 gap" if n == 1 else f"{n} gaps"


def refuse_closure(path: str, closure: Closure) -> ConfigError:
    """Return the error of a ``--close-gaps`` removing more than :data:`MAX_CLOSE_SHARE`."""
    return ConfigError(
        f"{path}: --close-gaps {flag_value(closure.width_m)} would remove "
        f"{closure.removal()} behind {_count(len(closure.gaps))} ({_places(closure.gaps)}), "
        f"more than {MAX_CLOSE_SHARE:.0%}: such gaps are doors (to rooms, or to free space "
        "the robot may explore), not holes in a wall; leave --close-gaps out to keep the "
        "map whole, or add --force-close-gaps to close them all the same"
    )


MEANING = (
    "for the episode, the image's edge is a wall: the robot explores all free space up to "
    "it (beyond any gap too), and d_T and the explored share count that space"
)
"""What every edge note means for an episode, said once after it."""


def leak_notes(
    path: str,
    leaks: list[Gap],
    edge_m: float,
    suggested: Closure | None,
    applied: Closure | None,
    requested_m: float = 0.0,
) -> list[str]:
    """Return what a user should know about where the interior is bounded, one line each.

    ``leaks`` are the gaps left open and ``suggested`` what closing them would remove;
    ``applied`` the closure ``--close-gaps`` made; ``edge_m`` the length of the image's edge
    the interior reaches; ``requested_m`` the ``--close-gaps`` width asked for (0: none).
    """
    out = []
    if requested_m > 0 and applied is None:
        why = (
            "none of the interior's openings to the image's edge is that narrow"
            if leaks or edge_m > 0
            else "the interior does not reach the image's edge"
        )
        out.append(f"{path}: --close-gaps {flag_value(requested_m)} closed no gap: {why}")
    if applied is not None:
        forced = "" if applied.small else " (--force-close-gaps)"
        them = "it" if len(applied.gaps) == 1 else "them"
        out.append(
            f"{path}: --close-gaps {flag_value(applied.width_m)} closed "
            f"{_count(len(applied.gaps))} ({_places(applied.gaps)}), leaving out "
            f"{applied.removal()} beyond {them}{forced}"
        )
    if leaks:
        text = (
            f"{path}: the interior reaches the image's edge through {_count(len(leaks))} in "
            f"its walls: {_places(leaks)}"
        )
        if suggested is None:
            pass
        elif suggested.small:
            text += (
                f"; beyond {'it' if len(leaks) == 1 else 'them'} lie "
                f"{suggested.removal()}: --close-gaps {flag_value(suggested.width_m)} closes "
                f"{'it' if len(leaks) == 1 else 'them'} and leaves that out"
            )
        else:
            text += (
                f"; closing {'it' if len(leaks) == 1 else 'them'} would remove "
                f"{suggested.removal()}, more than {MAX_CLOSE_SHARE:.0%}: doors, not holes, "
                "so the map is kept whole and no --close-gaps is suggested"
            )
        out.append(text)
    elif edge_m > 0:
        out.append(
            f"{path}: the interior reaches the image's edge along {edge_m:.2f} m (a floor that "
            "runs out of the image, or free space outside the walls)"
        )
    if leaks or edge_m > 0:
        out.append(f"{path}: {MEANING}")
    return out
