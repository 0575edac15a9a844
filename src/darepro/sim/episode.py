"""The exploration episode loop (paper, Section V-B).

The robot starts in a free interior cell, which it knows to be free because it stands in
it, and scans. Then, repeatedly: the planner chooses a frontier and the path to it; the
robot follows the path one cell per step and scans after every step; it abandons the path
when it reaches the goal, when a scan turns any unknown cell known, or when the goal stops
being a frontier; then it plans again. Localisation is perfect and the robot is a holonomic
point. The episode ends when the planner finds no reachable frontier (termination
``no_reachable_frontier``) or when the step budget runs out (``budget_exhausted``).

The loop asks the episode's rules (:mod:`darepro.sim.rules`, built once from the
configuration) how to do each of these: the mapping rule's *mapper* scans and writes into
the map, the motion rule's *driver* says where the robot plans from, moves and when it
replans, the frontier rule whether unreachable frontiers are forgotten before a plan.
Under the public code's rules (``protocols/public_code.yaml``) the same loop then runs
line-of-sight motion (:mod:`darepro.sim.motion`: the robot anywhere in the plane,
waypoints, a replan at the first scan that changes any cell), ray-traversal mapping
(:mod:`darepro.sim.ray_mapping`) and frontiers the robot's search cannot reach forgotten at
each plan. Where the public code raises, the episode goes on and records the event
(:attr:`Episode.events`, ``result.json``'s ``extra.events``).

The loop produces one :class:`StepRecord` per scan; observers (progress bar, recorder,
result writer) read them, and nothing here knows about them.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.config import EpisodeConfig, PlannerConfig
from darepro.grid import FREE, UNKNOWN
from darepro.sim.breadth_first import BreadthFirst
from darepro.sim.lidar import Scan
from darepro.sim.paths import PathSearch
from darepro.sim.planners import PlannerSpec, get_planner, resolve_planner_config
from darepro.sim.planners.base import Decision, PlanningContext, check_decision
from darepro.sim.predictions import Predictor, window_half_cells
from darepro.sim.robot_map import MapUpdate, RobotMap
from darepro.sim.rules.build import Rules, build_rules
from darepro.sim.services import EpisodeServices
from darepro.world.truth import World

TERMINATIONS = ("no_reachable_frontier", "budget_exhausted")
EXPLORED_THRESHOLD = 0.99
"""An episode whose map knows less than this fraction of the start's interior component, or
of the whole interior, did not explore the map (a gap the grid closes, a sealed pocket): the
CLI warns and the tables flag it."""
PHASES = ("sensing", "mapping", "planning")
PlanFunction = Callable[[PlanningContext], "Decision | None"]
"""A planner with its parameters bound: ``plan(ctx) -> Decision | None``."""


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
    known_whole_interior_fraction : float
        Fraction of the whole interior (every component, reachable or not) known at the end.

    Notes
    -----
    An episode that ends with less than :data:`EXPLORED_THRESHOLD` of either fraction known
    did not explore the map; :attr:`explored` is False for it.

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
    known_whole_interior_fraction: float = math.nan

    @property
    def explored(self) -> bool:
        """Whether both known fractions reach :data:`EXPLORED_THRESHOLD`."""
        return is_explored(self.known_interior_fraction, self.known_whole_interior_fraction)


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
    rules : Rules, optional
        The protocol's rules (:func:`~darepro.sim.rules.build_rules` of ``config`` by
        default; :class:`darepro.sim.setup.Setup` builds them once for its worlds).
    planner : PlannerSpec, optional
        The planner to run, with ``config.planner.params`` (default: the registered planner
        ``config.planner.name``; the contract checks run unregistered functions).
    around : callable, optional
        Wraps the planner once bound: ``around(plan)`` is called at every plan instead
        (the contract checks, :func:`darepro.api.check_planner`).

    Notes
    -----
    Run it by iterating :meth:`run`; afterwards :attr:`result` holds the outcome.

    """

    def __init__(
        self,
        world: World,
        start: tuple[int, int],
        config: EpisodeConfig,
        prediction_world: World | None = None,
        rules: Rules | None = None,
        planner: PlannerSpec | None = None,
        around: Callable[[PlanFunction], PlanFunction] | None = None,
    ) -> None:
        self.world = world
        self.start = world.check_start(start)
        if planner is None:
            config = resolve_planner_config(config)
            planner = get_planner(config.planner.name)
        else:
            params = planner.params(config.planner.params)
            config = dataclasses.replace(config, planner=PlannerConfig(planner.name, params))
        self.config = config
        self.rules = rules = rules if rules is not None else build_rules(config)
        self.planner_name = planner.name
        plan = planner.bind(config.planner.params, rules.planning.candidates)
        self._plan = around(plan) if around is not None else plan
        self._searches_window = planner.searches_window
        pw = prediction_world if prediction_world is not None else world
        if pw.frame != world.frame:
            raise ValueError("the prediction environment must share the true environment's frame")
        self.theta0 = rules.rays.first_angle(config.seed)
        frame = world.frame
        rays = None
        if rules.needs_ray_sensor:
            rays = rules.rays.sensor(world, config.sensor.max_range_m, self.theta0)
        cell = frame.cell_size
        self.services = EpisodeServices(
            world=world,
            prediction_world=pw,
            predictor=Predictor(
                pw.not_predicted_free,
                window_half_cells(config.prediction.window_m, cell),
                config.prediction.c_p_cells,
            ),
            search_margin=int(math.ceil(config.path.local_margin_m / cell)),
            sensor=config.sensor,
            theta0=self.theta0,
            search=PathSearch(frame.shape),
            breadth_first=BreadthFirst(frame.shape),
            breadth_work=BreadthFirst(frame.shape),
            rays=rays,
        )
        self.result: EpisodeResult | None = None
        self.events: list[dict[str, Any]] = []
        """Where the episode went on although the authors' public code raises, as it runs."""

    def planning_context(
        self, robot: tuple[int, int], robot_map: RobotMap, step: int
    ) -> PlanningContext:
        """Return what the planner sees when it plans from cell ``robot`` at ``step``."""
        return PlanningContext(
            robot,
            robot_map,
            self.world.frame,
            self.rules.planning,
            self.services,
            step,
            self._searches_window,
        )

    def run(self) -> Iterator[StepRecord]:
        """Run the episode, yielding a :class:`StepRecord` after every scan.

        When the iterator is exhausted, :attr:`result` holds the :class:`EpisodeResult`.
        """
        world, cfg, rules = self.world, self.config, self.rules
        frame = world.frame
        interior = world.interior
        frontiers = rules.planning.frontiers
        robot_map = RobotMap(
            frame.shape,
            cfg.path.clearance_cap_cells,
            frontiers.shape,
            mark_unobservable=rules.unobservable.marks,
        )
        sensor = self.services.rays
        mapper = rules.mapping.mapper(world, cfg.sensor, self.theta0, sensor, rules.motion)
        drive = rules.motion.driver(frame, sensor)
        checks_moves = sensor is not None
        blocked_moves = 0
        events = self.events
        timings = dict.fromkeys(PHASES, 0.0)
        t_begin = time.perf_counter()

        cell = self.start
        known_interior = mapper.start(robot_map, cell, interior)
        distance = 0.0
        steps = plans = fallbacks = 0
        traj = [cell]
        dist_curve = [0.0]
        cov_curve: list[float] = []
        fr_curve: list[int] = []

        observe = mapper.observe

        def _record(happened: list[str], step: int, plan: int) -> None:
            for what in happened:
                events.append({"event": what, "step": step, "plan": plan})

        def plan(at: tuple[int, int]) -> tuple[Decision | None, float]:
            """Plan from cell ``at``: None when no reachable frontier is left."""
            t0 = time.perf_counter()
            decision: Decision | None = None
            ctx = self.planning_context(at, robot_map, steps)
            alive = True
            for again in range(frontiers.forget_passes(plans)):
                if again:  # of the public code's extra plan only its forgetting remains
                    _record(ctx.events, steps, plans)
                    ctx = self.planning_context(at, robot_map, steps)
                alive = alive and frontiers.forget_unreachable(ctx, robot_map)
            if alive:
                decision = self._plan(ctx)
                if decision is not None and not _plainly_valid(decision, ctx):
                    check_decision(decision, ctx, self.planner_name)
                if decision is not None and decision.event is not None:
                    ctx.events.append(decision.event)
            _record(ctx.events, steps, plans)
            dt = time.perf_counter() - t0
            timings["planning"] += dt
            return decision, dt

        pos: tuple[float, float] = (float(cell[1]), float(cell[0]))
        sc, upd, n_inside = observe(robot_map, cell, pos, interior, timings)
        known_interior += n_inside
        termination: str | None = None
        need_plan = True
        goal = cell
        while True:
            decision: Decision | None = None
            plan_s = 0.0
            if need_plan:
                source = drive.source(robot_map.grid, pos, cell)
                if source is None:
                    _record([NO_FREE_CELL_IN_SIGHT], steps, plans)
                    source = cell
                decision, plan_s = plan(source)
                if decision is None:
                    termination = "no_reachable_frontier"
                else:
                    plans += 1
                    fallbacks += int(decision.fallback)
                    goal = decision.goal
                    drive.follow(pos, decision.path)
            if termination is None and steps >= cfg.max_steps:
                termination = "budget_exhausted"
            cov_curve.append(known_interior * frame.cell_area)
            fr_curve.append(robot_map.n_frontier)
            yield StepRecord(
                step=steps,
                cell=cell,
                xy=sc.origin_xy,  # the scan is taken from here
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
            pos, cell, leg_m, blocked = drive.advance(pos, cell)
            if blocked:
                blocked_moves += 1
                events.append(_blocked(steps, plans, distance))
            distance += leg_m
            steps += 1
            traj.append(cell)
            dist_curve.append(distance)
            sc, upd, n_inside = observe(robot_map, cell, pos, interior, timings)
            known_interior += n_inside
            need_plan = drive.replan(cell, goal, upd, robot_map.frontier)

        timings["total"] = time.perf_counter() - t_begin
        extra: dict[str, Any] = {}
        if checks_moves:
            extra["blocked_moves"] = blocked_moves
        if events:
            extra["events"] = events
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
            extra=extra,
            known_whole_interior_fraction=float(
                np.count_nonzero(interior & (robot_map.grid != UNKNOWN))
            )
            / float(np.count_nonzero(interior)),
        )


