"""Distance advantage (paper, eq. 5 and Section IV)."""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.sim.distances import RestrictedGraph, WindowGraph, dial, pairwise_sum
from darepro.sim.planners import register_planner, register_variant
from darepro.sim.planners.base import QUEUE_OVERFLOW, Decision, PlanningContext
from darepro.sim.planners.local import (
    LocalView,
    local_view,
    nearest_outside,
    passable_window,
    prediction_patch,
)
from darepro.sim.planners.nearest_candidates import choose, nearest_candidates
from darepro.sim.predictions import Window

BOUND_SLACK = 1e-9
"""Relative widening of the farness upper bounds, so float rounding never prunes the best."""


@register_planner(
    "da",
    label="DA",
    title="Dist. Adv.",
    colour="#55a868",
    marker="s",
    searches_window=True,
    rules=("candidates",),
)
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
    Public code
        Under the public code's candidates rule (``protocol.candidates = "nearest"``) the
        candidates, ``R`` and the distances are the authors' public code's
        (:func:`distance_advantage_of_nearest`).
    """
    view = local_view(ctx)
    s = ctx.frame.cell_size
    width = ctx.frame.shape[1]
    win = view.window
    conn = ctx.rules.search.connectivity
    if ctx.rules.extent.whole_grid:
        # The whole grid is predicted: distances may leave the window, R stays inside it.
        graph: WindowGraph = RestrictedGraph(ctx.predicted_free(), win, conn)
        origin = (0, 0)
    else:
        graph = WindowGraph(passable_window(view), conn)
        origin = (win.r0, win.c0)
    robot_w = (ctx.robot[0] - origin[0], ctx.robot[1] - origin[1])
    reach, reach_total, n_reach = graph.distances(robot_w)
    cw = view.to_window(view.candidates, width) + np.array([win.r0 - origin[0], win.c0 - origin[1]])
    in_r = np.isfinite(reach[cw[:, 0], cw[:, 1]]) if len(cw) else np.zeros(0, bool)
    if not in_r.any():
        return nearest_outside(ctx, view, info={"reachable_cells": float(n_reach)})
    cands, cw, d_s = view.candidates[in_r], cw[in_r], view.candidate_d[in_r]
    # far(t) <= far(robot) + d(robot, t): bounds for free from the field that found R.
    upper = reach_total / n_reach + reach[cw[:, 0], cw[:, 1]]
    best, evaluated, farness = _argmax_distance_advantage(graph, cw, d_s, upper, reach)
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


def advantage_by_bounds(
    ctx: PlanningContext,
    passable: NDArray[np.bool_],
    win: Window,
    cands: NDArray[np.int64],
    length: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``far(t) - d(t)`` (cells) of given candidates, R the window's cells reachable by any path.

    For the nearest candidates with darepro's paths (``protocol.candidates = "nearest"``
    and ``ties = "wall_penalty"``): distances over the whole grid of ``passable`` cells with
    the protocol's connectivity, by :func:`_argmax_distance_advantage`'s branch and bound
    for the candidates inside the window (NaN for those it proves cannot win) and one whole
    search for each outside it.
    """
    w = ctx.frame.shape[1]
    graph = RestrictedGraph(passable, win, ctx.rules.search.connectivity)
    reach, total, n_reach = graph.distances(ctx.robot)
    cw = np.stack([cands // w, cands % w], axis=1)
    inside = np.isfinite(reach[cw[:, 0], cw[:, 1]])
    scores = np.full(len(cands), np.nan)
    if inside.any():
        upper = total / n_reach + reach[cw[inside, 0], cw[inside, 1]]
        _, evaluated, farness = _argmax_distance_advantage(
            graph, cw[inside], length[inside], upper, reach
        )
        sub = np.where(evaluated, farness - length[inside], np.nan)
        scores[inside] = sub
    for i in np.flatnonzero(~inside).tolist():
        _, t_total, t_count = graph.distances((int(cw[i, 0]), int(cw[i, 1])))
        if t_count == n_reach:
            scores[i] = t_total / t_count - length[i]
    return scores


def _argmax_distance_advantage(
    graph: WindowGraph,
    cells: NDArray[np.int64],
    d_robot: NDArray[np.float64],
    upper: NDArray[np.float64],
    reach: NDArray[np.float64],
) -> tuple[int, NDArray[np.bool_], NDArray[np.float64]]:
    """Branch and bound over candidate frontiers (window cells) for the best advantage.

    Two upper bounds of ``far(t_j)`` are kept for every candidate, both from the triangle
    inequality, and a candidate is searched only while its bound can still beat the best
    exact score. After searching from ``t_i``:

    * ``far(t_i) + d(t_i, t_j)`` (every cell reached via ``t_i``);
    * ``mean_s min(d(r, t_j) + d(r, s), d(t_i, t_j) + d(t_i, s))``: each cell ``s`` reached
      via whichever of the robot ``r`` and ``t_i`` is shorter. Any choice per cell bounds
      the mean, so the cells are binned by ``d(r, s) - d(t_i, s)`` and one threshold per
      candidate picks the branch bin by bin (exact up to one bin's width, and still valid).

    The whole loop runs compiled (:func:`_branch_and_bound_kernel`); ``tests/oracles.py``
    holds the same loop in NumPy, and ``tests/test_episode_exact.py`` replays episodes with
    it. On the whole-grid graph of ``prediction_extent = "all"``
    (:class:`~darepro.sim.distances.RestrictedGraph`) each candidate's search stops once
    every cell of R has settled, since only R's distances enter the score and the bounds,
    and R's mean is summed in NumPy's order (:func:`~darepro.sim.distances.pairwise_sum`).

    Parameters
    ----------
    graph : WindowGraph
        Known or predicted free cells of the window.
    cells : ndarray of shape (K, 2), int64
        Candidate frontier cells (window coordinates), in settle order.
    d_robot : ndarray of shape (K,), float64
        ``d(s, t)`` for each candidate (the robot's driving distance), cells.
    upper : ndarray of shape (K,), float64
        Valid upper bounds of ``far(t)`` known beforehand, cells.
    reach : ndarray of shape (h, w), float64
        Distances from the robot through the window's passable cells (``inf`` outside R).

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
    restricted = isinstance(graph, RestrictedGraph)
    watched = graph.watched if isinstance(graph, RestrictedGraph) else graph.passable
    k = len(cells)
    pw = graph.width
    # R's distances from the robot and padded indices, row-major (the order of reach[in_r])
    x = np.empty(reach.size, dtype=np.float64)
    r_idx = np.empty(reach.size, dtype=np.int64)
    n = _reachable_cells(reach, pw, x, r_idx)
    a = reach[cells[:, 0], cells[:, 1]]
    cells_p = np.asarray((cells[:, 0] + 1) * pw + cells[:, 1] + 1, dtype=np.int64)
    farness = np.full(k, np.nan)
    evaluated = np.zeros(k, dtype=np.bool_)
    dist = np.empty(graph.passable.shape[0], dtype=np.float64)
    best = _branch_and_bound_kernel(
        graph.blank,
        graph.ortho,
        graph.diag,
        graph.buckets,
        dist,
        cells_p,
        np.ascontiguousarray(d_robot, dtype=np.float64),
        np.ascontiguousarray(upper, dtype=np.float64),
        a,
        x[:n],
        r_idx[:n],
        BOUND_SLACK,
        farness,
        evaluated,
        watched,
        restricted,
    )
    return int(best), evaluated, farness


@numba.njit(cache=True)
def _reachable_cells(
    reach: NDArray[np.float64], pw: int, x: NDArray[np.float64], r_idx: NDArray[np.int64]
) -> int:  # pragma: no cover - compiled
    """Write the finite entries of ``reach`` and their padded flat indices (graph width ``pw``).

    Row-major, so ``x[:n]`` is ``reach[np.isfinite(reach)]``; returns ``n``.
    """
    n = 0
    for i in range(reach.shape[0]):
        for j in range(reach.shape[1]):
            v = reach[i, j]
            if v < math.inf:
                x[n] = v
                r_idx[n] = (i + 1) * pw + j + 1
                n += 1
    return n


@numba.njit(cache=True)
def _branch_and_bound_kernel(
    blank: NDArray[np.float64],
    ortho: NDArray[np.int64],
    diag: NDArray[np.int64],
    buckets: NDArray[np.int64],
    dist: NDArray[np.float64],
    cells_p: NDArray[np.int64],
    d_robot: NDArray[np.float64],
    upper0: NDArray[np.float64],
    a: NDArray[np.float64],
    x: NDArray[np.float64],
    r_idx: NDArray[np.int64],
    slack: float,
    farness: NDArray[np.float64],
    evaluated: NDArray[np.bool_],
    watched: NDArray[np.bool_],
    restricted: bool,
) -> int:  # pragma: no cover - compiled
    """:func:`_argmax_distance_advantage`'s loop on a padded window graph; return the best index.

    ``blank``: the graph's starting distances (:attr:`WindowGraph.blank`, ``-inf`` where no
    path may go). ``cells_p`` and ``r_idx``: padded flat indices of the candidates and of
    the cells of R (row-major, the order of ``reach[in_r]``); ``a`` and ``x``: the robot's
    distances to them. Fills ``farness`` and ``evaluated``. ``restricted``: the graph is the
    whole grid and R its ``watched`` cells reached (:class:`RestrictedGraph`): a search stops
    when R has settled and ``far`` is R's NumPy-ordered mean, as
    :meth:`RestrictedGraph.distances` gives.
    """
    k = cells_p.shape[0]
    n = x.shape[0]
    upper = np.empty(k, dtype=np.float64)
    for j in range(k):
        upper[j] = upper0[j] + slack * (1.0 + abs(upper0[j]))
    b = np.empty(k, dtype=np.float64)
    y = np.empty(n, dtype=np.float64)
    z = np.empty(n, dtype=np.float64)
    pair = np.empty(k, dtype=np.float64)
    best = -1
    best_score = -math.inf
    while True:
        i = -1
        bi = -math.inf
        for j in range(k):  # first maximum of the bounds of unevaluated candidates
            if not evaluated[j]:
                v = upper[j] - d_robot[j]
                if i < 0 or v > bi:
                    i = j
                    bi = v
        if i < 0 or bi == -math.inf:
            break
        if best >= 0 and (bi < best_score or (bi == best_score and i > best)):
            break
        dist[:] = blank
        stop = n if restricted else -1
        total, count = dial(cells_p[i], dist, buckets, ortho, diag, watched, stop)
        lo, hi = _gather_differences(dist, r_idx, x, y, z)
        far = pairwise_sum(y, 0, n) / n if restricted else total / count
        farness[i] = far
        evaluated[i] = True
        score = far - d_robot[i]
        if score > best_score or (score == best_score and i < best):
            best = i
            best_score = score
        for j in range(k):
            b[j] = dist[cells_p[j]]
        _pair_bound_runs_kernel(x, y, z, lo, hi, a, b, 128, pair)
        c = slack * (1.0 + far)
        for j in range(k):
            t = min(far + b[j], pair[j] / n) + c
            if t < upper[j]:
                upper[j] = t
    return best


@numba.njit(cache=True)
def _bounds_from_bins(
    cnt: NDArray[np.int64],
    sx: NDArray[np.float64],
    sy: NDArray[np.float64],
    n: int,
    lo: float,
    width: float,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """Each candidate's pair bound from the bins' counts and sums (slot ``q + 1``: bin ``q``).

    The slots become prefix sums (entry ``m`` covers bins ``0 .. m-1``); candidate ``j``
    takes the x branch in the ``m`` bins entirely at or below ``b_j - a_j``.
    """
    bins = cnt.shape[0] - 1
    for q in range(bins):
        cnt[q + 1] += cnt[q]
        sx[q + 1] += sx[q]
        sy[q + 1] += sy[q]
    for j in range(a.shape[0]):
        m = int(math.floor((b[j] - a[j] - lo) / width))
        m = min(max(m, 0), bins)
        out[j] = a[j] * cnt[m] + sx[m] + b[j] * (n - cnt[m]) + (sy[bins] - sy[m])


@numba.njit(cache=True)
def _gather_differences(
    dist: NDArray[np.float64],
    r_idx: NDArray[np.int64],
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    z: NDArray[np.float64],
) -> tuple[float, float]:  # pragma: no cover - compiled
    """Write ``y = dist[r_idx]`` and ``z = x - y``; return the least and largest ``z``."""
    lo = math.inf
    hi = -math.inf
    for q in range(r_idx.shape[0]):
        v = dist[r_idx[q]]
        y[q] = v
        d = x[q] - v
        z[q] = d
        lo = min(lo, d)
        hi = max(hi, d)
    return lo, hi


@numba.njit(cache=True)
def _pair_bound_runs_kernel(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    z: NDArray[np.float64],
    lo: float,
    hi: float,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    bins: int,
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """Upper bounds of ``sum_s min(a_j + x_s, b_j + y_s)`` for every ``j``, given ``z = x - y``.

    Cells whose ``z`` falls in a bin entirely at or below ``b_j - a_j`` take the ``a_j +
    x_s`` branch, all others the ``b_j + y_s`` branch. Neighbouring cells of R mostly fall
    into the same bin, so a bin's sums are carried in registers while the bin repeats and
    stored when it changes: the same additions in the same order as adding into the bin's
    slot cell by cell.
    """
    n = x.shape[0]
    width = (hi - lo) / bins if hi > lo else 1.0
    cnt = np.zeros(bins + 1, dtype=np.int64)
    sx = np.zeros(bins + 1, dtype=np.float64)
    sy = np.zeros(bins + 1, dtype=np.float64)
    cur = -1  # the slot (bin + 1) whose sums are in ac, ax, ay
    ac = 0
    ax = 0.0
    ay = 0.0
    for s in range(n):
        q = min(int((z[s] - lo) / width), bins - 1) + 1
        if q != cur:
            if cur >= 0:
                cnt[cur] = ac
                sx[cur] = ax
                sy[cur] = ay
            cur = q
            ac = cnt[q]
            ax = sx[q]
            ay = sy[q]
        ac += 1
        ax += x[s]
        ay += y[s]
    if cur >= 0:
        cnt[cur] = ac
        sx[cur] = ax
        sy[cur] = ay
    _bounds_from_bins(cnt, sx, sy, n, lo, width, a, b, out)


def advantage_field(ctx: PlanningContext) -> tuple[LocalView, NDArray[np.float64]]:
    """Return the distance advantage (metres) of every reachable cell the robot has not seen.

    For an unexplored cell ``x`` of the reachable set ``R`` (predicted free), the advantage is
    ``far(x) - d(s, x)`` with both distances through known and predicted free cells; for a
    frontier cell it is the planner's own score (``d(s, t)`` through known free cells). Other
    cells are NaN. One exact search per cell: meant for figures (Fig. 2), not for planning.

    Returns
    -------
    view : LocalView
    field : ndarray of shape view.window.shape, float64

    """
    view = local_view(ctx)
    win = view.window
    s = ctx.frame.cell_size
    graph = WindowGraph(passable_window(view))
    reach, _, _ = graph.distances((ctx.robot[0] - win.r0, ctx.robot[1] - win.c0))
    field = np.full(win.shape, np.nan)
    unexplored = np.isfinite(reach) & view.predicted
    for r, c in np.argwhere(unexplored):
        _, total, count = graph.distances((int(r), int(c)))
        field[r, c] = (total / count - reach[r, c]) * s
    cw = view.to_window(view.candidates, ctx.frame.shape[1])
    for (r, c), d in zip(cw.tolist(), view.candidate_d.tolist(), strict=True):
        if np.isfinite(reach[r, c]):
            _, total, count = graph.distances((r, c))
            field[r, c] = (total / count - d) * s
    return view, field


@register_variant("da", candidates="nearest")
def distance_advantage_of_nearest(ctx: PlanningContext) -> Decision | None:
    """Distance advantage over the public code's nearest candidates.

    ``mean_{r in R} D_t(r) - D(t)`` (:mod:`~darepro.sim.planners.nearest_candidates`), ``R``
    the known or predicted free cells of the local window that the robot can reach by any
    path. Under the public code's breadth-first search every candidate's sum over R is a
    breadth-first search that stops once it has reached all of R, the public code's way.
    With darepro's paths (``connectivity = 8`` in the ablation), the same candidates and R,
    but the scores ``far(t) - d(t)`` in 8-connected lengths, by the branch and bound
    (:func:`advantage_by_bounds`).
    """
    res, cands, length = nearest_candidates(ctx)
    if len(cands) == 0:
        return None
    h, w = ctx.frame.shape
    win = ctx.local_window()
    passable = ctx.passable
    info = {"candidates": float(len(cands))}
    if not ctx.rules.search.breadth_first:
        scores = advantage_by_bounds(ctx, passable, win, cands, length)
        return choose(ctx, res, cands, scores, info)
    region = np.zeros((h, w), dtype=np.bool_)
    region[win.slices()] = passable[win.slices()]
    reach = ctx.breadth_first().reached(region)
    n = int(np.count_nonzero(reach))
    sums = _distance_sums(ctx, passable, reach, cands, length + 1.0)
    scores = np.where(sums >= 0, sums / float(n) - (length + 1.0), np.nan)
    info["reachable_cells"] = float(n)
    info["evaluated"] = float(np.count_nonzero(sums >= 0))
    return choose(ctx, res, cands, scores, info)


def _distance_sums(
    ctx: PlanningContext,
    passable: NDArray[np.bool_],
    reach: NDArray[np.bool_],
    cands: NDArray[np.int64],
    d_robot: NDArray[np.float64],
) -> NDArray[np.int64]:
    """``sum_{r in R} D_t(r)`` of every candidate ``t`` that can still win; -1 for the rest.

    Breadth-first, exact integers; each search runs over the whole grid and stops once it
    has reached all of R (``reach``), and a candidate that the searches before it prove
    cannot have the best score, or tie it, is not searched
    (:meth:`~darepro.sim.breadth_first.BreadthFirst.advantage_sums`). The public code
    searches from every candidate: a search whose queue would have overflowed its queue
    adds the event, which a search left out could in principle hide.
    """
    w = ctx.frame.shape[1]
    bf = ctx.services.breadth_work
    bf.set_passable(passable)
    bf.set_targets(reach)
    sums = bf.advantage_sums(np.stack([cands // w, cands % w], axis=1), d_robot)
    if ctx.rules.search.overflows(bf.last_peak, ctx.frame.shape) and (
        QUEUE_OVERFLOW not in ctx.events
    ):
        ctx.events.append(QUEUE_OVERFLOW)
    return sums
