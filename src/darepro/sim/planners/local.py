"""What the local planners (distance advantage, information gain) share.

Both score the frontier cells of the local window, using the oracle predictions of
:mod:`darepro.sim.predictions`, and fall back to the nearest frontier outside the window
when the window holds no reachable frontier (paper, Section IV).

The robot's paths to the window's frontiers are searched inside the window grown by
``config.path.local_margin_m`` (the *search region*), so the cost of a plan does not grow
with the map. A path that would have to leave the region is not found; a frontier reached
only that way is not a candidate. The first frontier the search settles is the global
nearest one whenever its distance is smaller than the distance from the robot to the
region's border (any path leaving the region is longer); otherwise a global nearest-frontier
search decides (:func:`nearest_outside`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.grid import FREE, SQRT2
from darepro.sim.paths import SearchTree
from darepro.sim.planners.base import Decision, PlanningContext
from darepro.sim.predictions import Window


@dataclass(frozen=True, eq=False)
class LocalView:
    """The robot's surroundings at one planning step.

    Parameters
    ----------
    window : Window
        The local window.
    predicted_grid : ndarray of shape window.shape, uint8
        The robot's map over the window, completed by the predictor.
    predicted : ndarray of shape window.shape, bool
        Cells that were predicted (unknown to the robot).
    search : SearchTree
        Robot search over known free cells inside the search region; every frontier of
        the window reachable inside the region is settled.
    nearest : int or None
        Flat index of the first frontier the search settled, None if none.
    nearest_is_global : bool
        Whether ``nearest`` is certainly the global nearest frontier (and its path the
        global shortest path); see the module docstring.
    candidates : ndarray of shape (K,), int64
        Flat indices of the reachable frontier cells inside the window, in settle order
        (increasing distance from the robot, ties as in :mod:`darepro.sim.paths`).
    candidate_d : ndarray of shape (K,), float64
        Their path lengths from the robot, cells.

    """

    window: Window
    predicted_grid: NDArray[np.uint8]
    predicted: NDArray[np.bool_]
    search: SearchTree
    nearest: int | None
    nearest_is_global: bool
    candidates: NDArray[np.int64]
    candidate_d: NDArray[np.float64]

    def to_window(self, flat: NDArray[np.int64], width: int) -> NDArray[np.int64]:
        """Convert global flat indices to window cells ``(row, col)``, shape (K, 2)."""
        f = np.asarray(flat, dtype=np.int64)
        return np.stack([f // width - self.window.r0, f % width - self.window.c0], axis=-1)


def local_view(ctx: PlanningContext) -> LocalView:
    """Predict the window around the robot and search the robot's paths to its frontiers."""
    m = ctx.robot_map
    h, w = m.shape
    win = ctx.local_window()
    reg = ctx.local_window(ctx.services.search_margin)
    pgrid, predicted = ctx.services.predictor.predict(m.grid, win)
    window_frontier = ctx.frontier[win.slices()]
    n_window = int(np.count_nonzero(window_frontier))  # (the window's, not the grid's)
    if n_window:
        # The window's frontier cells on an all-False grid kept for the episode (not a
        # fresh grid a plan), cleared again after use.
        in_window = ctx.services.cache.get("window_frontier_mask")
        if in_window is None or in_window.shape != m.shape:
            in_window = ctx.services.cache["window_frontier_mask"] = np.zeros(m.shape, np.bool_)
        in_window[win.slices()] = window_frontier
        try:
            res = ctx.search_from_robot(stop_mask=in_window, stop_after=n_window, region=reg.bounds)
        finally:
            in_window[win.slices()] = False
    else:
        res = ctx.search_from_robot(stop_after=1, region=reg.bounds)
    found = res.targets_found
    nearest = int(found[0]) if len(found) else None
    # Chebyshev distance from the robot to the nearest cell outside the region (a path
    # leaving the region is at least that long); grid edges have no outside.
    r, c = ctx.robot
    sides = [r - reg.r0 + 1 if reg.r0 > 0 else math.inf, reg.r1 - r if reg.r1 < h else math.inf]
    sides += [c - reg.c0 + 1 if reg.c0 > 0 else math.inf, reg.c1 - c if reg.c1 < w else math.inf]
    border = min(sides)
    cand, cand_d, nearest_d = _window_candidates(
        found, res.n_orth, res.n_diag, w, win.r0, win.r1, win.c0, win.c1
    )
    return LocalView(
        window=win,
        predicted_grid=pgrid,
        predicted=predicted,
        search=res,
        nearest=nearest,
        nearest_is_global=nearest is not None and nearest_d < border,
        candidates=cand,
        candidate_d=cand_d,
    )


