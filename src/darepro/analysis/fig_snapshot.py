"""Fig. 2 of the paper: the distance advantage early in a DA episode.

Drawn from the state file ``darepro snapshot`` writes (an ``.npz``, see
:func:`read_snapshot`): the robot's map (unknown grey, free white, occupied black), every
reachable unexplored cell of the local window coloured by its distance advantage
(translucent), the frontier cells in the same colours but opaque and outlined, the window
as a frame, the robot as a star, and the chosen goal and path when the file has them. The
view is the local window; grids are drawn with ``origin="lower"`` and the extent of
:class:`darepro.grid.GridFrame`, so rows grow with y.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from numpy.typing import NDArray

from darepro.analysis.episodes import ResultFileError
from darepro.analysis.plotting import save_png_pdf
from darepro.grid import FREE, OCCUPIED, UNKNOWN, GridFrame

REQUIRED = ("grid", "frontier", "window", "advantage", "robot", "origin_xy", "cell_size")
"""The arrays a state file must hold; ``goal``, ``path``, ``step``, ``distance_m`` are optional."""
VIEW_MARGIN_M = 1.0
"""How far around the local window the view reaches, metres."""


@dataclass(frozen=True)
class Snapshot:
    """The planner state of Fig. 2.

    Attributes
    ----------
    grid : ndarray of shape (H, W), uint8
        Robot map: 0 unknown, 1 free, 2 occupied.
    frontier : ndarray of shape (H, W), bool
    window : tuple of int
        ``(r0, r1, c0, c1)``: the local window is ``grid[r0:r1, c0:c1]``.
    advantage : ndarray of shape (r1 - r0, c1 - c0), float64
        Distance advantage, metres; NaN where not a reachable unexplored cell.
    robot : tuple of int
        The robot's cell ``(row, col)``.
    frame : GridFrame
        Placement of ``grid`` in the world.
    goal : tuple of int or None
        The chosen frontier cell.
    path : ndarray of shape (K, 2), int64, or None
        The path to it, cells.
    step : int or None
    distance_m : float or None
        Distance travelled when the snapshot was taken, metres.

    """

    grid: NDArray[np.uint8]
    frontier: NDArray[np.bool_]
    window: tuple[int, int, int, int]
    advantage: NDArray[np.float64]
    robot: tuple[int, int]
    frame: GridFrame
    goal: tuple[int, int] | None = None
    path: NDArray[np.int64] | None = None
    step: int | None = None
    distance_m: float | None = None


def read_snapshot(path: str | Path) -> Snapshot:
    """Read and check a state file written by ``darepro snapshot``.

    Raises
    ------
    ResultFileError
        Naming the file and the array that is missing or has the wrong shape.

    """
    try:
        with np.load(path) as npz:
            data = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise ResultFileError(f"{path}: cannot read the snapshot ({exc})") from exc
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise ResultFileError(
            f"{path}: missing arrays {', '.join(missing)}; expected {', '.join(REQUIRED)}"
        )

    def bad(key: str, expected: str) -> ResultFileError:
        return ResultFileError(f"{path}: {key} has shape {data[key].shape}; expected {expected}")

    grid = data["grid"]
    if grid.ndim != 2:
        raise bad("grid", "(H, W)")
    if data["frontier"].shape != grid.shape:
        raise bad("frontier", f"{grid.shape}, the grid's")
    if data["window"].shape != (4,):
        raise bad("window", "(4,): r0, r1, c0, c1")
    r0, r1, c0, c1 = (int(v) for v in data["window"])
    if not (0 <= r0 < r1 <= grid.shape[0] and 0 <= c0 < c1 <= grid.shape[1]):
        raise ResultFileError(
            f"{path}: window {(r0, r1, c0, c1)} is not inside the grid {grid.shape}"
        )
    if data["advantage"].shape != (r1 - r0, c1 - c0):
        raise bad("advantage", f"{(r1 - r0, c1 - c0)}, the window's")
    if data["robot"].shape != (2,):
        raise bad("robot", "(2,): row, col")
    if data["origin_xy"].shape != (2,):
        raise bad("origin_xy", "(2,): x, y")
    cell = float(data["cell_size"])
    if not cell > 0:
        raise ResultFileError(f"{path}: cell_size = {cell}; expected > 0")
    x0, y0 = (float(v) for v in data["origin_xy"])
    goal = data.get("goal")
    return Snapshot(
        grid=grid.astype(np.uint8),
        frontier=data["frontier"].astype(bool),
        window=(r0, r1, c0, c1),
        advantage=data["advantage"].astype(np.float64),
        robot=(int(data["robot"][0]), int(data["robot"][1])),
        frame=GridFrame((x0, y0), cell, (int(grid.shape[0]), int(grid.shape[1]))),
        goal=(int(goal[0]), int(goal[1])) if goal is not None else None,
        path=data["path"].astype(np.int64).reshape(-1, 2) if "path" in data else None,
        step=int(data["step"]) if "step" in data else None,
        distance_m=float(data["distance_m"]) if "distance_m" in data else None,
    )


def map_image(grid: NDArray[np.uint8]) -> NDArray[np.float64]:
    """RGB picture of a robot map, shape (H, W, 3): unknown grey, free white, occupied black.

    >>> map_image(np.array([[0, 1, 2]], dtype=np.uint8))[0, :, 0].tolist()
    [0.75, 1.0, 0.0]
    """
    img = np.zeros((*grid.shape, 3))
    img[grid == UNKNOWN] = 0.75
    img[grid == FREE] = 1.0
    img[grid == OCCUPIED] = 0.0
    return img


def draw_fig2(snap: Snapshot) -> Figure:
    """Draw Fig. 2 from a :class:`Snapshot`."""
    r0, r1, c0, c1 = snap.window
    s = snap.frame.cell_size
    wx0, wy0 = (snap.frame.center_of((r0, c0)) - s / 2).tolist()
    win = GridFrame((wx0, wy0), s, (r1 - r0, c1 - c0))
    x0, x1, y0, y1 = win.extent_xy
    aspect = (y1 - y0 + 2 * VIEW_MARGIN_M) / (x1 - x0 + 2 * VIEW_MARGIN_M)
    fig = Figure(figsize=(6.4, 0.9 + 5.2 * aspect), layout="constrained")
    ax = fig.add_subplot()
    ax.imshow(
        map_image(snap.grid), origin="lower", extent=snap.frame.extent_xy, interpolation="nearest"
    )
    adv = snap.advantage
    finite = np.isfinite(adv)
    norm = Normalize(*(np.nanmin(adv), np.nanmax(adv)) if finite.any() else (0.0, 1.0))
    front = snap.frontier[r0:r1, c0:c1] & finite
    for values, alpha in (
        (np.where(finite & ~front, adv, np.nan), 0.45),
        (np.where(front, adv, np.nan), 1.0),
    ):
        image = ax.imshow(
            values,
            cmap="viridis",
            norm=norm,
            alpha=alpha,
            origin="lower",
            extent=win.extent_xy,
            interpolation="nearest",
        )
    if front.any():
        ax.contour(
            front.astype(float),
            levels=[0.5],
            colors="#d62728",
            linewidths=0.8,
            origin="lower",
            extent=win.extent_xy,
        )
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="black", lw=1.0))
    if snap.path is not None and len(snap.path):
        p = snap.frame.center_of(snap.path)
        ax.plot(p[:, 0], p[:, 1], color="#ff7f0e", linewidth=1.2, label="path")
    if snap.goal is not None:
        gx, gy = snap.frame.center_of(snap.goal).tolist()
        ax.scatter([gx], [gy], marker="X", s=60, color="#ff7f0e", edgecolor="black", zorder=4)
    rx, ry = snap.frame.center_of(snap.robot).tolist()
    ax.scatter([rx], [ry], marker="*", s=260, color="#f2c12e", edgecolor="black", zorder=5)
    ax.set_xlim(x0 - VIEW_MARGIN_M, x1 + VIEW_MARGIN_M)
    ax.set_ylim(y0 - VIEW_MARGIN_M, y1 + VIEW_MARGIN_M)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.colorbar(image, ax=ax, shrink=0.8, label="distance advantage (m)")
    _legend(fig, ax, norm, path=snap.path is not None and len(snap.path) > 0)
    when = f", step {snap.step}" if snap.step is not None else ""
    if snap.distance_m is not None:
        when += f", d = {snap.distance_m:.1f} m"
    ax.set_title(f"Fig. 2: distance advantage early in a DA episode{when}", fontsize=10)
    return fig


def _legend(fig: Figure, ax: Any, norm: Normalize, path: bool) -> None:
    """One legend below the map: what each colour and marker is."""
    cmap = matplotlib.colormaps["viridis"]
    mid = cmap(0.5)
    handles = [
        Patch(facecolor=(*mid[:3], 0.45), label="advantage of a cell in R (known or predicted)"),
        Patch(facecolor=mid, edgecolor="#d62728", label="frontier cell (a candidate goal)"),
        Patch(facecolor=(0.75, 0.75, 0.75), edgecolor="0.5", label="unknown"),
        Patch(facecolor="white", edgecolor="0.5", label="known free"),
        Patch(facecolor="black", label="known occupied"),
        Patch(fill=False, edgecolor="black", label="local window"),
        Line2D([], [], marker="*", ms=13, color="#f2c12e", mec="black", ls="none", label="robot"),
        Line2D([], [], marker="X", ms=8, color="#ff7f0e", mec="black", ls="none", label="goal"),
    ]
    if path:
        handles.append(Line2D([], [], color="#ff7f0e", lw=1.2, label="planned path"))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=7, frameon=False)


def fig2(state: str | Path, out: str | Path) -> list[Path]:
    """Read a state file and write Fig. 2 as PNG and PDF."""
    return save_png_pdf(draw_fig2(read_snapshot(state)), out)
