"""From a configuration to an episode: its rules, its world and its start cell, one way.

Every entry point that runs an episode goes through :class:`Setup` (or :func:`prepare`,
which uses it): ``darepro episode`` (and so the workflow and the ablation, whose rules
call it), :func:`darepro.run_episode`, ``darepro conformance``, ``darepro snapshot`` and
the benchmarks. The configuration's rules are built once
(:func:`~darepro.sim.rules.build_rules`); the world is rasterised by the walls rule and the
start cell picked by the starts rule, so that the same configuration, map and start index
give the same episode whichever way it is run (``tests/test_setup.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from darepro.config import EpisodeConfig
from darepro.errors import ConfigError, StartLocationError
from darepro.sim.episode import Episode
from darepro.sim.planners import resolve_planner_config
from darepro.sim.rules.build import Rules, build_rules
from darepro.world.raster import RasterOptions
from darepro.world.truth import World

Start = int | tuple[float, float]
"""A start: an index into the map's start locations (starts rule), or a point in metres."""


class Setup:
    """The rules of one configuration, and the worlds, starts and episodes they make.

    Parameters
    ----------
    config : EpisodeConfig
        Its planner's parameters are checked and filled in
        (:func:`~darepro.sim.planners.resolve_planner_config`).
    where : str
        Names the configuration in error messages (a file name).

    Raises
    ------
    ConfigError
        For an unknown planner or a bad parameter, or rules that cannot work together.

    """

    def __init__(self, config: EpisodeConfig, where: str = "config") -> None:
        self.config = resolve_planner_config(config, where)
        self.rules: Rules = build_rules(self.config)

    def world(
        self, path: str | Path, like: World | None = None, raster: RasterOptions | None = None
    ) -> World:
        """Read a map file and rasterise it by the walls rule (on ``like``'s frame if given)."""
        return self.rules.walls.load(path, like=like, raster=raster)

    def start_cells(self, world: World, map_path: str | Path | None) -> NDArray[np.int64]:
        """Return the start cells of a map, in the order start indices count them."""
        return self.rules.starts.cells(world, map_path)

    def start(
        self, world: World, map_path: str | Path, start: Start = 0, what: str = "start"
    ) -> tuple[tuple[int, int], int | None]:
        """Return the start cell and its index (None for a point), checked to be interior.

        ``what`` names the start in errors (``--start``, ``--start-at``).

        Raises
        ------
        ConfigError
            For an index out of range or a point outside the grid.
        StartLocationError
            For a start that is not a free interior cell, or a starts file that does not fit.

        """
        if not isinstance(start, int):
            x, y = float(start[0]), float(start[1])
            x0, x1, y0, y1 = world.frame.extent_xy
            if not (math.isfinite(x) and math.isfinite(y) and x0 <= x < x1 and y0 <= y < y1):
                raise ConfigError(
                    f"{what} {x:g},{y:g}: outside the grid of {map_path} (x {x0:g} to "
                    f"{x1:g}, y {y0:g} to {y1:g} m); expected a point inside the walls"
                )
            cell = tuple(int(v) for v in world.frame.cell_of((x, y)))
            return world.check_start((cell[0], cell[1]), what=f"{what} {x},{y}:"), None
        try:
            cells = self.start_cells(world, map_path)
        except StartLocationError as exc:  # name the start asked for; the file holds them all
            raise StartLocationError(
                f"{what} {start}: {exc} (the start file must fit its map; a map imported with "
                "another origin needs its starts checked: see darepro import-map)"
            ) from None
        if not 0 <= start < len(cells):
            raise ConfigError(
                f"{what}: {start} is out of range; expected 0 <= K < {len(cells)} for {map_path}"
            )
        return (int(cells[start][0]), int(cells[start][1])), start

    def episode(
        self, world: World, start: tuple[int, int], prediction_world: World | None = None
    ) -> Episode:
        """Return the episode of this configuration from cell ``start`` of ``world``."""
        return Episode(world, start, self.config, prediction_world, self.rules)


@dataclass(frozen=True, eq=False)
class Prepared:
    """One episode's configuration, rules, world and start (:func:`prepare`)."""

    setup: Setup
    world: World
    start: tuple[int, int]
    start_index: int | None
    prediction_world: World | None = None

    @property
    def config(self) -> EpisodeConfig:
        """The configuration, its planner's parameters resolved."""
        return self.setup.config

    @property
    def rules(self) -> Rules:
        """The episode's rules."""
        return self.setup.rules

    def episode(self) -> Episode:
        """Return the episode, ready to run."""
        return self.setup.episode(self.world, self.start, self.prediction_world)


def prepare(
    config: EpisodeConfig,
    map_path: str | Path,
    start: Start = 0,
    prediction_map: str | Path | None = None,
    raster: RasterOptions | None = None,
    what: str = "start",
) -> Prepared:
    """Return the rules, the world and the start cell of one episode (module docstring).

    Parameters
    ----------
    config : EpisodeConfig
    map_path : str or Path
        A map file of any format (:func:`darepro.world.load_map`).
    start : int or (x, y)
        An index into the map's start locations (by the starts rule), or a point, metres.
    prediction_map : str or Path, optional
        The map predictions are drawn from (on the true map's frame).
    raster : RasterOptions, optional
        How an image map becomes walls.
    what : str
        Names the start in errors (``--start``).

    """
    setup = Setup(config)
    world = setup.world(map_path, raster=raster)
    cell, index = setup.start(world, map_path, start, what)
    pred = None
    if prediction_map is not None:
        pred = setup.world(prediction_map, like=world, raster=raster)
    return Prepared(setup, world, cell, index, pred)


__all__ = ["Prepared", "Setup", "Start", "prepare"]
