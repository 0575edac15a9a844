"""Distance advantage (paper, eq. 5 and Section IV)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from darepro.sim.distances import WindowGraph, distance_field
from darepro.sim.planners import register_planner
from darepro.sim.planners.base import Decision, PlanningContext
from darepro.sim.planners.local import (
    LocalView,
    local_view,
    nearest_outside,
    passable_window,
    prediction_patch,
)

_BOUND_SLACK = 1e-9
"""Relative widening of the farness upper bounds, so float rounding never prunes the best."""


@register_planner("da")
def distance_advantage(ctx: PlanningContext) -> Decision | None:
    """Distance advantage: ``t* = argmax_t ( mean_{s' in R} d(t, s') - d(s, t) )`` (eq. 5).

    Utility
        ``far(t) - d(s, t)`` in metres. ``d(s, t)``: length of the path the robot will drive,
        through its known free cells. ``far(t)``: the mean, over the set ``R`` of reachable
        cells, of the shortest 8-connected path length from ``t`` through known and
        predicted free cells (steps 1 and sqrt(2) cells), ``t`` itself included.
        ``R``: the known or predicted free cells of the local window connected to the
        robot inside it.
    Candidates
        Frontier cells inside the local window that are in ``R`` and reachable by the
        robot. When there is none, the nearest frontier outside the window is chosen
        (``fallback``); when no frontier is reachable at all, None.
    Exactness
        ``far(t)`` is computed exactly (Dijkstra on a bucket queue, one search per
        evaluated frontier), but only for the frontiers that can still win: a search from
        ``t_i`` bounds every other candidate, ``far(t_j) <= far(t_i) + d(t_i, t_j)``
        (triangle inequality), and candidates whose bound cannot beat the best exact score
        are never searched. The argmax is the same as evaluating every candidate.
    Tie-breaking
        Equal scores go to the frontier the robot search settled first (nearer first).
    Predictions
        From ``config.prediction`` (window size, ``c_p``) and the prediction environment.
    """
    view = local_view(ctx)
    s = ctx.frame.cell_size
    width = ctx.frame.shape[1]
    win = view.window
    graph = WindowGraph(passable_window(view))
    robot_w = (ctx.robot[0] - win.r0, ctx.robot[1] - win.c0)
    reach, reach_total, n_reach = graph.distances(robot_w)
    cw = view.to_window(view.candidates, width)
    in_r = np.isfinite(reach[cw[:, 0], cw[:, 1]]) if len(cw) else np.zeros(0, bool)
    if not in_r.any():
        return nearest_outside(ctx, view, info={"reachable_cells": float(n_reach)})
    cands, cw, d_s = view.candidates[in_r], cw[in_r], view.candidate_d[in_r]
    # far(t) <= far(robot) + d(robot, t): bounds for free from the field that found R.
    upper = reach_total / n_reach + reach[cw[:, 0], cw[:, 1]]
    best, evaluated, farness = _argmax_distance_advantage(graph, cw, d_s, upper)
    goal = int(cands[best])
    scored = np.flatnonzero(evaluated)
    return ctx.decision_to(
        view.search,
        goal,
        score=(farness[best] - d_s[best]) * s,
        candidates=np.stack([cands[scored] // width, cands[scored] % width], axis=1),
        candidate_scores=(farness[scored] - d_s[scored]) * s,
        info={
            "far_m": farness[best] * s,
            "d_m": d_s[best] * s,
            "reachable_cells": float(n_reach),
            "candidates": float(len(cands)),
            "evaluated": float(len(scored)),
        },
        window=win.bounds,
        prediction=prediction_patch(view),
    )


def _argmax_distance_advantage(
    graph: WindowGraph,
    cells: NDArray[np.int64],
    d_robot: NDArray[np.float64],
    upper: NDArray[np.float64],
    first: int | None = None,
) -> tuple[int, NDArray[np.bool_], NDArray[np.float64]]:
    """Branch and bound over candidate frontiers (window cells) for the best advantage.

    Parameters
    ----------
    graph : WindowGraph
        Known or predicted free cells of the window.
    cells : ndarray of shape (K, 2), int64
        Candidate frontier cells (window coordinates), in settle order.
    d_robot : ndarray of shape (K,), float64
        ``d(s, t)`` for each candidate, cells.
    upper : ndarray of shape (K,), float64
        Valid upper bounds of ``far(t)``, cells (``inf`` if none is known).
    first : int, optional
        Candidate to evaluate first (a good guess, such as the previous goal, prunes more);
        it does not change the result.

    Returns
    -------
    best : int
        Index of the winning candidate: the largest ``far(t) - d(s, t)``, the first
        (nearest) one on ties.
    evaluated : ndarray of shape (K,), bool
        Candidates whose farness was computed exactly.
    farness : ndarray of shape (K,), float64
        ``far(t)`` in cells where evaluated, NaN elsewhere.

    """
    k = len(cells)
    upper = upper + _BOUND_SLACK * (1.0 + np.abs(upper))
    farness = np.full(k, np.nan)
    evaluated = np.zeros(k, dtype=np.bool_)
    best = -1
    best_score = -math.inf
    while True:
        if first is not None:
            i, first = first, None
        else:
            bound = np.where(evaluated, -math.inf, upper - d_robot)
            i = int(np.argmax(bound))  # first maximum: the nearer candidate on ties
            if bound[i] == -math.inf:
                break
            if best >= 0 and (bound[i] < best_score or (bound[i] == best_score and i > best)):
                break
        dist, total, count = graph.distances((int(cells[i, 0]), int(cells[i, 1])))
        far = total / count
        farness[i] = far
        evaluated[i] = True
        score = far - d_robot[i]
        if score > best_score or (score == best_score and i < best):
            best, best_score = i, score
        to_others = dist[cells[:, 0], cells[:, 1]]
        upper = np.minimum(upper, far + to_others + _BOUND_SLACK * (1.0 + far))
    return best, evaluated, farness


def distance_advantage_exhaustive(
    view: LocalView, robot: tuple[int, int], width: int
) -> NDArray[np.float64]:
    """Return the advantage (cells) of every candidate of ``view``, each searched (for tests)."""
    passable = passable_window(view)
    cw = view.to_window(view.candidates, width)
    out = np.full(len(cw), np.nan)
    for i, (r, c) in enumerate(cw):
        _, total, count = distance_field(passable, (int(r), int(c)))
        out[i] = total / count - view.candidate_d[i]
    return out
