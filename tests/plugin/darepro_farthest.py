"""A darepro planner outside the package, in one file: the farthest reachable frontier."""

from darepro.sim.planners import register_planner


@register_planner("farthest", label="Farthest", colour="#dd8452", uses_predictions=False)
def farthest_frontier(ctx):
    """Farthest frontier: the reachable frontier cell with the longest path."""
    res = ctx.search_from_robot()
    if len(res.targets_found) == 0:
        return None
    goal = int(res.targets_found[-1])
    d_m = float(res.length(goal)) * ctx.frame.cell_size
    return ctx.decision_to(res, goal, score=d_m, info={"d_m": d_m})
