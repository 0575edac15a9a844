"""The environment's rules: how the walls become the ground truth, and where episodes start.

* :class:`WallsRule` (``protocol.walls``, ``grid.margin_m``): darepro's raster (a cell is
  occupied iff its closed square touches a wall) or the public code's lines of cells in its
  frame (:mod:`darepro.world.lines`);
* :class:`StartsRule` (``protocol.starts``, ``protocol.starts_seed``): the map's starts
  file or farthest-point sampling, uniformly random interior cells, or the public code's
  seeded permutation of the interior (:mod:`darepro.world.starts`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from darepro.config import EpisodeConfig
from darepro.world import load_world
from darepro.world.raster import RasterOptions
from darepro.world.starts import N_STARTS, public_starts, start_cells, uniform_starts
from darepro.world.truth import World


class WallsRule:
    """How a map's walls become the ground-truth raster (its name: :func:`build_world`'s)."""

    def __init__(self, rasterizer: str, config: EpisodeConfig) -> None:
        self.name = rasterizer
        self.grid = config.grid
        self.max_range_m = config.sensor.max_range_m

    def load(
        self, path: str | Path, like: World | None = None, raster: RasterOptions | None = None
    ) -> World:
        """Read a map file and rasterise it by this rule (:func:`darepro.world.load_world`)."""
        return load_world(
            path, self.grid, self.max_range_m, like=like, raster=raster, walls=self.name
        )


class StartsRule:
    """Where episodes start: the start cells of a map, in the order start indices count them."""

    name = ""

    def cells(self, world: World, map_path: str | Path | None) -> NDArray[np.int64]:
        """Return the start cells ``(row, col)``, shape (N, 2)."""
        raise NotImplementedError


class FarthestPointStarts(StartsRule):
    """The paper protocol's: the map's ``NAME.starts.csv``, else farthest-point sampling."""

    name = "farthest_point"

    def cells(self, world: World, map_path: str | Path | None) -> NDArray[np.int64]:
        """:func:`~darepro.world.starts.start_cells`."""
        return start_cells(world, map_path)


class UniformStarts(StartsRule):
    """Uniformly random interior cells, seeded."""

    name = "uniform"

    def __init__(self, seed: int) -> None:
        self.seed = seed

    def cells(self, world: World, map_path: str | Path | None) -> NDArray[np.int64]:
        """:func:`~darepro.world.starts.uniform_starts` (the starts file is ignored)."""
        return uniform_starts(world, N_STARTS, self.seed)


class PublicStarts(StartsRule):
    """The public code's: its seeded permutation of the interior; start K is its K + 1."""

    name = "public"

    def __init__(self, seed: int) -> None:
        self.seed = seed

    def cells(self, world: World, map_path: str | Path | None) -> NDArray[np.int64]:
        """:func:`~darepro.world.starts.public_starts` (every interior cell)."""
        return public_starts(world, self.seed)
