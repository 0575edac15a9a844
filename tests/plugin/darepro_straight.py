"""A darepro planner outside the package, in one file: README "Add a planner", installable."""

import numpy as np

from darepro.sim.planners import register_planner


@register_planner("straight", label="Straight-line NF", colour="#dd8452", uses_predictions=False)
def straight_line_frontier(ctx):
    """The reachable frontier cell nearest in a straight line; the shorter path breaks ties."""
    res = ctx.search_from_robot()  # Dijkstra through known free cells, to every frontier
    if len(res.targets_found) == 0:
        return None  # nothing reachable is left: the episode ends
    rows, cols = np.divmod(res.targets_found, ctx.frame.shape[1])  # settle order: by path
    d2 = (rows - ctx.robot[0]) ** 2 + (cols - ctx.robot[1]) ** 2
    goal = int(res.targets_found[np.argmin(d2)])  # the first of equals: the shorter path
    return ctx.decision_to(res, goal, score=-float(np.sqrt(d2.min())) * ctx.frame.cell_size)
