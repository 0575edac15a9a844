"""The sensing rules: the lidar's rays, how a scan enters the map, the unobservable guard.

Each rule has two variants, the paper protocol's and the authors' public code's
(:data:`~darepro.sim.rules.registry.RULES`); :func:`~darepro.sim.rules.build_rules` picks
one per episode. A mapping variant makes the episode's *mapper*, which scans and writes
into the robot's map (:class:`CertifiedMapper`, :class:`RayTraversalMapper`).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from darepro.config import SensorConfig
from darepro.grid import GridFrame
from darepro.sim.lidar import Scan, first_ray_angle, scan
from darepro.sim.ray_mapping import RayMapper
from darepro.sim.rays import RaySensor, ray_directions, seeded_directions
from darepro.sim.robot_map import MapUpdate, RobotMap
from darepro.world.truth import World

if TYPE_CHECKING:
    from darepro.sim.rules.driving import MotionRule

Point = tuple[float, float]


class RaysRule:
    """The lidar's rays: ``n_rays`` of them, and the angle of the first.

    ``seeded`` (the paper protocol): the first ray's angle drawn from the episode seed
    (:func:`~darepro.sim.lidar.first_ray_angle`); ``fixed`` (the public code): the angles
    of ``numpy.linspace(-pi, pi, n_rays, endpoint=False)`` in every episode.
    """

    name = ""

    def __init__(self, n_rays: int) -> None:
        self.n_rays = n_rays

    def first_angle(self, seed: int) -> float:
        """Angle of ray 0, radians."""
        raise NotImplementedError

    def directions(self, theta0: float) -> NDArray[np.float64]:
        """Return unit directions of the rays, shape (n_rays, 2)."""
        raise NotImplementedError

    def sensor(self, world: World, max_range_m: float, theta0: float) -> RaySensor:
        """Return the thin-ray lidar in cell units over ``world``'s walls (:mod:`.rays`)."""
        reach = max_range_m / world.frame.cell_size
        return RaySensor(world.cell_walls(reach), self.directions(theta0), reach, theta0)


class SeededAngles(RaysRule):
    """The paper protocol's rays: the first one's angle drawn from the seed."""

    name = "seeded"

    def first_angle(self, seed: int) -> float:
        """Return the angle drawn from the seed."""
        return first_ray_angle(seed)

    def directions(self, theta0: float) -> NDArray[np.float64]:
        """``theta0 + 2 pi j / n``."""
        return seeded_directions(self.n_rays, theta0)


class FixedAngles(RaysRule):
    """The public code's rays: ``numpy.linspace(-pi, pi, n, endpoint=False)``."""

    name = "fixed"

    def first_angle(self, seed: int) -> float:
        """``-pi``, whatever the seed."""
        return -math.pi

    def directions(self, theta0: float) -> NDArray[np.float64]:
        """Return the public code's angles."""
        return ray_directions(self.n_rays)


class Mapper:
    """One episode's scans, written into the robot's map (made by a :class:`MappingRule`).

    :meth:`observe` takes a scan (timed as sensing), writes what it saw into the map and
    updates the derived layers (timed as mapping). It runs at every step, so it is one call
    with the two phases written out, not two.
    """

    def start(self, robot_map: RobotMap, cell: tuple[int, int], interior: NDArray[np.bool_]) -> int:
        """Prepare the map at the start cell; return how many interior cells it knows already."""
        return 0

    def observe(
        self,
        robot_map: RobotMap,
        at: tuple[int, int],
        pos: Point,
        interior: NDArray[np.bool_],
        timings: dict[str, float],
    ) -> tuple[Scan, MapUpdate, int]:
        """Scan from ``pos`` (cell units) in cell ``at`` and write the scan into ``robot_map``.

        Returns the scan (metres), the map's update and how many interior cells it made
        known; adds the seconds taken to ``timings["sensing"]`` and ``timings["mapping"]``.
        """
        raise NotImplementedError


