"""The environment: map files, the ground-truth raster, start locations."""

from __future__ import annotations

from pathlib import Path

from darepro.config import EpisodeConfig
from darepro.world.mapfile import WallMap, read_segments
from darepro.world.truth import World, build_world

__all__ = ["WallMap", "World", "build_world", "load_world"]


def load_world(path: str | Path, config: EpisodeConfig, like: World | None = None) -> World:
    """Read a map file and rasterise it for ``config`` (on ``like``'s frame if given)."""
    walls = read_segments(path)
    return build_world(
        walls,
        config.grid,
        config.sensor.max_range_m,
        frame=like.frame if like is not None else None,
        rasterizer=config.protocol.walls,
    )
