"""Frontiers: known free cells next to space that can still be observed.

A frontier is a free cell 8-adjacent to an unknown cell (paper, Section III, after
Yamauchi). Some unknown cells can never be observed: a cell that touches a wall only at a
corner or along an edge may receive no lidar hit from any viewpoint, so it stays unknown
forever and would keep an episode alive. darepro therefore marks an unknown cell
**unobservable** once the robot has scanned from one of its 8 neighbours and it is still
unknown: from that close no free cell escapes certification, so what remains unknown
touches a wall. Unobservable cells do not make frontiers. Because the robot's goal is
always a frontier, reaching it resolves all of the goal's unknown neighbours, so every plan
makes progress and every episode ends.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.grid import FREE, UNKNOWN

FRONTIER_RULES = ("adjacent8", "adjacent4_decimated")
"""``adjacent8``: the paper protocol. ``adjacent4_decimated``: the authors' public code,
free cells 4-adjacent to observable unknown space, then thinned (:func:`decimate`)."""


def frontier_mask(
    grid: NDArray[np.uint8], unobservable: NDArray[np.bool_], rule: str = "adjacent8"
) -> NDArray[np.bool_]:
    """Return the frontier cells of a map.

    Parameters
    ----------
    grid : ndarray of shape (H, W), uint8
        The robot's map.
    unobservable : ndarray of shape (H, W), bool
        Unknown cells that no longer count (see the module docstring).
    rule : str
        One of :data:`FRONTIER_RULES`.

    Returns
    -------
    ndarray of shape (H, W), bool
        ``adjacent8``: free cells with an observable unknown cell among their 8 neighbours;
        ``adjacent4_decimated``: free cells with one among their 4 neighbours, decimated
        (:func:`decimate`).

    Examples
    --------
    >>> g = np.array([[1, 1, 0], [1, 1, 0], [2, 2, 2]], np.uint8)
    >>> frontier_mask(g, np.zeros_like(g, bool)).astype(int).tolist()
    [[0, 1, 0], [0, 1, 0], [0, 0, 0]]

    """
    open_unknown = (grid == UNKNOWN) & ~unobservable
    if rule == "adjacent8":
        return (grid == FREE) & _dilate8(open_unknown)
    if rule != "adjacent4_decimated":
        raise ValueError(f"unknown frontier rule {rule!r}; expected one of {FRONTIER_RULES}")
    return decimate(raw_frontier_mask(grid, unobservable))


def raw_frontier_mask(
    grid: NDArray[np.uint8], unobservable: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """Return free cells with an observable unknown 4-neighbour (before the thinning)."""
    return (grid == FREE) & _dilate4((grid == UNKNOWN) & ~unobservable)


def decimate(frontier: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Thin frontier cells on a checkerboard, the public code's way.

    A frontier cell on a *black* square (``row + col`` even) is kept; one on a white square
    is kept only if none of the 4-neighbours the public code compares it with is a
    frontier. It compares every neighbour except, on a grid whose side is odd, the last
    white cell of a line with its neighbour before it, and the one before the last with the
    last (its slices stop one short there); so an isolated cell is never lost, and a band
    of frontier cells loses about half of them.

    >>> decimate(np.ones((1, 4), bool)).astype(int).tolist()
    [[1, 0, 1, 0]]
    >>> decimate(np.array([[0, 0, 0, 0, 0], [0, 0, 0, 1, 1]], bool)).astype(int).tolist()
    [[0, 0, 0, 0, 0], [0, 0, 0, 1, 1]]
    """
    out = frontier.copy()
    h, w = frontier.shape
    _decimate_box(np.ascontiguousarray(frontier), out, 0, h, 0, w)
    return out


@numba.njit(cache=True)
def _white_kept(
    raw: NDArray[np.bool_], r: int, c: int, ir: int, ic: int
) -> bool:  # pragma: no cover
    """Whether white frontier cell ``(r, c)`` survives decimation (:func:`decimate`).

    Cell ``(ir, ic)`` counts as no frontier (``-1, -1``: none).
    """
    h, w = raw.shape
    if c % 2 == 0:  # even column, odd row: compare along the row, then the column
        checks = (
            (r, c + 1, c + 1 <= w - 1),
            (r, c - 1, 2 <= c <= w - 2),
            (r - 1, c, r >= 1),
            (r + 1, c, r + 1 <= h - 2),
        )
    else:  # odd column, even row
        checks = (
            (r, c - 1, c >= 1),
            (r, c + 1, c + 1 <= w - 2),
            (r + 1, c, r + 1 <= h - 1),
            (r - 1, c, 2 <= r <= h - 2),
        )
    for rr, cc, compared in checks:
        if compared and raw[rr, cc] and not (rr == ir and cc == ic):
            return False
    return True


@numba.njit(cache=True)
def _decimate_box(
    raw: NDArray[np.bool_],
    out: NDArray[np.bool_],
    r0: int,
    r1: int,
    c0: int,
    c1: int,
    ir: int = -1,
    ic: int = -1,
) -> int:  # pragma: no cover - compiled
    """Write the decimation of ``raw`` over the box into ``out``; return the change.

    Cell ``(ir, ic)`` counts as no frontier.
    """
    delta = 0
    for r in range(r0, r1):
        for c in range(c0, c1):
            now = raw[r, c] and not (r == ir and c == ic)
            if now and (r + c) % 2 == 1:
                now = _white_kept(raw, r, c, ir, ic)
            if now != out[r, c]:
                delta += 1 if now else -1
                out[r, c] = now
    return delta