class CertifiedMapper(Mapper):
    """Beams against the true walls, certified cell by cell (:mod:`darepro.sim.mapping`)."""

    def __init__(
        self, world: World, sensor: SensorConfig, theta0: float, motion: MotionRule
    ) -> None:
        self.index = world.index
        self.frame = world.frame
        self.sensor = sensor
        self.theta0 = theta0
        self.scan_point = motion.scan_point

    def start(self, robot_map: RobotMap, cell: tuple[int, int], interior: NDArray[np.bool_]) -> int:
        """Mark the start cell free: the robot knows the cell it stands in."""
        robot_map.mark_free(cell)
        return 1 if interior[cell] else 0

    def observe(
        self,
        robot_map: RobotMap,
        at: tuple[int, int],
        pos: Point,
        interior: NDArray[np.bool_],
        timings: dict[str, float],
    ) -> tuple[Scan, MapUpdate, int]:
        """Scan, certify the footprint and write it into the map.

        The scan is taken from the motion rule's point (:func:`~darepro.sim.lidar.scan`) and
        written by :meth:`RobotMap.observe_scan`.
        """
        t0 = time.perf_counter()
        xy = self.scan_point(self.frame, at, pos)
        sc = scan(self.index, xy, self.theta0, self.sensor)
        t1 = time.perf_counter()
        upd, n_inside = robot_map.observe_scan(sc, self.frame, at, interior)
        timings["sensing"] += t1 - t0
        timings["mapping"] += time.perf_counter() - t1
        return sc, upd, n_inside


class RayTraversalMapper(Mapper):
    """Thin rays in cell units and the public code's two-pass rule (:mod:`darepro.sim.ray_mapping`).

    The start cell is observed like any other. The scan is written into the grid while it
    is taken (:meth:`~darepro.sim.ray_mapping.RayMapper.observe`); the map's derived layers are
    updated after it.
    """

    def __init__(self, sensor: RaySensor, frame: GridFrame, max_range_m: float) -> None:
        self._mapper = RayMapper(sensor, frame, max_range_m)

    def observe(
        self,
        robot_map: RobotMap,
        at: tuple[int, int],
        pos: Point,
        interior: NDArray[np.bool_],
        timings: dict[str, float],
    ) -> tuple[Scan, MapUpdate, int]:
        """Cast the rays, write them into the grid and update the map's derived layers.

        :meth:`RayMapper.observe` writes the grid, :meth:`RobotMap.observe_rays` the layers.
        """
        t0 = time.perf_counter()
        sc, rays = self._mapper.observe(robot_map.grid, pos[0], pos[1])
        t1 = time.perf_counter()
        upd = robot_map.observe_rays(rays, at)
        n_inside = upd.n_known_in(interior)
        timings["sensing"] += t1 - t0
        timings["mapping"] += time.perf_counter() - t1
        return sc, upd, n_inside


class MappingRule:
    """How a scan is written into the robot's map (``protocol.mapping``)."""

    name = ""
    casts_rays = False
    """Whether the scans are the thin-ray lidar's (which the episode then builds)."""

    def mapper(
        self,
        world: World,
        sensor: SensorConfig,
        theta0: float,
        rays: RaySensor | None,
        motion: MotionRule,
    ) -> Mapper:
        """Return the episode's mapper."""
        raise NotImplementedError


class CertifiedMapping(MappingRule):
    """The paper protocol's: a cell is free only if its whole square is seen wall-free."""

    name = "certified"

    def mapper(
        self,
        world: World,
        sensor: SensorConfig,
        theta0: float,
        rays: RaySensor | None,
        motion: MotionRule,
    ) -> Mapper:
        """Return a :class:`CertifiedMapper`."""
        return CertifiedMapper(world, sensor, theta0, motion)


class RayTraversalMapping(MappingRule):
    """The public code's: thin rays, cells they pass free unless an unknown neighbour stays."""

    name = "ray_traversal"
    casts_rays = True

    def mapper(
        self,
        world: World,
        sensor: SensorConfig,
        theta0: float,
        rays: RaySensor | None,
        motion: MotionRule,
    ) -> Mapper:
        """Return a :class:`RayTraversalMapper` over the episode's thin-ray lidar."""
        if rays is None:
            raise ValueError("ray-traversal mapping scans with the thin-ray lidar; none given")
        return RayTraversalMapper(rays, world.frame, sensor.max_range_m)


class UnobservableRule:
    """darepro's unobservable guard (``protocol.unobservable``).

    ``mark``: unknown cells next to the robot after a scan turn unobservable, so that they
    make no frontier (:mod:`darepro.sim.frontiers`); ``never``: the public code, which needs
    no guard with its mapping and frontier rules.
    """

    def __init__(self, marks: bool) -> None:
        self.marks = marks
        self.name = "mark" if marks else "never"
