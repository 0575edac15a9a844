"""The preview picture of ``darepro show-map``: an image map as read, and as the world."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from darepro.config import EpisodeConfig
from darepro.outputs import figure_bytes, write_bytes_atomic
from darepro.world.maps import import_raster
from darepro.world.raster import RasterOptions, is_raster_path
from darepro.world.starts import start_cells
from darepro.world.truth import World, build_world


def show_map(path: str | Path, out: str | Path, options: RasterOptions | None = None) -> World:
    """Draw ``path`` to ``out``; return the world drawn (its walls carry the map's notes).

    For an image map two panels: the image with the imported walls in red and its free area
    tinted, titled with that free area, and the simulator's world in Fig. 3 style, titled
    with its interior; for a CSV map the world alone.
    """
    from darepro.analysis.fig_maps import draw_map
    from darepro.world import load_world

    cfg = EpisodeConfig()
    imp = import_raster(path, options) if is_raster_path(path) else None
    if imp is not None:
        world = build_world(imp.walls, cfg.grid, cfg.sensor.max_range_m)
    else:
        world = load_world(path, cfg.grid, cfg.sensor.max_range_m)
    starts = start_cells(world, path)
    x0, x1, y0, y1 = world.frame.extent_xy
    panels = 2 if imp is not None else 1
    width = 7.0 * panels
    fig = Figure(figsize=(width, 7.0 * (y1 - y0) / (x1 - x0) + 0.8), layout="constrained")
    if imp is not None:
        ax = fig.add_subplot(1, panels, 1)
        occ, free, _unknown = imp.raster.states()
        img = np.full((*occ.shape, 3), 0.75)
        img[free] = 1.0
        img[occ] = 0.0
        img[imp.interior] = (0.85, 0.93, 1.0)
        h, w = occ.shape
        res = imp.raster.resolution_m
        ox, oy, _yaw = imp.raster.origin
        ax.imshow(img, extent=(ox, ox + w * res, oy, oy + h * res), interpolation="nearest")
        seg = imp.walls.segments
        ax.add_collection(
            LineCollection(list(seg.reshape(-1, 2, 2)), colors="#d62728", linewidths=0.4)
        )
        ax.set_aspect("equal")
        ax.set_title(
            f"{Path(path).name}: {w} x {h} px of {res:g} m, {len(seg)} segments, "
            f"free area {imp.free_area_m2:.0f} m² (tinted)",
            fontsize=8,
        )
    ax2 = fig.add_subplot(1, panels, panels)
    draw_map(ax2, world, starts, example=0, window_m=cfg.prediction.window_m)
    ax2.set_title(
        f"world: interior {world.interior_area_m2:.0f} m² in {cfg.grid.cell_size_m:g} m cells, "
        f"{len(starts)} starts",
        fontsize=8,
    )
    target = Path(out)
    meta = {"Software": None} if target.suffix.lower() == ".png" else {"Creator": "darepro"}
    write_bytes_atomic(target, figure_bytes(fig, target, dpi=150, metadata=meta))
    return world
