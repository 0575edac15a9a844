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
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    rule: str = "adjacent8",
    parity: int = 0,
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
    parity : int
        ``(row + col) % 2`` of ``grid[0, 0]`` in the full grid (for the decimation of a
        sub-grid).

    Returns
    -------
    ndarray of shape (H, W), bool
        Free cells with an observable unknown cell among their 8 neighbours.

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
    return decimate((grid == FREE) & _dilate4(open_unknown), parity)


def decimate(frontier: NDArray[np.bool_], parity: int = 0) -> NDArray[np.bool_]:
    """Thin frontier cells on a checkerboard.

    A frontier cell on a *black* square (``(row + col + parity)`` even) is always kept; one
    on a white square is kept only if none of its 4-neighbours is a frontier. A band of
    frontier cells loses about half of them, an isolated cell is never lost.

    >>> decimate(np.ones((1, 4), bool)).astype(int).tolist()
    [[1, 0, 1, 0]]
    """
    h, w = frontier.shape
    rr, cc = np.indices((h, w))
    black = (rr + cc + parity) % 2 == 0
    return frontier & (black | ~_dilate4(frontier & black))


def update_frontiers(
    frontier: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    box: tuple[int, int, int, int],
    rule: str = "adjacent8",
) -> int:
    """Recompute, in place, the frontier cells a change inside ``box`` may affect.

    Parameters
    ----------
    frontier : ndarray of shape (H, W), bool
        Modified in place.
    grid, unobservable : ndarray of shape (H, W)
    box : tuple of int
        ``(r0, r1, c0, c1)``, half-open bounds of the cells that changed.

    Returns
    -------
    int
        Change in the number of frontier cells.

    """
    if rule == "adjacent8":
        r0, r1, c0, c1 = box
        # Compiled: the NumPy version below (a full frontier_mask of the grown box) took
        # about 35 us for a scan's box, most of it NumPy's per-call overhead.
        return int(_update_adjacent8(frontier, grid, unobservable, r0, r1, c0, c1))
    return update_frontiers_plain(frontier, grid, unobservable, box, rule)


def update_frontiers_plain(
    frontier: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    box: tuple[int, int, int, int],
    rule: str = "adjacent8",
) -> int:
    """Do :func:`update_frontiers` in NumPy, through :func:`frontier_mask`.

    The reference of a test for ``adjacent8``, and the implementation of the other rule.
    """
    h, w = grid.shape
    r0, r1, c0, c1 = box
    # Cells one beyond the box may change; their neighbours one further are read.
    # Decimation reaches one cell further each way.
    m = 1 if rule == "adjacent8" else 2
    a0, a1, b0, b1 = max(0, r0 - m), min(h, r1 + m), max(0, c0 - m), min(w, c1 + m)
    e0, e1, f0, f1 = max(0, a0 - m), min(h, a1 + m), max(0, b0 - m), min(w, b1 + m)
    if rule == "adjacent8":
        sub = frontier_mask(grid[e0:e1, f0:f1], unobservable[e0:e1, f0:f1])
    else:
        sub = frontier_mask(grid[e0:e1, f0:f1], unobservable[e0:e1, f0:f1], rule, (e0 + f0) % 2)
    new = sub[a0 - e0 : a1 - e0, b0 - f0 : b1 - f0]
    old = frontier[a0:a1, b0:b1]
    delta = int(np.count_nonzero(new)) - int(np.count_nonzero(old))
    frontier[a0:a1, b0:b1] = new
    return delta


@numba.njit(cache=True)
def _update_adjacent8(
    frontier: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    r0: int,
    r1: int,
    c0: int,
    c1: int,
) -> int:  # pragma: no cover - compiled
    """Recompute the ``adjacent8`` frontier over the box grown by one; return the change.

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
