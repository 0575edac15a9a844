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

import numpy as np
from numpy.typing import NDArray

from darepro.grid import FREE, UNKNOWN


def frontier_mask(grid: NDArray[np.uint8], unobservable: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Return the frontier cells of a map.

    Parameters
    ----------
    grid : ndarray of shape (H, W), uint8
        The robot's map.
    unobservable : ndarray of shape (H, W), bool
        Unknown cells that no longer count (see the module docstring).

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
    return (grid == FREE) & _dilate8(open_unknown)


def update_frontiers(
    frontier: NDArray[np.bool_],
    grid: NDArray[np.uint8],
    unobservable: NDArray[np.bool_],
    box: tuple[int, int, int, int],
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
    h, w = grid.shape
    r0, r1, c0, c1 = box
    # Cells one beyond the box may change; their neighbours one further are read.
    a0, a1, b0, b1 = max(0, r0 - 1), min(h, r1 + 1), max(0, c0 - 1), min(w, c1 + 1)
    e0, e1, f0, f1 = max(0, a0 - 1), min(h, a1 + 1), max(0, b0 - 1), min(w, b1 + 1)
    sub = frontier_mask(grid[e0:e1, f0:f1], unobservable[e0:e1, f0:f1])
    new = sub[a0 - e0 : a1 - e0, b0 - f0 : b1 - f0]
    old = frontier[a0:a1, b0:b1]
    delta = int(new.sum()) - int(old.sum())
    frontier[a0:a1, b0:b1] = new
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
