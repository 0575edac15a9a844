"""The public code's candidates (the candidates rule's ``nearest`` variant).

Distance advantage, information gain and the frontier tour of the authors' public code
score the same goals: the reachable frontier cells in order of path length from the robot
(ties as the robot's search orders them: :mod:`darepro.sim.breadth_first` under
``protocol.ties = "public"``), those within the local window's half-width ``h`` of path
(60 cells at the defaults) and one more, at most :data:`MAX_CANDIDATES`
(:func:`nearest_candidates`). The best score wins; of equal scores the first candidate
(:func:`choose`).

Distances are counted as the public code counts them, the robot's cell being 1: a
candidate ``t`` at ``k`` steps from the robot has ``D(t) = k + 1``, and the offset stays in
the scores (it changes how they round, so which of two nearly equal ones is larger). Each
planner scores them in its own module, registered as its ``nearest`` variant
(:func:`~darepro.sim.planners.register_variant`):

* distance advantage: ``mean_{r in R} D_t(r) - D(t)``, ``D_t(r)`` the steps from ``t`` to
  ``r`` plus one and ``R`` the known or predicted free cells of the local window that the
  robot can reach by any path
  (:func:`~darepro.sim.planners.distance_advantage.distance_advantage_of_nearest`);
* information gain: ``(lambda / s * ln(1 + G) - D(t)) * s``, ``s`` the cell size and ``G``
  the cells one true scan at ``t`` would change (IG's rule,
  :class:`~darepro.sim.rules.planning.IgRule`;
  :func:`~darepro.sim.planners.information_gain.gain_of_nearest`); the square-root variant
  ``(lambda * sqrt(G) - D(t)) * s``;
* the frontier tour: Christofides over the candidates
  (:func:`~darepro.sim.planners.tsp.tour_of_nearest`).

The local window does not restrict the paths: the robot's search and the searches from the
candidates run over every passable cell of the grid.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from darepro.sim.paths import SearchTree
from darepro.sim.planners.base import Decision, PlanningContext

MAX_CANDIDATES = 500
"""At most this many frontiers are scored."""


def nearest_candidates(
    ctx: PlanningContext,
) -> tuple[SearchTree, NDArray[np.int64], NDArray[np.float64]]:
    """Return the robot's search, the candidates (flat indices) and their path lengths (cells).

    See the module docstring; the lengths are steps under breadth-first search. The search
    stays valid through the planner's later searches (``keep``).
    """
    res = ctx.search_from_robot(keep=True)
    found = np.asarray(res.targets_found, dtype=np.int64)
    length = np.asarray(res.length(found), dtype=np.float64)
    keep = min(int(np.count_nonzero(length <= ctx.window_half)) + 1, MAX_CANDIDATES, len(found))
    return res, found[:keep], length[:keep]


def choose(
    ctx: PlanningContext,
    res: SearchTree,
    cands: NDArray[np.int64],
    scores: NDArray[np.float64],
    info: dict[str, float],
) -> Decision:
    """Return the decision for the first best score (NaN never wins)."""
    finite = np.where(np.isnan(scores), -np.inf, scores)
    best = int(np.argmax(finite))
    w = ctx.frame.shape[1]
    return ctx.decision_to(
        res,
        int(cands[best]),
        float(scores[best]),
        candidates=np.stack([cands // w, cands % w], axis=1),
        candidate_scores=scores,
        info=info,
    )


__all__ = ["MAX_CANDIDATES", "choose", "nearest_candidates"]
