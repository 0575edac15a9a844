"""The driving rules: the robot's searches, and how it follows the path it planned.

* :class:`SearchRule` (``protocol.connectivity``, ``protocol.ties``): Dijkstra with the
  wall penalty's ties (:mod:`darepro.sim.paths`, the paper protocol; 8- or 4-connected), or
  the public code's breadth-first search (:mod:`darepro.sim.breadth_first`).
* :class:`MotionRule` (``protocol.motion``): one cell per step, scanning at every cell
  centre (the paper protocol), or the public code's line-of-sight motion
  (:mod:`darepro.sim.motion`). A motion rule makes the episode's *driver*, which holds the
  route being driven.
"""

from __future__ import annotations

import math
from collections import deque
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from darepro.grid import GridFrame
from darepro.sim.breadth_first import BfsResult, queue_limit
from darepro.sim.motion import cell_at, nearest_free_in_sight, refine, waypoints
from darepro.sim.paths import SearchTree
from darepro.sim.rays import RaySensor
from darepro.sim.robot_map import MapUpdate, RobotMap

if TYPE_CHECKING:
    from darepro.sim.services import EpisodeServices

Point = tuple[float, float]
Cell = tuple[int, int]


class Plan(Protocol):
    """What a search rule reads of a planning step (a planning context)."""

    robot: Cell
    robot_map: RobotMap
    services: EpisodeServices

    @property
    def passable(self) -> NDArray[np.bool_]:
        """Cells the robot's paths may use."""

    @property
    def frontier(self) -> NDArray[np.bool_]:
        """Frontier cells that may be goals."""

    def breadth_first(self) -> BfsResult:
        """Return the plan's breadth-first search from the robot."""


class SearchRule:
    """How the robot's paths are searched, and how ties between them are broken.

    Attributes
    ----------
    connectivity : int
        8 (steps 1 and sqrt 2) or 4 (unit steps).
    ring_queue : bool
        Whether a search that holds twice the grid's longer side of cells at once is where
        the public code's ring queue overflows (an event, :data:`QUEUE_OVERFLOW`).

    """

    name = ""
    ring_queue = False
    breadth_first = False
    """Whether the paths are the public code's breadth-first ones, steps counted as it does."""

    def __init__(self, connectivity: int) -> None:
        self.connectivity = connectivity

    def from_robot(
        self,
        plan: Plan,
        targets: NDArray[np.bool_] | None,
        stop_after: int,
        max_length: float,
        stop_mask: NDArray[np.bool_] | None,
        region: tuple[int, int, int, int] | None,
        keep: bool,
    ) -> SearchTree:
        """Return the paths from the robot (:meth:`PlanningContext.search_from_robot`)."""
        raise NotImplementedError

    def overflows(self, peak_queue: int, shape: tuple[int, int]) -> bool:
        """Whether a search whose queue held ``peak_queue`` cells overflows the public code's."""
        return self.ring_queue and peak_queue >= queue_limit(shape)


class WallPenaltySearch(SearchRule):
    """The paper protocol's: Dijkstra; equal lengths go to the path farther from walls."""

    name = "wall_penalty"

    def from_robot(
        self,
        plan: Plan,
        targets: NDArray[np.bool_] | None,
        stop_after: int,
        max_length: float,
        stop_mask: NDArray[np.bool_] | None,
        region: tuple[int, int, int, int] | None,
        keep: bool,
    ) -> SearchTree:
        """Search once (:class:`~darepro.sim.paths.PathSearch`) over the passable cells."""
        res = plan.services.search.search(
            plan.robot,
            plan.passable,
            plan.robot_map.penalty,
            plan.frontier if targets is None else targets,
            stop_after=stop_after,
            max_length=max_length,
            stop_mask=stop_mask,
            region=region,
            connectivity=self.connectivity,
        )
        return res.detached() if keep else res


