"""Start locations: farthest-point sampling over interior cells, stored beside the map.

Every method runs from the same start locations. For a map file ``maps/NAME.csv`` they are
read from ``maps/NAME.starts.csv`` when that file exists (one ``x_m,y_m`` line per start,
after a header line, each the centre of an interior cell); otherwise they are computed by
:func:`farthest_point_starts` with seed 0.

Sampling: candidates are the cells of the largest 8-connected interior component that are
at least ``min_clearance_m`` from any occupied cell (all cells of the component if none
are). The first start is drawn from the candidates with the seed; each next one is the
candidate with the largest shortest-path distance (8-connected, through interior cells) to
the starts chosen so far, ties going to the smallest row-major index.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from skimage.graph import MCP_Geometric
from skimage.measure import label

from darepro.errors import MapFileError, StartLocationError, short_repr
from darepro.inputs import read_text
from darepro.outputs import write_text_atomic
from darepro.world.mapfile import MAX_COORDINATE_M, parse_number, text_lines
from darepro.world.truth import World

N_STARTS = 10
"""Start locations per environment (paper, Section VI)."""

MAX_STARTS_BYTES = 1 << 20
"""Largest start-location file read (one ``x_m,y_m`` line a start: some 50,000 starts)."""


def starts_path_for(map_path: str | Path) -> Path:
    """Return the start-location file that belongs to a map file (``NAME.starts.csv``)."""
    p = Path(map_path)
    return p.with_name(p.stem + ".starts.csv")


def farthest_point_starts(
    world: World, n: int = N_STARTS, seed: int = 0, min_clearance_m: float = 0.5
) -> NDArray[np.int64]:
    """Sample ``n`` start cells spread over the interior (see the module docstring).

    Parameters
    ----------
    world : World
    n : int
        Number of starts.
    seed : int
        Seed of the first start.
    min_clearance_m : float
        Preferred minimum distance of a start from walls, metres.

    Returns
    -------
    ndarray of shape (n, 2), int64
        Cells ``(row, col)``.

    """
    labels = label(world.interior, connectivity=2)
    if labels.max() == 0:
        raise StartLocationError(f"{world.walls.name}: the map has no interior to start in")
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    comp = labels == int(np.argmax(sizes))
    clear = ndimage.distance_transform_edt(~world.occupied) * world.frame.cell_size
    cand = comp & (clear >= min_clearance_m)
    if not cand.any():
        cand = comp
    cand_idx = np.flatnonzero(cand.ravel())
    if n > cand_idx.size:
        raise StartLocationError(
            f"{world.walls.name}: asked for {n} start locations but the interior has only "
            f"{cand_idx.size} candidate cells"
        )
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x57A27]))
    w = world.frame.shape[1]
    chosen = [int(cand_idx[rng.integers(cand_idx.size)])]
    costs = np.where(comp, 1.0, np.inf)
    for _ in range(1, n):
        mcp = MCP_Geometric(costs)
        dist, _ = mcp.find_costs([(c // w, c % w) for c in chosen])
        d = dist.ravel()[cand_idx]
        d[~np.isfinite(d)] = -1.0
        chosen.append(int(cand_idx[int(np.argmax(d))]))
    flat = np.array(chosen, dtype=np.int64)
    return np.stack([flat // w, flat % w], axis=1)


def starts_text(world: World, cells: NDArray[np.int64]) -> str:
    """Return the start-location file of ``cells``: their centres, ``x_m,y_m`` per line."""
    xy = world.frame.center_of(cells)
    lines = ["x_m,y_m"] + [f"{x!r},{y!r}" for x, y in xy.tolist()]
    return "\n".join(lines) + "\n"


def write_starts(path: str | Path, world: World, cells: NDArray[np.int64]) -> None:
    """Write start cells as their centres (:func:`starts_text`), atomically."""
    write_text_atomic(path, starts_text(world, cells))


def read_starts(path: str | Path, world: World) -> NDArray[np.int64]:
    """Read a start-location file and return its cells, each checked to be interior.

    Raises
    ------
    MapFileError
        For a malformed line (naming file and line).
    StartLocationError
        For a start that is not a free interior cell of ``world``.

    """
    p = Path(path)
    try:
        lines = text_lines(read_text(p, MAX_STARTS_BYTES))
    except UnicodeDecodeError as exc:
        raise MapFileError(
            str(p), None, f"not a text file (byte {exc.start} is not UTF-8); expected x_m,y_m lines"
        ) from None
    except OSError as exc:
        raise MapFileError(str(p), None, f"cannot read start locations: {exc.strerror}") from exc
    cells: list[tuple[int, int]] = []
    for lineno, raw in enumerate(lines, start=1):
        line = raw.strip(" \t\r")
        if not line or line.startswith("#") or (lineno == 1 and line.startswith("x")):
            continue
        if line.count(",") != 1:
            raise MapFileError(str(p), lineno, f"expected x_m,y_m, got {short_repr(line)}")
        values = [parse_number(v) for v in line.split(",")]
        if values[0] is None or values[1] is None:
            raise MapFileError(
                str(p),
                lineno,
                f"expected two ASCII decimal numbers x_m,y_m, got {short_repr(line)}",
            )
        xy = [values[0], values[1]]
        if not all(np.isfinite(xy)):
            raise MapFileError(str(p), lineno, f"start location is not finite: {short_repr(line)}")
        if max(abs(v) for v in xy) > MAX_COORDINATE_M:
            raise MapFileError(
                str(p), lineno, f"start location {short_repr(line)} is outside the map's grid"
            )
        r, c = (int(v) for v in world.frame.cell_of(xy))
        cell = world.check_start((r, c), what=f"start {len(cells)} ({p}:{lineno})")
        cells.append(cell)
    if not cells:
        raise MapFileError(str(p), None, "no start locations in file")
    return np.array(cells, dtype=np.int64)


def uniform_starts(world: World, n: int = N_STARTS, seed: int = 0) -> NDArray[np.int64]:
    """Sample ``n`` distinct start cells uniformly at random from the interior (seeded).

    The authors' public code's rule (``protocol.starts = "uniform"``): no minimum distance
    between starts or from walls. The interior is its largest 8-connected component.
    """
    labels = label(world.interior, connectivity=2)
    if labels.max() == 0:
        raise StartLocationError(f"{world.walls.name}: the map has no interior to start in")
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    cand_idx = np.flatnonzero((labels == int(np.argmax(sizes))).ravel())
    if n > cand_idx.size:
        raise StartLocationError(
            f"{world.walls.name}: asked for {n} start locations but the interior has only "
            f"{cand_idx.size} cells"
        )
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x0A1F]))
    flat = cand_idx[rng.permutation(cand_idx.size)[:n]]
    w = world.frame.shape[1]
    return np.stack([flat // w, flat % w], axis=1).astype(np.int64)


def public_starts(world: World, seed: int = 42) -> NDArray[np.int64]:
    """Every interior cell, in the order of the public code's start locations.

    The public code draws its starts as ``numpy.random.default_rng(seed).permutation`` of
    the flat indices of its interior cells, its grid indexed ``[x, y]`` (so the cells in
    column-major order here), and numbers them from 1: its start ``K`` is row ``K - 1``.
    With ``protocol.walls = "line"`` the interior is the public code's too, so the starts
    are its starts exactly.

    Returns
    -------
    ndarray of shape (N, 2), int64
        Cells ``(row, col)``, one per interior cell.

    """
    if not world.interior.any():
        raise StartLocationError(f"{world.walls.name}: the map has no interior to start in")
    by_column = world.interior.T
    order = np.random.default_rng(int(seed)).permutation(np.flatnonzero(by_column))
    cols, rows = np.unravel_index(order, by_column.shape)
    return np.stack([rows, cols], axis=1).astype(np.int64)


def start_cells(world: World, map_path: str | Path | None) -> NDArray[np.int64]:
    """Return the start cells of a map: from its starts file if present, else sampled.

    The paper protocol's starts (``protocol.starts = "farthest_point"``); the episode's
    starts rule picks among this, :func:`uniform_starts` and :func:`public_starts`
    (:mod:`darepro.sim.rules.environment`).
    """
    if map_path is not None:
        sp = starts_path_for(map_path)
        if sp.exists():
            return read_starts(sp, world)
    return farthest_point_starts(world)