@numba.njit(cache=True)
def _window_candidates(
    found: NDArray[np.int64],
    n_orth: NDArray[np.int32],
    n_diag: NDArray[np.int32],
    w: int,
    r0: int,
    r1: int,
    c0: int,
    c1: int,
) -> tuple[NDArray[np.int64], NDArray[np.float64], float]:  # pragma: no cover - compiled
    """Return the found cells inside the window, in order, with their path lengths (cells).

    Also the first found cell's length (inf if none). A length is ``n_orth + sqrt(2) *
    n_diag`` in float64, as :meth:`SearchResult.length` computes it.
    """
    sqrt2 = SQRT2
    cand = np.empty(found.shape[0], dtype=np.int64)
    cand_d = np.empty(found.shape[0], dtype=np.float64)
    k = 0
    for i in range(found.shape[0]):
        v = found[i]
        r = v // w
        c = v - r * w
        if r0 <= r < r1 and c0 <= c < c1:
            cand[k] = v
            cand_d[k] = float(n_orth[v]) + sqrt2 * float(n_diag[v])
            k += 1
    first = math.inf
    if found.shape[0] > 0:
        first = float(n_orth[found[0]]) + sqrt2 * float(n_diag[found[0]])
    return cand[:k].copy(), cand_d[:k].copy(), first


def passable_window(view: LocalView) -> NDArray[np.bool_]:
    """Cells of the window that are known or predicted free."""
    return np.asarray(view.predicted_grid == FREE)


def prediction_patch(view: LocalView) -> NDArray[np.uint8]:
    """Predicted cells over the window (``FREE``/``OCCUPIED``), ``UNKNOWN`` elsewhere."""
    out = np.empty(view.predicted_grid.shape, dtype=np.uint8)
    _masked_kernel(view.predicted_grid, view.predicted, out)
    return out


@numba.njit(cache=True)
def _masked_kernel(
    values: NDArray[np.uint8], mask: NDArray[np.bool_], out: NDArray[np.uint8]
) -> None:  # pragma: no cover - compiled
    """``out = np.where(mask, values, 0)`` (uint8; the mask read as 0 or 1)."""
    m8 = mask.view(np.uint8)
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = values[i, j] * m8[i, j]


def nearest_outside(
    ctx: PlanningContext, view: LocalView, info: dict[str, float] | None = None
) -> Decision | None:
    """Return the fallback decision: the nearest reachable frontier anywhere.

    Uses the local search when its first frontier is certainly the global nearest,
    otherwise a global nearest-frontier search. ``fallback`` is set; None when no frontier
    is reachable at all.
    """
    if view.nearest is not None and view.nearest_is_global:
        res, goal = view.search, view.nearest
    else:
        res = ctx.search_from_robot(stop_after=1)
        if len(res.targets_found) == 0:
            return None
        goal = int(res.targets_found[0])
    d = float(res.length(goal)) * ctx.frame.cell_size
    return ctx.decision_to(
        res,
        goal,
        score=-d,
        fallback=True,
        info={"d_m": d, **(info or {})},
        window=view.window.bounds,
        prediction=prediction_patch(view),
    )