class PublicBreadthFirst(SearchRule):
    """The public code's: breadth-first search with unit steps, its parents and its goal order.

    Every target is searched (``stop_after``, ``max_length`` and ``stop_mask`` do not
    apply). Without targets or region it is the plan's own search from the robot
    (:meth:`PlanningContext.breadth_first`), which no later search of the plan overwrites.
    """

    name = "public"
    ring_queue = True
    breadth_first = True

    def __init__(self) -> None:
        super().__init__(4)

    def from_robot(
        self,
        plan: Plan,
        targets: NDArray[np.bool_] | None,
        stop_after: int,
        max_length: float,
        stop_mask: NDArray[np.bool_] | None,
        region: tuple[int, int, int, int] | None,
        keep: bool,
    ) -> SearchTree:
        """Return the plan's breadth-first search, or one on the work arrays inside ``region``."""
        if targets is None and region is None:
            return plan.breadth_first()
        passable = plan.passable
        if region is not None:
            r0, r1, c0, c1 = region
            inside = np.zeros_like(passable)
            inside[max(r0, 0) : r1, max(c0, 0) : c1] = passable[max(r0, 0) : r1, max(c0, 0) : c1]
            passable = inside
        bf = plan.services.breadth_work
        bf.set_passable(passable)
        res = bf.search(plan.robot, plan.frontier if targets is None else targets)
        return res.detached() if keep else res


class Driver:
    """One episode's route: where the robot plans from, where it moves, when it replans."""

    def source(self, grid: NDArray[np.uint8], pos: Point, cell: Cell) -> Cell | None:
        """Return the cell the robot plans from (None: no known free cell in sight)."""
        return cell

    def follow(self, pos: Point, path: NDArray[np.int64]) -> None:
        """Take the path of a new decision (cells from the source to the goal)."""
        raise NotImplementedError

    def advance(self, pos: Point, cell: Cell) -> tuple[Point, Cell, float, bool]:
        """Move one step: the new position and cell, the leg (m), whether a wall was in the way."""
        raise NotImplementedError

    def replan(self, cell: Cell, goal: Cell, upd: MapUpdate, frontier: NDArray[np.bool_]) -> bool:
        """Whether the robot plans again after the scan ``upd`` at ``cell``."""
        raise NotImplementedError


class CellDriver(Driver):
    """One cell a step along the path, a scan at every cell centre.

    It replans at the goal, when a scan changes any cell, or when the goal stops being a
    frontier. With the thin-ray lidar (``sight``) each move is checked for a wall in the
    way, where the public code raises.
    """

    def __init__(self, cell_m: float, sight: RaySensor | None) -> None:
        self.cell_m = cell_m
        self.sight = sight
        self._path: list[Cell] = []

    def follow(self, pos: Point, path: NDArray[np.int64]) -> None:
        """Drive the path's cells after the source, one a step."""
        steps_back = np.asarray(path, dtype=np.int64)[:0:-1].tolist()
        self._path = [(r, c) for r, c in steps_back]  # reversed

    def advance(self, pos: Point, cell: Cell) -> tuple[Point, Cell, float, bool]:
        """Step to the next cell of the path: 1 or sqrt 2 cells."""
        nxt = self._path.pop()
        diag = nxt[0] != cell[0] and nxt[1] != cell[1]
        blocked = self.sight is not None and not self.sight.in_sight(
            (cell[1], cell[0]), (nxt[1], nxt[0])
        )
        leg = self.cell_m * (math.sqrt(2.0) if diag else 1.0)
        return (float(nxt[1]), float(nxt[0])), nxt, leg, blocked

    def replan(self, cell: Cell, goal: Cell, upd: MapUpdate, frontier: NDArray[np.bool_]) -> bool:
        """At the goal, after a change, or when the goal is no frontier any more."""
        return cell == goal or upd.changed or not frontier[goal]


