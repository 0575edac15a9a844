"""The planning rules: frontiers, the cells paths use, predictions, candidates, IG's score.

What a planner sees of the protocol (:class:`~darepro.sim.rules.PlanningRules`, the
planning context's ``rules``):

* :class:`FrontierRule` (``protocol.frontiers``, ``unreachable_frontiers``,
  ``frontier_min_distance_cells``): which cells are frontiers and may be goals, and whether
  those the robot's search cannot reach are forgotten at each plan;
* :class:`PathMapRule` (``protocol.path_map``): the cells every planner's paths may use;
* :class:`ExtentRule` (``protocol.prediction_extent``): the cells the oracle predicts;
* :class:`CandidatesRule` (``protocol.candidates``): the goals DA, IG, IG-sqrt and TSP
  score. The public code's variant picks each such planner's implementation for the
  episode (:attr:`~darepro.sim.planners.PlannerSpec.variants`);
* :class:`IgRule` (``protocol.ig_score``, ``protocol.ig_gain_at``): IG's score of a gain,
  and where along the path its gain is measured.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from darepro.sim.frontiers import without_cell
from darepro.sim.gain import TreeInRegion, tree_in_region, tree_region
from darepro.sim.paths import SearchTree
from darepro.sim.predictions import Predictor, Window, local_window
from darepro.sim.robot_map import RobotMap
from darepro.sim.rules.driving import Plan

FORGET_TWICE_EVERY = 100
"""Under ``unreachable_frontiers = "forget"``, every 100th plan (the first included) forgets
twice: the public code's main loop plans once more before it, for its progress report."""


class PlanState(Plan, Protocol):
    """What the planning rules read of a planning step (a planning context)."""

    def predicted_free(self) -> NDArray[np.bool_]:
        """Known free cells plus those predicted free."""

    def search_from_robot(
        self,
        targets: NDArray[np.bool_] | None = None,
        stop_after: int = 0,
        max_length: float = math.inf,
        stop_mask: NDArray[np.bool_] | None = None,
        region: tuple[int, int, int, int] | None = None,
        keep: bool = False,
    ) -> SearchTree:
        """Return the robot's paths."""


class FrontierRule:
    """Which frontier cells may be goals, and what becomes of unreachable ones.

    Parameters
    ----------
    shape : str
        ``adjacent8`` (the paper protocol: free cells 8-adjacent to observable unknown
        space) or ``adjacent4_decimated`` (the public code: 4-adjacent, then thinned);
        :data:`darepro.sim.frontiers.FRONTIER_RULES`, kept by the robot's map.
    forget : bool
        Whether frontier cells the robot's search cannot reach are turned unknown at each
        plan (the public code).
    min_distance_cells : float
        Frontiers nearer than this (path length from the robot) are no goals.
    connectivity : int
        The search rule's, for that path length.

    """

    def __init__(
        self, shape: str, forget: bool, min_distance_cells: float, connectivity: int
    ) -> None:
        self.shape = shape
        self.forget = forget
        self.min_distance_cells = min_distance_cells
        self.connectivity = connectivity

    def goals(self, plan: PlanState) -> NDArray[np.bool_]:
        """Return the frontier cells the planners may choose as goals (module docstring).

        The robot's own cell is never a goal; under ``adjacent4_decimated`` it is taken out
        before the thinning, as the public code does
        (:func:`~darepro.sim.frontiers.without_cell`). A copy of the map's frontier layer
        when unreachable frontiers are forgotten during the plan.
        """
        m = plan.robot_map
        min_d = self.min_distance_cells
        if min_d <= 0.0 and not self.forget and not m.frontier[plan.robot]:
            return m.frontier
        out = without_cell(m.frontier, m.raw_frontier, plan.robot)
        if min_d > 0.0:
            near = plan.services.search.search(
                plan.robot,
                plan.passable,
                m.penalty,
                m.frontier,
                max_length=math.nextafter(min_d, -math.inf),
                connectivity=self.connectivity,
            )
            out.ravel()[near.targets_found] = False
        return out

    def forget_passes(self, plans: int) -> int:
        """How many times the unreachable frontiers are forgotten before plan ``plans``.

        Once a plan, twice before every :data:`FORGET_TWICE_EVERY`-th (the public code's
        main loop plans once more there, for its progress report; of that plan only its
        forgetting remains); never under ``keep``.
        """
        if not self.forget:
            return 0
        return 2 if plans % FORGET_TWICE_EVERY == 0 else 1

    def forget_unreachable(self, plan: PlanState, robot_map: RobotMap) -> bool:
        """Forget the frontier cells the robot's search cannot reach; False if none is reachable."""
        res = plan.breadth_first()
        if res.all_found:
            return res.n_targets > 0
        frontier = plan.frontier
        lost = frontier & ~res.reached(frontier)
        robot_map.forget(np.argwhere(lost))
        return len(res.targets_found) > 0


class PathMapRule:
    """The cells every planner's paths may use (``protocol.path_map``)."""

    name = ""
    cells = ""
    """What those cells are, in words (for the planner contract's errors)."""
    beyond_known = False
    """Whether paths may leave the known free cells (through cells predicted free)."""

    def passable(self, plan: PlanState) -> NDArray[np.bool_]:
        """Cells the robot's paths may use, shape (H, W), bool."""
        raise NotImplementedError


class KnownPaths(PathMapRule):
    """The paper protocol's: the known free cells."""

    name = "known"
    cells = "the known free cells"

    def passable(self, plan: PlanState) -> NDArray[np.bool_]:
        """Return the map's free layer."""
        return plan.robot_map.free


