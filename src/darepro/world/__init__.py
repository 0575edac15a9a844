"""The environment: map files, the ground-truth raster, start locations."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from darepro.config import GridConfig, SensorConfig
from darepro.world.mapfile import WallMap
from darepro.world.maps import load_map
from darepro.world.raster import RasterOptions
from darepro.world.truth import World, build_world

__all__ = ["WallMap", "World", "build_world", "load_map", "load_world"]

_RANGE_M = SensorConfig().max_range_m


def load_world(
    path: str | Path,
    grid: GridConfig | None = None,
    max_range_m: float = _RANGE_M,
    *,
    like: World | None = None,
    raster: RasterOptions | None = None,
    walls: str = "touch",
) -> World:
    """Read a map file of any format (:func:`load_map`) and rasterise it.

    Parameters
    ----------
    path : str or Path
    grid : GridConfig, optional
        The grid (default: the paper's 0.25 m cells).
    max_range_m : float
        The sensor's range, metres (the walls are indexed for scans of that range).
    like : World, optional
        Rasterise on this world's frame (a prediction environment).
    raster : RasterOptions, optional
        How an image map becomes walls (judged on ``grid``).
    walls : str
        The rasteriser (:func:`build_world`): ``touch``, the paper protocol's, or ``line``,
        the public code's. An episode's world is loaded by its walls rule
        (:meth:`darepro.sim.setup.Setup.world`), which says which.

    """
    grid = grid if grid is not None else GridConfig()
    opts = dataclasses.replace(raster or RasterOptions(), grid=grid)
    wall_map = load_map(path, opts)
    return build_world(
        wall_map,
        grid,
        max_range_m,
        frame=like.frame if like is not None else None,
        rasterizer=walls,
    )