class SightDriver(Driver):
    """The public code's line-of-sight motion (:mod:`darepro.sim.motion`)."""

    def __init__(self, cell_m: float, sensor: RaySensor, spacing: float) -> None:
        self.cell_m = cell_m
        self.sensor = sensor
        self.spacing = spacing
        self._waypoints: deque[Point] = deque()

    def source(self, grid: NDArray[np.uint8], pos: Point, cell: Cell) -> Cell | None:
        """Return the nearest known free cell in sight (:func:`.nearest_free_in_sight`)."""
        return nearest_free_in_sight(grid, self.sensor.walls, pos)

    def follow(self, pos: Point, path: NDArray[np.int64]) -> None:
        """Straight to the last path cell in sight, then along the path, cut into waypoints."""
        route = refine(self.sensor.walls, pos, np.asarray(path))
        self._waypoints = deque(waypoints(route, self.spacing)[1:])

    def advance(self, pos: Point, cell: Cell) -> tuple[Point, Cell, float, bool]:
        """Drive straight to the next waypoint."""
        wp = self._waypoints.popleft()
        blocked = not self.sensor.in_sight(pos, wp)
        leg = float(np.hypot(wp[0] - pos[0], wp[1] - pos[1])) * self.cell_m
        return wp, cell_at(wp), leg, blocked

    def replan(self, cell: Cell, goal: Cell, upd: MapUpdate, frontier: NDArray[np.bool_]) -> bool:
        """At the last waypoint, or at the first scan that changes any cell."""
        return not self._waypoints or upd.changed or upd.new_unobservable > 0


class MotionRule:
    """How the robot follows a path (``protocol.motion``)."""

    name = ""
    needs_sight = False
    """Whether the robot needs the thin-ray lidar's line-of-sight test to move."""

    def scan_point(self, frame: GridFrame, at: Cell, pos: Point) -> NDArray[np.float64]:
        """Where a scan is taken, metres: the robot in cell ``at``, at ``pos`` (cell units)."""
        raise NotImplementedError

    def driver(self, frame: GridFrame, sight: RaySensor | None) -> Driver:
        """Return the episode's driver; ``sight``: the thin-ray lidar, if the episode has one."""
        raise NotImplementedError

    def d_T_bounds(self, steps: int, cell_m: float) -> tuple[float, float, str]:
        """Return the least and greatest d_T of ``steps`` steps, metres, and what a step is."""
        raise NotImplementedError


class CellMotion(MotionRule):
    """The paper protocol's: one cell per step, a scan at every cell centre."""

    name = "cells"

    def scan_point(self, frame: GridFrame, at: Cell, pos: Point) -> NDArray[np.float64]:
        """Return the centre of cell ``at``."""
        return frame.center_of(at)

    def driver(self, frame: GridFrame, sight: RaySensor | None) -> Driver:
        """Return a :class:`CellDriver`."""
        return CellDriver(frame.cell_size, sight)

    def d_T_bounds(self, steps: int, cell_m: float) -> tuple[float, float, str]:
        """Return the bounds of one straight (``cell_m``) or diagonal move a step."""
        return (
            steps * cell_m,
            steps * cell_m * math.sqrt(2.0),
            f"{steps} steps of one {cell_m:g} m cell",
        )


class LineOfSightMotion(MotionRule):
    """The public code's: anywhere in the plane, waypoints at most ``spacing`` cells apart."""

    name = "line_of_sight"
    needs_sight = True

    def __init__(self, spacing: float) -> None:
        self.spacing = spacing

    def scan_point(self, frame: GridFrame, at: Cell, pos: Point) -> NDArray[np.float64]:
        """Return the robot's position."""
        return frame.from_cell_units(pos)

    def driver(self, frame: GridFrame, sight: RaySensor | None) -> Driver:
        """Return a :class:`SightDriver` over the thin-ray lidar's walls."""
        if sight is None:
            raise ValueError("line-of-sight motion needs the thin-ray lidar; none given")
        return SightDriver(frame.cell_size, sight, self.spacing)

    def d_T_bounds(self, steps: int, cell_m: float) -> tuple[float, float, str]:
        """Return the bounds of a straight leg of at most ``spacing`` cells a step."""
        what = f"{steps} straight legs of at most {self.spacing:g} cells of {cell_m:g} m"
        return 0.0, steps * cell_m * self.spacing, what
