"""Information-gain maximisation (paper, eq. 4; Gonzalez-Banos and Latombe 2002)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.config import SensorConfig, spec
from darepro.errors import ConfigError
from darepro.sim.gain import FootprintCache, region_layers, tree_gains
from darepro.sim.paths import SearchTree
from darepro.sim.planners import register_planner, register_variant
from darepro.sim.planners.base import Decision, PlanningContext
from darepro.sim.planners.local import LocalView, local_view, nearest_outside, prediction_patch
from darepro.sim.planners.nearest_candidates import choose, nearest_candidates

DEFAULT_LAMBDA_M = 4.0
"""Default gain affinity for Table I, metres of path per unit of log gain (docs, "Planners")."""


@dataclass(frozen=True)
class InformationGainParams:
    """Parameters of the information-gain planner."""

    lambda_m: float = field(
        default=DEFAULT_LAMBDA_M,
        metadata=spec(
            "gain affinity: metres of path worth a factor e of gain (0: nearest frontier; "
            "negative: prefer low gain)",
            unit="m",
            ge=-1000.0,
            le=1000.0,
            rule="ig",
            public=0.75,
        ),
    )
    gain: str = field(
        default="naive",
        metadata=spec(
            "gain estimator: naive (unknown space does not occlude) or true (the real "
            "would-be scans)",
            choices=("naive", "true"),
            rule="ig",
            public="true",
        ),
    )
    path_stride: int = field(
        default=1,
        metadata=spec(
            "gain is collected at every path_stride-th cell of a path and at its goal "
            "(1: every cell, exact)",
            unit="cells",
            ge=1,
            le=100,
        ),
    )
    gain_rays: int = field(
        default=360,
        metadata=spec(
            "rays of the naive estimator's would-be scans (the true estimator always uses the "
            "robot's lidar)",
            ge=8,
            le=100_000,
        ),
    )


def ig_uses_predictions(params: Mapping[str, Any]) -> bool:
    """Only the naive estimator reads predictions; the true one uses the real scans."""
    return bool(params["gain"] != "true")


def ig_collapse(params: Mapping[str, Any]) -> str | None:
    """At ``lambda = 0`` the utility is ``-d``: nearest frontier, the same trajectory."""
    return "nf" if float(params["lambda_m"]) == 0.0 else None


@register_planner(
    "ig",
    params=InformationGainParams,
    label="IG",
    title="IG Max.",
    colour="#c44e52",
    colours={"true": "#8172b2"},
    marker="^",
    uses_predictions=ig_uses_predictions,
    collapse=ig_collapse,
    path_params=(("", "gain"), ("lam", "lambda_m")),
    searches_window=True,
    rules=("candidates", "ig"),
)
def information_gain(ctx: PlanningContext, params: InformationGainParams) -> Decision | None:
    """Information gain: ``t* = argmax_t ( lambda * log G(s, t) - d(s, t) )`` (eq. 4).

    Utility
        ``lambda_m * ln(max(G, 1)) - d(s, t)``, metres (IG's rule,
        :class:`~darepro.sim.rules.planning.IgRule`: ``ln(1 + G)`` under the public code's
        score). ``G``: cells unknown now that the scans along the shortest path from ``s``
        to ``t`` would make known (their union; one scan at ``t`` under the public code's
        gain site), estimated by ``gain`` (see :mod:`darepro.sim.gain`), at every
        ``path_stride``-th cell and at ``t``. A gain below one cell counts as one, so that
        ``log G`` is finite. Since the argmax does not change when ``G`` is scaled, cells
        and square metres give the same decisions.
    Candidates
        The reachable frontier cells of the local window, plus the nearest reachable
        frontier anywhere (which makes ``lambda_m = 0`` exactly nearest frontier).
    Tie-breaking
        Equal utilities go to the nearest frontier, then to the robot search's settle order.
    Predictions
        The naive estimator casts its rays on the map completed by the predictor
        (``config.prediction``); the true one does not need them.
    Public code
        Under the public code's candidates rule (``protocol.candidates = "nearest"``), its
        candidates and its score (:func:`information_gain_of_nearest`).
    """
    term = ctx.rules.ig.term
    return choose_by_gain(
        ctx, params, lambda gains, d_m: ig_utility(params.lambda_m, term, gains, d_m)
    )


@register_variant("ig", candidates="nearest")
def information_gain_of_nearest(
    ctx: PlanningContext, params: InformationGainParams
) -> Decision | None:
    """Information gain over the public code's nearest candidates: ``(lambda / s * ln G' - D) s``.

    ``ln G'`` IG's rule's term of the gain (``ln(1 + G)`` under the public code's score),
    ``D`` the public code's distance (steps plus one), ``s`` the cell size
    (:mod:`~darepro.sim.planners.nearest_candidates`).
    """
    lam = params.lambda_m / ctx.frame.cell_size
    term = ctx.rules.ig.term
    return gain_of_nearest(ctx, params, lambda g, d: ig_utility(lam, term, g, d))


def ig_utility(
    lam: float,
    term: Callable[[NDArray[np.int64]], NDArray[np.float64]],
    gains: NDArray[np.int64],
    d: NDArray[np.float64],
) -> NDArray[np.float64]:
    """IG's score ``lambda * term(G) - d`` (in the units of ``lambda`` and ``d``)."""
    return np.asarray(lam * term(gains) - d, dtype=np.float64)


