"""Nearest frontier (paper, eq. 3; Yamauchi 1997)."""

from __future__ import annotations

from darepro.sim.planners import register_planner
from darepro.sim.planners.base import Decision, PlanningContext


@register_planner(
    "nf",
    label="NF",
    title="Nearest Frontier",
    colour="#4c72b0",
    marker="o",
    uses_predictions=False,
)
def nearest_frontier(ctx: PlanningContext) -> Decision | None:
    """Nearest frontier: ``t* = argmin_{t in F} d(s, t)`` (eq. 3).

    Utility
        ``-d(s, t)`` in metres, ``d`` the shortest 8-connected path length through known
        free cells.
    Inputs
        The robot's map only; predictions are ignored.
    Tie-breaking
        Among equally near frontiers, the one whose path has the smallest wall penalty,
        then the smallest row-major index (the search's settle order,
        :mod:`darepro.sim.paths`).
    Termination
        Returns None when no frontier is reachable through known free cells.
    Cost
        The search stops at the first frontier it settles.
    """
    res = ctx.search_from_robot(stop_after=1)
    if len(res.targets_found) == 0:
        return None
    goal = int(res.targets_found[0])
    d_m = float(res.length(goal)) * ctx.frame.cell_size
    return ctx.decision_to(res, goal, score=-d_m, info={"d_m": d_m})
