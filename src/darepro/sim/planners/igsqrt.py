"""Information gain with a square-root gain (Shrestha et al. 2019), as in the public code.

``t* = argmax_t ( lambda * sqrt(G(s, t)) - d(s, t) )``.

Everything but the utility is the information-gain planner's
(:mod:`darepro.sim.planners.information_gain`): the same candidates (the local window's
reachable frontiers plus the nearest one), the same gain estimators (``naive``, ``true``),
the same tie-breaking and fallback. ``G`` is measured in square metres, so that
``sqrt(G)`` is a length and ``lambda`` is dimensionless: the side of the square of newly
seen area that is worth one metre of path. (The logarithm of IG does not care about the
unit of ``G``; the square root does.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from darepro.config import spec
from darepro.sim.planners import register_planner
from darepro.sim.planners.base import Decision, PlanningContext
from darepro.sim.planners.information_gain import (
    InformationGainParams,
    _decision,
    _footprints,
    _ig_collapse,
    _ig_uses_predictions,
    _preference,
    gains_along_paths,
)
from darepro.sim.planners.local import local_view, nearest_outside

DEFAULT_LAMBDA = 1.0
"""Default gain affinity: one metre of path per metre of sqrt(newly seen area)."""


@dataclass(frozen=True)
class SqrtGainParams(InformationGainParams):
    """Parameters of the square-root information-gain planner (IG's, other ``lambda_m``)."""

    lambda_m: float = field(
        default=DEFAULT_LAMBDA,
        metadata=spec(
            "gain affinity: metres of path worth one metre of sqrt(gain area) (0: nearest "
            "frontier; negative: prefer low gain)",
            ge=-1000.0,
            le=1000.0,
        ),
    )


@register_planner(
    "igsqrt",
    params=SqrtGainParams,
    label="IG-sqrt",
    title="IG-sqrt",
    colour="#937860",
    colours={"true": "#da8bc3"},
    marker="v",
    uses_predictions=_ig_uses_predictions,
    collapse=_ig_collapse,
    path_params=(("", "gain"), ("lam", "lambda_m")),
)
def sqrt_information_gain(ctx: PlanningContext, params: SqrtGainParams) -> Decision | None:
    """Square-root information gain: ``argmax_t ( lambda * sqrt(G) - d(s, t) )``, metres.

    Utility
        ``lambda_m * sqrt(G * a) - d(s, t)``, ``a`` the cell area, ``G`` the gain in cells
        of IG (the union of the would-be scans along the path, ``gain`` estimator).
    Candidates, tie-breaking, predictions, fallback
        As information gain (``lambda_m = 0`` is exactly nearest frontier).
    """
    view = local_view(ctx)
    if view.nearest is None:
        return nearest_outside(ctx, view)
    s = ctx.frame.cell_size
    width = ctx.frame.shape[1]
    cache = _footprints(ctx, params)
    goals = view.candidates
    if view.nearest_is_global and view.nearest not in set(goals.tolist()):
        goals = np.concatenate([[view.nearest], goals])
    gains = gains_along_paths(ctx, view, view.search, goals, params, cache)
    d = view.search.length(goals)
    scores = params.lambda_m * np.sqrt(gains * (s * s)) - d * s
    order = _preference(goals, scores, view.nearest if view.nearest_is_global else None)
    if not view.nearest_is_global:
        best_local = int(order[0]) if len(order) else None
        res = ctx.search_from_robot(stop_after=1)
        nearest = int(res.targets_found[0])
        g_n = gains_along_paths(ctx, view, res, np.array([nearest]), params, cache)[0]
        d_n = float(res.length(nearest))
        score_n = params.lambda_m * math.sqrt(g_n * s * s) - d_n * s
        if best_local is None or score_n >= scores[best_local]:
            return _decision(
                ctx, view, res, nearest, score_n, g_n, d_n, goals, scores, fallback=True
            )
        view = local_view(ctx)  # the global search replaced the local one: search again
        i = best_local
    else:
        i = int(order[0])
    goal = int(goals[i])
    outside = not view.window.contains(np.array([goal // width, goal % width]))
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
