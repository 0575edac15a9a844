"""The planner contract: what a planner sees (:class:`PlanningContext`) and returns.

A planner is a function ``plan(ctx) -> Decision | None`` (or ``plan(ctx, params)`` when it
has parameters). It chooses a reachable frontier cell as the next goal and returns the path
the robot will drive to it, or ``None`` when no reachable frontier is left, which ends the
episode. It must not modify the map; it should be deterministic (same context, same
decision). The episode checks every decision (:func:`check_decision`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from darepro.errors import DareproError
from darepro.grid import FREE, GridFrame

if TYPE_CHECKING:  # annotations only: importing this module imports no numba kernel
    from darepro.sim.breadth_first import BfsResult
    from darepro.sim.paths import PathSearch, SearchTree
    from darepro.sim.predictions import Window
    from darepro.sim.robot_map import RobotMap
    from darepro.sim.rules.build import PlanningRules
    from darepro.sim.services import EpisodeServices


QUEUE_OVERFLOW = (
    "queue_overflow: a breadth-first search held twice the grid's longer side of cells at "
    "once; the public code's ring queue overflows there (AssertionError), darepro goes on"
)


class PlannerContractError(DareproError):
    """A planner returned a decision that breaks the planner contract."""


@dataclass(frozen=True, eq=False)
class Decision:
    """A planner's choice.

    Parameters
    ----------
    goal : tuple of int
        The chosen frontier cell ``(row, col)``.
    path : ndarray of shape (K, 2), int64
        Cells from the robot's cell (first) to the goal (last), 8-connected, all known free.
    score : float
        The chosen goal's utility under the planner's rule (larger is better).
    candidates : ndarray of shape (M, 2), int64
        Frontier cells the planner scored (for recordings); may be empty.
    candidate_scores : ndarray of shape (M,), float64
        Their utilities, same rule as ``score``.
    fallback : bool
        True when the planner fell back to the nearest frontier outside its local window.
    info : dict
        Extra per-decision numbers worth logging (for example the goal's gain).
    window : tuple of int or None
        ``(r0, r1, c0, c1)``, half-open cell bounds of the local window the planner used.
    prediction : ndarray of shape (r1 - r0, c1 - c0), uint8, or None
        Over the window: ``FREE`` / ``OCCUPIED`` where a cell unknown to the robot was
        predicted, ``UNKNOWN`` elsewhere.
    event : str or None
        Set when the planner went on where the authors' public code raises (its name and
        why); the episode records it in ``result.json`` (``extra.events``).

    """

    goal: tuple[int, int]
    path: NDArray[np.int64]
    score: float
    candidates: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    candidate_scores: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0, np.float64))
    fallback: bool = False
    info: dict[str, float] = field(default_factory=dict)
    window: tuple[int, int, int, int] | None = None
    prediction: NDArray[np.uint8] | None = None
    event: str | None = None

    @property
    def path_length_cells(self) -> float:
        """Length of the path in cells (1 per orthogonal, sqrt(2) per diagonal step)."""
        if len(self.path) < 2:
            return 0.0
        d = np.abs(np.diff(self.path, axis=0)).sum(axis=1)
        return float(np.sum(np.where(d == 2, math.sqrt(2.0), 1.0)))


@dataclass(eq=False)
class PlanningContext:
    """Everything a planner may read at one planning step.

    Parameters
    ----------
    robot : tuple of int
        The robot's cell ``(row, col)``.
    robot_map : RobotMap
        The robot's map; read only.
    frame : GridFrame
    rules : PlanningRules
        The protocol's rules that planning depends on (:mod:`darepro.sim.rules.planning`):
        the robot's searches, the cells paths use, the frontiers, the prediction extent,
        the candidates and IG's score. A planner reads them through this context's methods
        (:meth:`search_from_robot`, :attr:`passable`, :attr:`frontier`); only the planners
        they are about read the candidates and IG rules themselves.
    services : EpisodeServices
        Episode-wide helpers: path search work arrays, the oracle predictor and its window,
        gain caches.
    step : int
        Number of moves made so far.
    searches_window : bool
        The planner's :attr:`~darepro.sim.planners.PlannerSpec.searches_window`.
    events : list of str
        Where this plan went on although the public code raises (the episode records them).

    """

    robot: tuple[int, int]
    robot_map: RobotMap
    frame: GridFrame
    rules: PlanningRules
    services: EpisodeServices
    step: int
    searches_window: bool = False
    events: list[str] = field(default_factory=list)
    _cache: dict[Any, Any] = field(default_factory=dict)

    def fresh(self) -> PlanningContext:
        """Return the same planning step without what this context has computed and cached."""
        return dataclasses.replace(self, events=[], _cache={})

    @property
    def search(self) -> PathSearch:
        """The shared Dijkstra work arrays."""
        return self.services.search

    @property
    def window_half(self) -> int:
        """Half-width of the local window, cells (``prediction.window_m``)."""
        return self.services.predictor.half

    def local_window(self, grow: int = 0) -> Window:
        """Return the local window around the robot (grown by ``grow`` cells), clipped."""
        return self.services.predictor.window(self.robot, self.robot_map.shape, grow)

    @property
    def passable(self) -> NDArray[np.bool_]:
        """Cells the robot's paths may use (the path-map rule).

        Known free cells (the paper protocol), or known and predicted free cells
        (``protocol.path_map = "predicted"``, for every planner).
        """
        out = self._cache.get("passable")
        if out is None:
            out = self._cache["passable"] = self.rules.paths.passable(self)
        return out

    def predicted_free(self) -> NDArray[np.bool_]:
        """Known free cells plus the cells predicted free in the prediction extent, full grid."""
        out = self._cache.get("predicted_free")
        if out is None:
            m = self.robot_map
            region = self.rules.extent.region(self.services.predictor, self.robot, m.shape)
            out = self.services.predictor.free_cells(m.grid, m.free, region)
            self._cache["predicted_free"] = out
        return out

    @property
    def frontier(self) -> NDArray[np.bool_]:
        """Frontier cells the planners may choose as goals (the frontier rule).

        All frontier cells in the paper protocol but the robot's own (a frontier off a cell
        centre, under line-of-sight motion, or under ray-traversal mapping);
        ``protocol.frontier_min_distance_cells`` drops those nearer than that (path length
        from the robot). A snapshot of the map's frontier layer when unreachable frontiers
        are forgotten during the plan
        (:meth:`~darepro.sim.rules.planning.FrontierRule.goals`).
        """
        out = self._cache.get("frontier")
        if out is None:
            out = self._cache["frontier"] = self.rules.frontiers.goals(self)
        return out

    def breadth_first(self) -> BfsResult:
        """Return the robot's breadth-first search of this plan.

        From the robot over :attr:`passable` cells (steps of the search rule's
        connectivity), until every cell of :attr:`frontier` is reached, and, under the
        public code's candidates for a planner that :attr:`searches_window`, every passable
        cell of the local window too (distance advantage's set R). Computed once a plan: it
        is the public code's search of the plan (``protocol.ties = "public"``), and with
        any other ties it tells which cells are reachable. A search whose queue would
        overflow the public code's adds to :attr:`events`.
        """
        out: BfsResult | None = self._cache.get("bfs")
        if out is None:
            bf = self.services.breadth_first
            bf.set_passable(self.passable)
            rules = self.rules
            also = None
            if self.searches_window:
                also = rules.candidates.also_reach(self, self.window_half)
            out = bf.search(self.robot, self.frontier, rules.search.connectivity, also)
            if rules.search.overflows(out.peak_queue, bf.shape):
                self.events.append(QUEUE_OVERFLOW)
            self._cache["bfs"] = out
        return out

    def search_from_robot(
        self,
        targets: NDArray[np.bool_] | None = None,
        stop_after: int = 0,
        max_length: float = math.inf,
        stop_mask: NDArray[np.bool_] | None = None,
        region: tuple[int, int, int, int] | None = None,
        keep: bool = False,
    ) -> SearchTree:
        """Shortest paths from the robot through :attr:`passable` cells, by the search rule.

        Dijkstra with the wall penalty's ties (:mod:`~darepro.sim.paths`, the paper
        protocol), or the public code's breadth-first search
        (:mod:`~darepro.sim.breadth_first`, which reaches every target: ``stop_after``,
        ``max_length`` and ``stop_mask`` do not apply to it). Either way a
        :class:`~darepro.sim.paths.SearchTree`.

        Parameters
        ----------
        targets : ndarray of shape (H, W), bool, optional
            Defaults to the frontier cells.
        stop_after : int
            Stop once this many cells of ``stop_mask`` (default: the targets) are settled
            (0: settle everything reachable).
        max_length : float
            Do not settle cells farther than this, cells.
        stop_mask : ndarray of shape (H, W), bool, optional
            Cells counted for ``stop_after``.
        region : tuple of int, optional
            ``(r0, r1, c0, c1)`` the search may not leave.
        keep : bool
            Return a result that stays valid through the plan's later searches (the search's
            work arrays copied where they are shared, :meth:`SearchTree.detached`).

        """
        return self.rules.search.from_robot(
            self, targets, stop_after, max_length, stop_mask, region, keep
        )

    def decision_to(
        self,
        result: SearchTree,
        goal_flat: int,
        score: float,
        candidates: NDArray[np.int64] | None = None,
        candidate_scores: NDArray[np.float64] | None = None,
        fallback: bool = False,
        info: dict[str, float] | None = None,
        window: tuple[int, int, int, int] | None = None,
        prediction: NDArray[np.uint8] | None = None,
        event: str | None = None,
    ) -> Decision:
        """Build the :class:`Decision` for settled cell ``goal_flat`` of ``result``."""
        w = self.frame.shape[1]
        return Decision(
            goal=(int(goal_flat // w), int(goal_flat % w)),
            path=result.path_to(int(goal_flat)),
            score=float(score),
            candidates=candidates if candidates is not None else np.zeros((0, 2), np.int64),
            candidate_scores=(
                candidate_scores if candidate_scores is not None else np.zeros(0, np.float64)
            ),
            fallback=fallback,
            info=dict(info or {}),
            window=window,
            prediction=prediction,
            event=event,
        )


def check_nothing_reachable(ctx: PlanningContext, where: str) -> None:
    """Raise :class:`PlannerContractError` if a frontier is reachable (a planner returned None).

    ``where`` opens the message (``planner 'x' at step 12``).
    """
    res = ctx.search_from_robot(stop_after=1)
    if len(res.targets_found):
        cell = divmod(int(res.targets_found[0]), ctx.frame.shape[1])
        raise PlannerContractError(
            f"{where}: returned None while frontier {cell} is reachable; expected "
            "None only when no frontier is reachable"
        )


def check_decision(decision: Decision, ctx: PlanningContext, planner: str) -> None:
    """Raise :class:`PlannerContractError` unless ``decision`` obeys the contract.

    The goal must be a frontier cell; the path must start at the robot, end at the goal,
    take 8-connected steps and stay on known free cells.
    """
    path = np.asarray(decision.path)
    m = ctx.robot_map
    if path.ndim != 2 or path.shape[1] != 2 or len(path) < 2:
        raise PlannerContractError(
            f"planner {planner!r}: path must be a (K >= 2, 2) array of cells, "
            f"got shape {path.shape}"
        )
    if tuple(int(v) for v in path[0]) != tuple(ctx.robot):
        raise PlannerContractError(
            f"planner {planner!r}: path starts at {tuple(path[0])}, not at the robot {ctx.robot}"
        )
    if tuple(int(v) for v in path[-1]) != tuple(decision.goal):
        raise PlannerContractError(
            f"planner {planner!r}: path ends at {tuple(path[-1])}, not at the goal {decision.goal}"
        )
    g = decision.goal
    if not (0 <= g[0] < m.shape[0] and 0 <= g[1] < m.shape[1]) or not ctx.frontier[g]:
        raise PlannerContractError(f"planner {planner!r}: goal {g} is not a frontier cell")
    steps = np.abs(np.diff(path, axis=0))
    if np.any(steps.max(axis=1) != 1):
        raise PlannerContractError(f"planner {planner!r}: path is not 8-connected")
    inside = (
        (path[:, 0] >= 0)
        & (path[:, 0] < m.shape[0])
        & (path[:, 1] >= 0)
        & (path[:, 1] < m.shape[1])
    )
    # The robot's own cell (path[0]) is where it stands: under the ray-traversal mapping
    # rule a wall inside it can make it occupied, and the robot may still leave it.
    ahead = path[1:]
    if not inside.all():
        raise PlannerContractError(f"planner {planner!r}: path leaves the known free cells")
    paths = ctx.rules.paths
    if np.any(m.grid[ahead[:, 0], ahead[:, 1]] != FREE) and (
        not paths.beyond_known or not ctx.passable[ahead[:, 0], ahead[:, 1]].all()
    ):
        raise PlannerContractError(f"planner {planner!r}: path leaves {paths.cells}")
    if ctx.rules.search.connectivity == 4 and np.any(steps.sum(axis=1) != 1):
        raise PlannerContractError(f"planner {planner!r}: path is not 4-connected")