def update_frontiers(
    frontier: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    box: tuple[int, int, int, int],
    rule: str = "adjacent8",
    raw: NDArray[np.bool_] | None = None,
) -> int:
    """Recompute, in place, the frontier cells a change inside ``box`` may affect.

    Parameters
    ----------
    frontier : ndarray of shape (H, W), bool
        Modified in place.
    grid, unobservable : ndarray of shape (H, W)
    box : tuple of int
        ``(r0, r1, c0, c1)``, half-open bounds of the cells that changed.
    rule : str
    raw : ndarray of shape (H, W), bool, optional
        For ``adjacent4_decimated``: the frontier before thinning
        (:func:`raw_frontier_mask`), kept up to date in place.

    Returns
    -------
    int
        Change in the number of frontier cells.

    """
    r0, r1, c0, c1 = box
    if rule == "adjacent8":
        return int(update_adjacent8(frontier, grid, unobservable, r0, r1, c0, c1))
    if raw is None:
        raise ValueError("the adjacent4_decimated rule needs its raw frontier layer")
    return int(_update_adjacent4_decimated(frontier, raw, grid, unobservable, r0, r1, c0, c1))


def without_cell(
    frontier: NDArray[np.bool_], raw: NDArray[np.bool_] | None, cell: tuple[int, int]
) -> NDArray[np.bool_]:
    """Return a copy of the frontier layer as if ``cell`` were no frontier.

    For ``adjacent4_decimated`` (``raw`` given) the cell is removed *before* decimation, as
    the public code removes the robot's own cell: a white neighbour that only the cell
    thinned away comes back.
    """
    out = frontier.copy()
    r, c = cell
    out[r, c] = False
    if raw is not None and raw[r, c]:
        h, w = raw.shape
        _decimate_box(raw, out, max(0, r - 1), min(h, r + 2), max(0, c - 1), min(w, c + 2), r, c)
    return out


@numba.njit(cache=True)
def _update_adjacent4_decimated(
    frontier: NDArray[np.bool_],
    raw: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    r0: int,
    r1: int,
    c0: int,
    c1: int,
) -> int:  # pragma: no cover - compiled
    """Update the raw layer over the box grown by one, its decimation over two more."""
    h, w = grid.shape
    for r in range(max(0, r0 - 1), min(h, r1 + 1)):
        for c in range(max(0, c0 - 1), min(w, c1 + 1)):
            now = False
            if grid[r, c] == FREE:
                for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                    rr, cc = r + dr, c + dc
                    inside = 0 <= rr < h and 0 <= cc < w
                    if inside and grid[rr, cc] == UNKNOWN and not unobservable[rr, cc]:
                        now = True
                        break
            raw[r, c] = now
    return _decimate_box(
        raw, frontier, max(0, r0 - 2), min(h, r1 + 2), max(0, c0 - 2), min(w, c1 + 2)
    )


@numba.njit(cache=True)
def update_adjacent8(
    frontier: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    r0: int,
    r1: int,
    c0: int,
    c1: int,
) -> int:  # pragma: no cover - compiled
    """Recompute the ``adjacent8`` frontier over the box grown by one; return the change.

    The compiled kernel of :func:`update_frontiers`, public for the robot map's one-pass
    scan update (:mod:`darepro.sim.robot_map`).

    The 8-neighbourhood test is separable: a cell's 3 x 3 block holds an observable unknown
    cell when one of the three rows' 1 x 3 runs does (the cell itself, being free, is never
    unknown, so including it changes nothing).
    """
    h, w = grid.shape
    a0, a1, b0, b1 = max(0, r0 - 1), min(h, r1 + 1), max(0, c0 - 1), min(w, c1 + 1)
    e0, e1 = max(0, a0 - 1), min(h, a1 + 1)
    run = np.zeros((e1 - e0, b1 - b0), dtype=np.bool_)  # some open unknown cell in the 1 x 3 run
    for r in range(e0, e1):
        for c in range(max(0, b0 - 1), min(w, b1 + 1)):
            if grid[r, c] == UNKNOWN and not unobservable[r, c]:
                for cc in range(max(b0, c - 1), min(b1, c + 2)):
                    run[r - e0, cc - b0] = True
    delta = 0
    for r in range(a0, a1):
        i = r - e0
        for c in range(b0, b1):
            j = c - b0
            now = False
            if grid[r, c] == FREE:
                now = run[i, j] or (i > 0 and run[i - 1, j]) or (i + 1 < e1 - e0 and run[i + 1, j])
            if now != frontier[r, c]:
                delta += 1 if now else -1
                frontier[r, c] = now
    return delta


def _dilate8(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Return cells with a True cell among their 8 neighbours (not counting themselves)."""
    h, w = mask.shape
    p = np.zeros((h + 2, w + 2), dtype=np.bool_)
    p[1:-1, 1:-1] = mask
    out = np.zeros((h, w), dtype=np.bool_)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == 0 and dc == 0:
                continue
            out |= p[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w]
    return out


def _dilate4(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Return cells with a True cell among their 4 neighbours (not counting themselves)."""
    h, w = mask.shape
    p = np.zeros((h + 2, w + 2), dtype=np.bool_)
    p[1:-1, 1:-1] = mask
    return p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