NO_FREE_CELL_IN_SIGHT = (
    "no_free_cell_in_sight: no known free cell in sight within 5 cells; the public code "
    "raises (ValueError: no line-of-sight neighbor found), darepro plans from the robot's cell"
)
MOVE_THROUGH_WALL = (
    "move_through_wall: a waypoint out of straight-line sight; the public code raises "
    "(ValueError: move is a bonk), darepro makes the move"
)


def _blocked(step: int, plans: int, distance_m: float) -> dict[str, Any]:
    """Return the event of a move through a wall at ``step``, during plan ``plans - 1``."""
    return {"event": MOVE_THROUGH_WALL, "step": step, "plan": plans - 1, "distance_m": distance_m}


def _plainly_valid(decision: Decision, ctx: PlanningContext) -> bool:
    """Whether a decision passes :func:`check_decision` on its strictest branch, compiled.

    True only if the goal is a frontier and the path an int64 ``(K >= 2, 2)`` array from the
    robot to the goal with 8-connected (4-connected under that protocol) steps on known
    free cells: then :func:`check_decision` would pass. Otherwise it runs and decides.
    """
    path = decision.path
    if not isinstance(path, np.ndarray) or path.dtype != np.int64 or path.ndim != 2:
        return False
    if path.shape[1] != 2 or path.shape[0] < 2:
        return False
    m = ctx.robot_map
    return bool(
        _path_check_kernel(
            path,
            m.grid,
            ctx.frontier,
            int(ctx.robot[0]),
            int(ctx.robot[1]),
            int(decision.goal[0]),
            int(decision.goal[1]),
            ctx.rules.search.connectivity == 4,
        )
    )


