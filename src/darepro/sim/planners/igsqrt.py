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

from dataclasses import dataclass, field

import numpy as np

from darepro.config import spec
from darepro.sim.planners import register_planner, register_variant
from darepro.sim.planners.base import Decision, PlanningContext
from darepro.sim.planners.information_gain import (
    InformationGainParams,
    choose_by_gain,
    gain_of_nearest,
    ig_collapse,
    ig_uses_predictions,
)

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
    uses_predictions=ig_uses_predictions,
    collapse=ig_collapse,
    path_params=(("", "gain"), ("lam", "lambda_m")),
    searches_window=True,
    rules=("candidates", "ig"),
)
def sqrt_information_gain(ctx: PlanningContext, params: SqrtGainParams) -> Decision | None:
    """Square-root information gain: ``argmax_t ( lambda * sqrt(G) - d(s, t) )``, metres.

    Utility
        ``lambda_m * sqrt(G * a) - d(s, t)``, ``a`` the cell area, ``G`` the gain in cells
        of IG (the union of the would-be scans along the path, ``gain`` estimator).
    Candidates, tie-breaking, predictions, fallback
        As information gain (``lambda_m = 0`` is exactly nearest frontier).
    Public code
        Under the public code's candidates rule, ``(lambda * sqrt(G) - D) * s``
        (:func:`sqrt_information_gain_of_nearest`).
    """
    s = ctx.frame.cell_size
    return choose_by_gain(
        ctx, params, lambda gains, d_m: params.lambda_m * np.sqrt(gains * (s * s)) - d_m
    )


@register_variant("igsqrt", candidates="nearest")
def sqrt_information_gain_of_nearest(
    ctx: PlanningContext, params: SqrtGainParams
) -> Decision | None:
    """Square-root gain over the public code's nearest candidates: ``(lambda sqrt(G) - D) s``."""
    lam = params.lambda_m
    return gain_of_nearest(ctx, params, lambda g, d: lam * np.sqrt(g.astype(np.float64)) - d)
