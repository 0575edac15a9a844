"""A darepro planner with a parameter, outside the package, in one file: the k-th frontier."""

from dataclasses import dataclass, field

from darepro.config import spec
from darepro.sim.planners import register_planner


@dataclass(frozen=True)
class RankedParams:
    """Parameters of the k-th nearest frontier planner."""

    rank: int = field(
        default=1,
        metadata=spec("which reachable frontier cell, by path length (1: the nearest)", ge=1),
    )


@register_planner(
    "ranked", params=RankedParams, label="Ranked", colour="#64b5cd", uses_predictions=False
)
def ranked_frontier(ctx, params):
    """Ranked frontier: the rank-th reachable frontier cell by path length (or the farthest)."""
    res = ctx.search_from_robot(stop_after=params.rank)
    if len(res.targets_found) == 0:
        return None
    goal = int(res.targets_found[min(params.rank, len(res.targets_found)) - 1])
    d_m = float(res.length(goal)) * ctx.frame.cell_size
    return ctx.decision_to(res, goal, score=-d_m, info={"d_m": d_m})
