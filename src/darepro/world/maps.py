"""One entry point for every map format: :func:`load_map`.

* ``.csv``: wall segments, read by :func:`darepro.world.mapfile.read_segments`.
* ``.yaml``/``.yml``: a ROS ``map_server`` map with its image; ``.pgm``/``.png``: a bare
  occupancy image (its resolution given in :class:`~darepro.world.raster.RasterOptions`).
  Both are read by :mod:`darepro.world.raster` and turned into wall segments by
  :func:`~darepro.world.raster.raster_walls`.
"""

from __future__ import annotations

from pathlib import Path

from darepro.world.mapfile import WallMap, read_segments
from darepro.world.raster import (
    RasterImport,
    RasterOptions,
    is_raster_path,
    raster_walls,
    read_raster,
)

MAP_SUFFIXES = (".csv", ".yaml", ".yml", ".pgm", ".png")
"""File types :func:`load_map` reads (any other suffix is read as CSV, as before)."""


def load_map(path: str | Path, options: RasterOptions | None = None) -> WallMap:
    """Read any map file as wall segments, dispatching on the file type.

    Parameters
    ----------
    path : str or Path
    options : RasterOptions, optional
        How an image becomes walls (ignored for a CSV file).

    Raises
    ------
    MapFileError
        Naming the file, for anything unreadable.

    """
    if is_raster_path(path):
        return import_raster(path, options).walls
    return read_segments(path)


def import_raster(path: str | Path, options: RasterOptions | None = None) -> RasterImport:
    """Read a map_server YAML or image file and convert it (walls, interior, statistics)."""
    return raster_walls(read_raster(path, options), options)
