"""Fig. 3 of the paper: the three environments, their start locations, a scan, the window.

For each map: the ground truth (interior white, walls black, solid rock and the outside
grey), its start locations (pink circles), an example start (brown star) with one lidar
scan from it (light blue) and the square local window of the planner around it (paper,
Section V-C: 30 x 30 m), drawn as a frame on the map and enlarged underneath it.

Pictures use matplotlib's object API (no pyplot state) with ``origin="lower"`` and
``extent=frame.extent_xy``, so that array row 0 is at the bottom, as in
:mod:`darepro.grid`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import ConnectionPatch, Patch, Rectangle
from matplotlib.patches import Polygon as PolygonPatch
from numpy.typing import NDArray
from scipy import ndimage

from darepro.config import EpisodeConfig
from darepro.errors import ConfigError
from darepro.outputs import figure_bytes, write_bytes_atomic, write_files
from darepro.sim.lidar import first_ray_angle, scan
from darepro.world import load_world
from darepro.world.starts import start_cells
from darepro.world.truth import World

START_COLOUR = "#f28ab2"
"""Pink, for start locations (as in the paper's Fig. 3)."""
SCAN_COLOUR = "#9fd3f2"
"""Light blue, for the scan."""
STAR_COLOUR = "#8b4a1c"
"""Brown, for the example start."""


def truth_image(world: World) -> NDArray[np.float64]:
    """Return an RGB picture of the ground truth, shape (H, W, 3), float64 in [0, 1].

    Interior cells are white, occupied cells next to the interior (the wall faces) black,
    everything else (solid rock, the outside) grey. Row 0 is the bottom row: draw with
    ``origin="lower"``.
    """
    img = np.full((*world.frame.shape, 3), 0.62)
    img[world.interior] = 1.0
    near = ndimage.binary_dilation(world.interior, structure=np.ones((3, 3), dtype=bool))
    img[world.occupied & near] = 0.0
    return img


def draw_map(
    ax: Axes,
    world: World,
    starts: NDArray[np.int64] | None = None,
    example: int | None = None,
    window_m: float | None = None,
    scan_seed: int = 0,
    limits: tuple[float, float, float, float] | None = None,
) -> None:
    """Draw one map with its start locations, an example scan and the local window.

    Parameters
    ----------
    ax : matplotlib Axes
    world : World
    starts : ndarray of shape (N, 2), int64, optional
        Start cells ``(row, col)``, drawn as pink circles.
    example : int, optional
        Index into ``starts`` of the example start: a star, with one scan from it.
    window_m : float, optional
        Side of the local window drawn around the example start, metres.
    scan_seed : int
        Episode seed that sets the scan's first ray angle.
    limits : (xmin, xmax, ymin, ymax), optional
        Visible region, metres (default: the whole grid).

    """
    ax.imshow(
        truth_image(world), origin="lower", extent=world.frame.extent_xy, interpolation="nearest"
    )
    if starts is not None and example is not None:
        xy = world.frame.center_of(starts[example])
        s = scan(world.index, xy, first_ray_angle(scan_seed), EpisodeConfig().sensor)
        ax.add_patch(
            PolygonPatch(
                s.endpoints(),
                closed=True,
                facecolor=SCAN_COLOUR,
                edgecolor="none",
                alpha=0.8,
                zorder=2,
            )
        )
    if starts is not None:
        sxy = world.frame.center_of(starts)
        ax.scatter(
            sxy[:, 0],
            sxy[:, 1],
            s=28,
            facecolor=START_COLOUR,
            edgecolor="#7a2048",
            linewidth=0.6,
            zorder=3,
        )
    if starts is not None and example is not None:
        ex, ey = world.frame.center_of(starts[example]).tolist()
        ax.scatter(
            [ex],
            [ey],
            s=140,
            marker="*",
            facecolor=STAR_COLOUR,
            edgecolor="black",
            linewidth=0.5,
            zorder=4,
        )
        if window_m is not None:
            h = window_m / 2
            ax.add_patch(
                Rectangle(
                    (ex - h, ey - h),
                    window_m,
                    window_m,
                    fill=False,
                    edgecolor=STAR_COLOUR,
                    linewidth=1.2,
                    zorder=4,
                )
            )
    x0, x1, y0, y1 = limits if limits is not None else world.frame.extent_xy
    ax.set_facecolor((0.62, 0.62, 0.62))  # beyond the grid: outside, as in truth_image
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def fig_maps(
    map_paths: Sequence[str | Path],
    out: str | Path,
    example: int = 0,
    config: EpisodeConfig | None = None,
) -> list[Path]:
    """Draw Fig. 3 for the given maps and write it as PNG and PDF.

    Parameters
    ----------
    map_paths : sequence of paths
        Map files (their start files beside them are used when present).
    out : path
        Output file; its suffix is replaced by ``.png`` and ``.pdf``.
    example : int
        Index of the example start in every map.
    config : EpisodeConfig, optional
        Grid, sensor and window settings (default: the paper's).

    Returns
    -------
    list of Path
        The files written.

    """
    cfg = config if config is not None else EpisodeConfig()
    worlds = [load_world(p, cfg.grid, cfg.sensor.max_range_m) for p in map_paths]
    starts = [start_cells(w, p) for w, p in zip(worlds, map_paths, strict=True)]
    for path, st in zip(map_paths, starts, strict=True):
        if not 0 <= example < len(st):
            raise ConfigError(
                f"example: {example} is out of range; expected 0 <= K < {len(st)} for {path}"
            )
    aspects = [
        (w.frame.extent_xy[1] - w.frame.extent_xy[0])
        / (w.frame.extent_xy[3] - w.frame.extent_xy[2])
        for w in worlds
    ]
    fig = Figure(figsize=(2.6 * sum(aspects) + 1.0, 6.0), layout="constrained")
    grid = fig.add_gridspec(2, len(worlds), width_ratios=aspects, height_ratios=[1.0, 1.0])
    window = cfg.prediction.window_m
    for j, (path, world, st) in enumerate(zip(map_paths, worlds, starts, strict=True)):
        top = fig.add_subplot(grid[0, j])
        draw_map(top, world, st, example, window, cfg.seed)
        top.set_title(f"{Path(path).stem}: {world.interior_area_m2:.0f} m² interior", fontsize=9)
        zoom = fig.add_subplot(grid[1, j])
        ex, ey = world.frame.center_of(st[example]).tolist()
        h = window / 2
        draw_map(zoom, world, st, example, None, cfg.seed, (ex - h, ex + h, ey - h, ey + h))
        zoom.set_title(f"local window {window:g} x {window:g} m", fontsize=8)
        _under_window(top, zoom, world, (ex - h, ex + h, ey - h, ey + h), aspects[j])
    fig.legend(
        handles=legend_handles(window, cfg.sensor.max_range_m, example),
        loc="outside lower center",
        ncols=4,
        fontsize=8,
        frameon=False,
    )
    base = Path(out)
    files = [
        (t, figure_bytes(fig, t, dpi=150, metadata=_metadata(t.suffix)))
        for t in (base.with_suffix(".png"), base.with_suffix(".pdf"))
    ]
    write_files(files)
    return [t for t, _ in files]


def legend_handles(window_m: float, max_range_m: float, example: int = 0) -> list[Any]:
    """Return the legend entries of Fig. 3: starts, the example start, its scan, the window."""
    return [
        Line2D(
            [],
            [],
            linestyle="none",
            marker="o",
            markersize=6,
            markerfacecolor=START_COLOUR,
            markeredgecolor="#7a2048",
            label="start locations",
        ),
        Line2D(
            [],
            [],
            linestyle="none",
            marker="*",
            markersize=11,
            markerfacecolor=STAR_COLOUR,
            markeredgecolor="black",
            label=f"example start (start {example})",
        ),
        Patch(
            facecolor=SCAN_COLOUR, alpha=0.8, label=f"one lidar scan from it ({max_range_m:g} m)"
        ),
        Patch(
            fill=False,
            edgecolor=STAR_COLOUR,
            label=f"local window of the planners ({window_m:g} x {window_m:g} m), enlarged below",
        ),
        Patch(facecolor="white", edgecolor="black", label="interior (free space)"),
        Patch(facecolor="black", label="walls"),
        Patch(facecolor=(0.62, 0.62, 0.62), label="solid rock and the outside"),
    ]


def _under_window(
    top: Any, zoom: Any, world: World, box: tuple[float, float, float, float], aspect: float
) -> None:
    """Put the enlarged window under the window in the map above, joined by two lines.

    Both rows are equally tall, so the square inset takes ``1 / aspect`` of its column's
    width; it is anchored so that its centre lies under the window's (within the column).
    An inset as wide as its column (a square map) is left as it is.
    """
    x0, x1, y0, y1 = box
    gx0, gx1 = world.frame.extent_xy[:2]
    share = min(1.0, 1.0 / aspect)
    t = ((x0 + x1) / 2 - gx0) / (gx1 - gx0)
    fx = 0.5 if share >= 1.0 else min(1.0, max(0.0, (t - share / 2) / (1.0 - share)))
    zoom.set_anchor((fx, 1.0))
    if share >= 1.0:
        return  # the inset fills its column: already under its map
    for x in (x0, x1):
        zoom.figure.add_artist(
            ConnectionPatch(
                xyA=(x, y0),
                coordsA=top.transData,
                xyB=(x, y1),
                coordsB=zoom.transData,
                color=STAR_COLOUR,
                linewidth=0.8,
                alpha=0.7,
            )
        )


def map_picture(
    world: World, starts: NDArray[np.int64] | None, out: str | Path, width_in: float = 12.0
) -> Path:
    """Draw one map and its start locations to an image file (``map-info --picture``)."""
    x0, x1, y0, y1 = world.frame.extent_xy
    fig = Figure(figsize=(width_in, width_in * (y1 - y0) / (x1 - x0) + 0.4), layout="constrained")
    ax = fig.add_subplot()
    draw_map(ax, world, starts)
    ax.set_title(f"{world.walls.name}: {world.interior_area_m2:.0f} m² interior", fontsize=9)
    target = Path(out)
    picture = figure_bytes(fig, target, dpi=150, metadata=_metadata(target.suffix.lower()))
    write_bytes_atomic(target, picture)
    return target


def _metadata(suffix: str) -> dict[str, str | None]:
    """File metadata without creation dates, so that a redraw gives the same bytes."""
    if suffix == ".pdf":
        return {"CreationDate": None, "Producer": None, "Creator": "darepro"}
    if suffix == ".png":
        return {"Software": None}
    return {}