class PredictedPaths(PathMapRule):
    """The public code's: known and predicted free cells, for every planner."""

    name = "predicted"
    cells = "the known and predicted free cells"
    beyond_known = True

    def passable(self, plan: PlanState) -> NDArray[np.bool_]:
        """Known free cells plus those predicted free."""
        return plan.predicted_free()


class ExtentRule:
    """The cells the oracle predicts (``protocol.prediction_extent``)."""

    name = ""
    whole_grid = False
    """Whether every unknown cell is predicted (the window still bounds DA's R)."""

    def region(
        self, predictor: Predictor, robot: tuple[int, int], shape: tuple[int, int]
    ) -> Window:
        """Return the cells predicted at a planning step of a robot in cell ``robot``."""
        raise NotImplementedError


class WindowExtent(ExtentRule):
    """The paper protocol's: the local window around the robot."""

    name = "window"

    def region(
        self, predictor: Predictor, robot: tuple[int, int], shape: tuple[int, int]
    ) -> Window:
        """Return the local window."""
        return predictor.window(robot, shape)


class WholeGridExtent(ExtentRule):
    """The public code's: every unknown cell of the grid."""

    name = "all"
    whole_grid = True

    def region(
        self, predictor: Predictor, robot: tuple[int, int], shape: tuple[int, int]
    ) -> Window:
        """Return the whole grid."""
        return Window(0, shape[0], 0, shape[1])


class CandidatesRule:
    """The goals that DA, IG, IG-sqrt and TSP score (``protocol.candidates``)."""

    name = ""

    def implementation(
        self, fn: Callable[..., Any], variants: Mapping[str, Callable[..., Any]]
    ) -> Callable[..., Any]:
        """Return the planner function to run: ``fn``, or its variant for this rule."""
        return variants.get(self.name, fn)

    def also_reach(self, plan: PlanState, half: int) -> NDArray[np.bool_] | None:
        """Cells the plan's breadth-first search reaches besides the frontiers, if any.

        ``half``: the local window's half-width, cells. Asked only for a planner that
        searches the window (:attr:`~darepro.sim.planners.PlannerSpec.searches_window`).
        """
        return None


class WindowCandidates(CandidatesRule):
    """The paper protocol's: the local window's reachable frontiers, else the nearest one."""

    name = "window"


class NearestCandidates(CandidatesRule):
    """The public code's: the nearest frontiers by path (:mod:`.nearest_candidates`).

    The plan's breadth-first search also reaches every passable cell of the local window,
    distance advantage's set R.
    """

    name = "nearest"

    def also_reach(self, plan: PlanState, half: int) -> NDArray[np.bool_] | None:
        """Return the passable cells of the local window."""
        passable = plan.passable
        win = local_window(plan.robot, plan.robot_map.shape, half).slices()
        also = np.zeros_like(passable)
        also[win] = passable[win]
        return also


class IgRule:
    """IG's score of a gain and where its gain is measured (``ig_score``, ``ig_gain_at``).

    Parameters
    ----------
    score : str
        ``log_max1`` (the paper protocol: ``lambda ln max(G, 1) - d``) or ``log1p`` (the
        public code: ``lambda ln(1 + G) - d``).
    at_goal : bool
        False (the paper protocol): ``G`` is the union of the scans along the whole path;
        True (the public code): one scan at the goal.
    counts_changes : bool
        Whether the true gain is the number of cells one thin-ray scan at the goal would
        change in the robot's map (the public code's, under ray-traversal mapping with the
        gain at the goal), instead of the certified footprint's unknown cells.

    """

    def __init__(self, score: str, at_goal: bool, counts_changes: bool) -> None:
        self.score = score
        self.at_goal = at_goal
        self.counts_changes = counts_changes
        self.term: Callable[[NDArray[np.int64]], NDArray[np.float64]] = (
            _log1p if score == "log1p" else _log_max1
        )
        """``ln(1 + G)`` or ``ln max(G, 1)`` of gains ``G`` (cells)."""

    def tree(
        self,
        res: SearchTree,
        goals: NDArray[np.int64],
        stride: int,
        p: int,
        shape: tuple[int, int],
        index: NDArray[np.int64],
    ) -> TreeInRegion:
        """Return the tree of viewpoints whose scans make each goal's gain (:mod:`.gain`).

        Along the path: the search's tree of paths to the goals. At the goal: every goal
        its own branch below the source. ``index`` is a work array, all -1 (kept so).
        """
        if not self.at_goal:
            return tree_in_region(
                res.pred, res.n_orth, res.n_diag, res.source, goals, stride, p, shape, index
            )
        k = len(goals)
        return tree_region(
            np.concatenate([[res.source], goals]).astype(np.int64),
            np.concatenate([[-1], np.zeros(k, np.int64)]).astype(np.int64),
            np.concatenate([[False], np.ones(k, np.bool_)]),
            np.arange(1, k + 1, dtype=np.int64),
            np.concatenate([[0], np.ones(k, np.int64)]).astype(np.int64),
            stride,
            p,
            shape,
        )


def _log1p(gains: NDArray[np.int64]) -> NDArray[np.float64]:
    return np.asarray(np.log1p(gains), dtype=np.float64)  # (int64 in, float64 out)


def _log_max1(gains: NDArray[np.int64]) -> NDArray[np.float64]:
    return np.asarray(np.log(np.maximum(gains, 1)), dtype=np.float64)


__all__ = [
    "FORGET_TWICE_EVERY",
    "CandidatesRule",
    "ExtentRule",
    "FrontierRule",
    "IgRule",
    "KnownPaths",
    "NearestCandidates",
    "PathMapRule",
    "PlanState",
    "PredictedPaths",
    "WholeGridExtent",
    "WindowCandidates",
    "WindowExtent",
]