def gain_of_nearest(
    ctx: PlanningContext, params: InformationGainParams, utility: Utility
) -> Decision | None:
    """Score the public code's nearest candidates by ``utility(G, D) * s`` (IG, IG-sqrt)."""
    res, cands, length = nearest_candidates(ctx)
    if len(cands) == 0:
        return None
    gains = gains_along_paths(ctx, res, cands, params)
    scores = utility(gains, length + 1.0) * ctx.frame.cell_size
    return choose(ctx, res, cands, scores, {"candidates": float(len(cands))})


Utility = Callable[[NDArray[np.int64], NDArray[np.float64]], NDArray[np.float64]]
"""``utility(gains, d_m)``: the score of candidates of gain ``gains`` (cells) at path
lengths ``d_m`` (metres), higher is better."""


def choose_by_gain(
    ctx: PlanningContext, params: InformationGainParams, utility: Utility
) -> Decision | None:
    """Pick IG's goal under any ``utility`` of gain and path length (IG, IG-sqrt).

    The candidates, gain estimators, tie-breaking and fallback of :func:`information_gain`;
    only the score differs between the planners that share it.
    """
    view = local_view(ctx)
    if view.nearest is None:  # nothing reachable near the robot: the nearest anywhere
        return nearest_outside(ctx, view)
    frame = ctx.frame
    width = frame.shape[1]
    s = frame.cell_size
    goals, d = view.candidates, view.candidate_d
    # (the candidates are in settle order, so the nearest is among them only as the first)
    if view.nearest_is_global and not (len(goals) and goals[0] == view.nearest):
        goals = np.concatenate([[view.nearest], goals])
        d = view.search.length(goals)
    gains = gains_along_paths(ctx, view.search, goals, params, view)
    scores = utility(gains, d * s)
    nearest_global = view.nearest if view.nearest_is_global else -1
    first = _preferred(goals, scores, nearest_global)
    if not view.nearest_is_global:
        # The nearest frontier lies beyond the search region: score it on its own path.
        best_local = first if first >= 0 else None
        res = ctx.search_from_robot(stop_after=1)
        nearest = int(res.targets_found[0])
        g_n = gains_along_paths(ctx, res, np.array([nearest]), params, view)[0]
        d_n = float(res.length(nearest))
        score_n = float(utility(np.array([g_n]), np.array([d_n * s]))[0])
        if best_local is None or score_n >= scores[best_local]:
            return _decision(
                ctx, view, res, nearest, score_n, g_n, d_n, goals, scores, fallback=True
            )
        # The global search overwrote the local one: rebuild the chosen path locally.
        view = local_view(ctx)
        i = best_local
    else:
        i = first
    goal = int(goals[i])
    win = view.window
    outside = not (win.r0 <= goal // width < win.r1 and win.c0 <= goal % width < win.c1)
    return _decision(
        ctx,
        view,
        view.search,
        goal,
        float(scores[i]),
        int(gains[i]),
        float(d[i]),
        goals,
        scores,
        fallback=bool(outside),
    )


@numba.njit(cache=True)
def _preferred(
    goals: NDArray[np.int64], scores: NDArray[np.float64], nearest: int
) -> int:  # pragma: no cover - compiled
    """Return the index of the preferred candidate; -1 if there is none.

    The highest score (NaN lowest), then the nearest frontier (flat index ``nearest``, -1:
    none), then the first: a later candidate wins on a higher score, or on an equal score
    when it is the nearest frontier and the one before is not.
    """
    if goals.shape[0] == 0:
        return -1
    best = 0
    for i in range(1, goals.shape[0]):
        si, sb = scores[i], scores[best]
        higher = si > sb or (np.isnan(sb) and not np.isnan(si))
        if higher or (si == sb and goals[i] == nearest and goals[best] != nearest):
            best = i
    return best


def _decision(
    ctx: PlanningContext,
    view: LocalView,
    res: SearchTree,
    goal: int,
    score: float,
    gain: int,
    d_cells: float,
    goals: NDArray[np.int64],
    scores: NDArray[np.float64],
    fallback: bool,
) -> Decision:
    width = ctx.frame.shape[1]
    return ctx.decision_to(
        res,
        goal,
        score=score,
        candidates=np.stack([goals // width, goals % width], axis=1),
        candidate_scores=scores,
        fallback=fallback,
        info={"gain_cells": float(gain), "d_m": d_cells * ctx.frame.cell_size},
        window=view.window.bounds,
        prediction=prediction_patch(view),
    )


def footprints(ctx: PlanningContext, params: InformationGainParams) -> FootprintCache:
    """Return the episode's footprint cache of ``params``'s estimator (made at the first call)."""
    sensor = ctx.services.sensor
    rays = params.gain_rays if params.gain == "naive" else sensor.n_rays
    key = f"ig_footprints_{params.gain}_{rays}"
    cache = ctx.services.cache.get(key)
    if cache is None:
        would_be = SensorConfig(n_rays=rays, max_range_m=sensor.max_range_m)
        cache = FootprintCache(ctx.services.world, ctx.frame, ctx.services.theta0, would_be)
        if 2 * cache.radius + 1 > 64:
            raise ConfigError(
                f"sensor.max_range_m: {would_be.max_range_m} m is {cache.radius} cells at "
                f"{ctx.frame.cell_size} m cells; the gain estimator supports at most 31"
            )
        ctx.services.cache[key] = cache
    return cache


def gains_along_paths(
    ctx: PlanningContext,
    res: SearchTree,
    goals: NDArray[np.int64],
    params: InformationGainParams,
    view: LocalView | None = None,
) -> NDArray[np.int64]:
    """Return the gain (cells) of the path from the robot to each goal in ``res``.

    Where the gain is measured is IG's rule's (:class:`~darepro.sim.rules.planning.IgRule`):
    every scan along the path (the paper protocol) or one at the goal; under the public
    code's ray-traversal mapping with the gain at the goal, the true gain is the count of
    cells one thin-ray scan would change (:func:`ray_gains_at`).

    Parameters
    ----------
    ctx : PlanningContext
    res : SearchTree
        The search whose predecessors define the paths.
    goals : ndarray of shape (K,), int64
        Settled flat indices.
    params : InformationGainParams
    view : LocalView, optional
        Supplies the predicted window for the naive estimator (made here if not given).

    """
    rule = ctx.rules.ig
    if params.gain == "true" and rule.counts_changes:
        return ray_gains_at(ctx, goals)
    if view is None:
        view = local_view(ctx)  # (a kept search: res stays valid)
    cache = footprints(ctx, params)
    m = ctx.robot_map
    h, w = m.shape
    index = ctx.services.cache.get("ig_tree_index")
    if index is None:
        index = ctx.services.cache["ig_tree_index"] = np.full(h * w, -1, dtype=np.int64)
    tree = rule.tree(res, goals, params.path_stride, cache.radius, (h, w), index)
    # Rays from the nodes stay within p cells of them: the region is all they read.
    unknown, occ = region_layers(m.grid, view.predicted_grid, view.window.bounds, tree.box)
    fp_row = np.zeros(len(tree.nodes), dtype=np.int64)  # (the rows of unused nodes are not read)
    used = tree.nodes[tree.use]
    if params.gain == "true":
        fp_row[tree.use] = cache.true_rows(used)
    else:
        fp_row[tree.use] = cache.naive_rows(used, occ, (tree.box[0], tree.box[2]))
    out = tree_gains(
        tree.parent,
        tree.depth,
        tree.is_goal,
        tree.use,
        tree.rows,
        tree.cols,
        cache.store,
        unknown,
        params.path_stride,
        fp_row,
    )
    return out[tree.goal_node]


def ray_gains_at(ctx: PlanningContext, goals: NDArray[np.int64]) -> NDArray[np.int64]:
    """Cells a true scan at each goal cell would change under the ray-traversal rule.

    The authors' public code's information gain: a thin-ray scan from the goal's centre
    against the true walls, integrated into the robot's map by
    :func:`~darepro.sim.ray_mapping.integrate` without writing it, counting every cell that
    would change. What each viewpoint's rays see is kept for the episode (bit-packed: an
    office episode meets tens of thousands of candidate cells).
    """
    from darepro.sim.ray_mapping import RayPatch, count_changes, patch_half, ray_patch

    sensor = ctx.services.rays
    if sensor is None:  # IgRule.counts_changes is set only under ray-traversal mapping
        raise ValueError("the ray-traversal gain needs the episode's thin-ray lidar")
    store = ctx.services.cache.setdefault("ig_ray_patches", {})
    w = ctx.frame.shape[1]
    grid = ctx.robot_map.grid
    side = 2 * patch_half(sensor.max_range) + 1
    n = side * side
    out = np.zeros(len(goals), dtype=np.int64)
    for i, g in enumerate(goals.tolist()):
        packed = store.get(g)
        if packed is None:
            p = ray_patch(sensor.scan(float(g % w), float(g // w)), sensor.max_range)
            packed = (np.packbits(p.seen_free), np.packbits(p.seen_occupied), p.row0, p.col0)
            store[g] = packed
        bf, bo, row0, col0 = packed
        free = np.unpackbits(bf, count=n).reshape(side, side).astype(np.bool_)
        occ = np.unpackbits(bo, count=n).reshape(side, side).astype(np.bool_)
        out[i] = count_changes(grid, RayPatch(free, occ, row0, col0))
    return out