@numba.njit(cache=True)
def _path_check_kernel(
    path: NDArray[np.int64],
    grid: NDArray[np.uint8],
    frontier: NDArray[np.bool_],
    r: int,
    c: int,
    gr: int,
    gc: int,
    four: bool,
) -> bool:  # pragma: no cover - compiled
    h, w = grid.shape
    k = path.shape[0]
    if path[0, 0] != r or path[0, 1] != c or path[k - 1, 0] != gr or path[k - 1, 1] != gc:
        return False
    if not (0 <= gr < h and 0 <= gc < w) or not frontier[gr, gc]:
        return False
    for i in range(k):
        pr = path[i, 0]
        pc = path[i, 1]
        if pr < 0 or pr >= h or pc < 0 or pc >= w:
            return False
        if i == 0:
            continue
        if grid[pr, pc] != FREE:
            return False
        dr = abs(pr - path[i - 1, 0])
        dc = abs(pc - path[i - 1, 1])
        if max(dr, dc) != 1 or (four and dr + dc != 1):
            return False
    return True


def _known_fraction(world: World, start: tuple[int, int], grid: NDArray[np.uint8]) -> float:
    """Fraction of the start's interior component (8-connected) that the map knows."""
    from skimage.measure import label

    labels = label(world.interior, connectivity=2)
    comp = labels == labels[start]
    return float(np.count_nonzero(comp & (grid != UNKNOWN))) / float(np.count_nonzero(comp))


def is_explored(component_fraction: float, interior_fraction: float) -> bool:
    """Whether both known fractions reach :data:`EXPLORED_THRESHOLD` (NaN counts as not).

    >>> is_explored(1.0, 0.995), is_explored(1.0, 0.5)
    (True, False)
    """
    return bool(
        component_fraction >= EXPLORED_THRESHOLD and interior_fraction >= EXPLORED_THRESHOLD
    )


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
    "EXPLORED_THRESHOLD",
    "FREE",
    "PHASES",
    "TERMINATIONS",
    "Episode",
    "EpisodeResult",
    "StepRecord",
    "run_episode",
]
