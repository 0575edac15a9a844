"""The exploration episode loop (paper, Section V-B).

The robot starts in a free interior cell, which it knows to be free because it stands in
it, and scans. Then, repeatedly: the planner chooses a frontier and the path to it; the
robot follows the path one cell per step and scans after every step; it abandons the path
when it reaches the goal, when a scan turns any unknown cell known, or when the goal stops
being a frontier; then it plans again. Localisation is perfect and the robot is a holonomic
point. The episode ends when the planner finds no reachable frontier (termination
``no_reachable_frontier``) or when the step budget runs out (``budget_exhausted``).

The loop produces one :class:`StepRecord` per scan; observers (progress bar, recorder,
result writer) read them, and nothing here knows about them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from darepro.config import EpisodeConfig
from darepro.grid import FREE, UNKNOWN
from darepro.sim.lidar import Scan, first_ray_angle, scan
from darepro.sim.mapping import footprint
from darepro.sim.paths import PathSearch
from darepro.sim.planners import (
    Decision,
    PlanningContext,
    check_decision,
    get_planner,
    resolve_planner_config,
)
from darepro.sim.robot_map import MapUpdate, RobotMap
from darepro.sim.services import EpisodeServices
from darepro.world.truth import World

TERMINATIONS = ("no_reachable_frontier", "budget_exhausted")
PHASES = ("sensing", "mapping", "planning")


@dataclass(frozen=True, eq=False)
class StepRecord:
    """The state after one scan.

    Parameters
    ----------
    step : int
        Moves made so far (0 for the scan at the start).
    cell : tuple of int
        The robot's cell.
    xy : ndarray of shape (2,)
        The robot's position, metres.
    distance_m : float
        Distance travelled so far, metres.
    coverage_m2 : float
        Known interior area, square metres.
    frontier_cells : int
        Number of frontier cells.
    scan : Scan
        The scan taken at this step.
    update : MapUpdate
        What the scan changed.
    decision : Decision or None
        The plan made at this step, if the robot planned here.
    planning_s : float
        Time spent planning at this step, seconds (0 if it did not plan).
    robot_map : RobotMap
        The map after this step. Shared, not copied: read it during the callback only.
    termination : str or None
        Set on the last record.

    """

    step: int
    cell: tuple[int, int]
    xy: NDArray[np.float64]
    distance_m: float
    coverage_m2: float
    frontier_cells: int
    scan: Scan
    update: MapUpdate
    decision: Decision | None
    planning_s: float
    robot_map: RobotMap
    termination: str | None = None


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    """Outcome and metrics of one episode.

    Parameters
    ----------
    d_T_m : float
        Euclidean length of the executed path, metres.
    steps : int
        Moves made.
    plans : int
        Planning calls that returned a goal.
    termination : str
        One of :data:`TERMINATIONS`.
    trajectory : ndarray of shape (steps + 1, 2), int64
        Cells visited, from the start.
    distance_m, coverage_m2, frontier_cells : ndarray of shape (steps + 1,)
        The curves c(d) and f(d): distance travelled, known interior area (m2) and number of
        frontier cells after each scan.
    timings_s : dict
        Seconds spent per phase (:data:`PHASES`) and in total.
    known_interior_fraction : float
        Fraction of the start's free interior component known at the end.
    fallbacks : int
        Plans that fell back to the nearest frontier outside the local window.

    """

    d_T_m: float
    steps: int
    plans: int
    termination: str
    trajectory: NDArray[np.int64]
    distance_m: NDArray[np.float64]
    coverage_m2: NDArray[np.float64]
    frontier_cells: NDArray[np.int64]
    timings_s: dict[str, float]
    known_interior_fraction: float
    fallbacks: int = 0
    extra: dict[str, Any] = field(default_factory=dict)


class Episode:
    """One exploration run of a planner in a world from a start cell.

    Parameters
    ----------
    world : World
        The true environment.
    start : tuple of int
        Start cell ``(row, col)``; must be interior.
    config : EpisodeConfig
    prediction_world : World, optional
        Environment the map predictions come from; the true one by default. Must share the
        true world's frame.

    Run it by iterating :meth:`run`; afterwards :attr:`result` holds the outcome.

    """

    def __init__(
        self,
        world: World,
        start: tuple[int, int],
        config: EpisodeConfig,
        prediction_world: World | None = None,
    ) -> None:
        self.world = world
        self.start = world.check_start(start)
        self.config = config = resolve_planner_config(config)
        spec = get_planner(config.planner.name)
        self.planner_name = spec.name
        self._plan = spec.bind(config.planner.params)
        pw = prediction_world if prediction_world is not None else world
        if pw.frame != world.frame:
            raise ValueError("the prediction environment must share the true environment's frame")
        self.theta0 = first_ray_angle(config.seed)
        self.services = EpisodeServices(
            world=world,
            prediction_world=pw,
            config=config,
            theta0=self.theta0,
            search=PathSearch(world.frame.shape),
        )
        self.result: EpisodeResult | None = None

    def run(self) -> Iterator[StepRecord]:
        """Run the episode, yielding a :class:`StepRecord` after every scan.

        When the iterator is exhausted, :attr:`result` holds the :class:`EpisodeResult`.
        """
        world, cfg = self.world, self.config
        frame = world.frame
        cell_m = frame.cell_size
        interior = world.interior
        robot_map = RobotMap(frame.shape, cfg.path.clearance_cap_cells)
        timings = dict.fromkeys(PHASES, 0.0)
        t_begin = time.perf_counter()

        cell = self.start
        robot_map.mark_free(cell)
        known_interior = 1 if interior[cell] else 0
        distance = 0.0
        steps = plans = fallbacks = 0
        traj = [cell]
        dist_curve = [0.0]
        cov_curve: list[float] = []
        fr_curve: list[int] = []

        def sense(at: tuple[int, int]) -> tuple[Scan, MapUpdate]:
            nonlocal known_interior
            t0 = time.perf_counter()
            xy = frame.center_of(at)
            sc = scan(world.index, xy, self.theta0, cfg.sensor)
            t1 = time.perf_counter()
            fp = footprint(sc, frame, robot_map.grid)
            upd = robot_map.observe(fp, at)
            for cells in (upd.new_free, upd.new_occupied):
                if len(cells):
                    known_interior += int(interior[cells[:, 0], cells[:, 1]].sum())
            t2 = time.perf_counter()
            timings["sensing"] += t1 - t0
            timings["mapping"] += t2 - t1
            return sc, upd

        def plan(at: tuple[int, int]) -> tuple[Decision | None, float]:
            t0 = time.perf_counter()
            ctx = PlanningContext(at, robot_map, frame, cfg, self.services, steps)
            decision = self._plan(ctx)
            if decision is not None:
                check_decision(decision, ctx, self.planner_name)
            dt = time.perf_counter() - t0
            timings["planning"] += dt
            return decision, dt

        sc, upd = sense(cell)
        termination: str | None = None
        need_plan = True
        goal = cell
        path: list[tuple[int, int]] = []
        while True:
            decision: Decision | None = None
            plan_s = 0.0
            if need_plan:
                decision, plan_s = plan(cell)
                if decision is None:
                    termination = "no_reachable_frontier"
                else:
                    plans += 1
                    fallbacks += int(decision.fallback)
                    goal = decision.goal
                    path = [(int(r), int(c)) for r, c in decision.path[:0:-1]]  # reversed
            if termination is None and steps >= cfg.max_steps:
                termination = "budget_exhausted"
            cov_curve.append(known_interior * frame.cell_area)
            fr_curve.append(robot_map.n_frontier)
            yield StepRecord(
                step=steps,
                cell=cell,
                xy=sc.origin_xy,  # the scan is taken from this cell's centre
                distance_m=distance,
                coverage_m2=cov_curve[-1],
                frontier_cells=fr_curve[-1],
                scan=sc,
                update=upd,
                decision=decision,
                planning_s=plan_s,
                robot_map=robot_map,
                termination=termination,
            )
            if termination is not None:
                break
            nxt = path.pop()
            diag = nxt[0] != cell[0] and nxt[1] != cell[1]
            distance += cell_m * (math.sqrt(2.0) if diag else 1.0)
            cell = nxt
            steps += 1
            traj.append(cell)
            dist_curve.append(distance)
            sc, upd = sense(cell)
            need_plan = cell == goal or upd.n_new_known > 0 or not robot_map.frontier[goal]

        timings["total"] = time.perf_counter() - t_begin
        self.result = EpisodeResult(
            d_T_m=distance,
            steps=steps,
            plans=plans,
            termination=termination,
            trajectory=np.array(traj, dtype=np.int64),
            distance_m=np.array(dist_curve, dtype=np.float64),
            coverage_m2=np.array(cov_curve, dtype=np.float64),
            frontier_cells=np.array(fr_curve, dtype=np.int64),
            timings_s=timings,
            known_interior_fraction=_known_fraction(world, self.start, robot_map.grid),
            fallbacks=fallbacks,
        )


def _known_fraction(world: World, start: tuple[int, int], grid: NDArray[np.uint8]) -> float:
    """Fraction of the start's interior component (8-connected) that the map knows."""
    from skimage.measure import label

    labels = label(world.interior, connectivity=2)
    comp = labels == labels[start]
    return float(np.count_nonzero(comp & (grid != UNKNOWN))) / float(np.count_nonzero(comp))


def run_episode(
    world: World,
    start: tuple[int, int],
    config: EpisodeConfig,
    prediction_world: World | None = None,
    observers: Iterable[Callable[[StepRecord], None]] = (),
) -> EpisodeResult:
    """Run one episode to the end, passing every :class:`StepRecord` to ``observers``."""
    ep = Episode(world, start, config, prediction_world)
    obs = list(observers)
    for record in ep.run():
        for o in obs:
            o(record)
    assert ep.result is not None
    return ep.result


__all__ = [
    "FREE",
    "PHASES",
    "TERMINATIONS",
    "Episode",
    "EpisodeResult",
    "StepRecord",
    "run_episode",
]
