"""The maze environment (paper, Fig. 3c): corridors on a square lattice, thick walls.

The paper's maze has 1300 m2 of interior in a 49 x 49 m bounding box, "a relatively small
amount of loops, mostly consisting of dead-end branches of varying depth". darepro builds
one on an ``n x n`` lattice of square corridor cells:

1. A spanning tree of the lattice is grown with the *growing-tree* algorithm: from a random
   cell, repeatedly take an active cell (the newest one with probability
   ``newest_probability``, else a random one) and carve a passage to a random unvisited
   neighbour, retiring the cell when it has none. Mostly-newest gives long winding branches,
   random picks add short side branches, so dead ends come in all depths.
2. ``n_loops`` extra passages are opened between neighbours whose tree distance is at least
   ``min_loop_cells``, each closing one loop around a wall island.
3. The free space is the union of the cells and passages (corridors ``corridor_m`` wide),
   and the walls are its outline; the wall islands are hatched solid
   (:mod:`darepro.world.generators.geometry`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import box

from darepro.config import spec
from darepro.world.generators.geometry import check_seed, free_space_walls
from darepro.world.mapfile import WallMap

_STREAM = 0x3A2E
"""Seed-sequence key of the maze generator's random stream."""

_STEPS = ((0, 1), (1, 0), (0, -1), (-1, 0))
"""Lattice neighbours ``(d_row, d_col)``: east, north, west, south."""


@dataclass(frozen=True)
class MazeConfig:
    """Shape of the generated maze."""

    size_m: float = field(
        default=49.0, metadata=spec("side of the square bounding box", unit="m", gt=5.0)
    )
    n_cells: int = field(default=19, metadata=spec("lattice cells per side", ge=2, le=200))
    corridor_m: float = field(
        default=1.7, metadata=spec("corridor width", unit="m", ge=1.0, le=20.0)
    )
    newest_probability: float = field(
        default=0.75,
        metadata=spec("growing tree: chance to extend the newest branch", ge=0.0, le=1.0),
    )
    n_loops: int = field(default=6, metadata=spec("extra passages closing loops", ge=0))
    min_loop_cells: int = field(
        default=14,
        metadata=spec("shortest tree distance between the two ends of a loop", unit="cells", ge=2),
    )


def generate(seed: int, config: MazeConfig | None = None) -> WallMap:
    """Generate the maze for ``seed`` (see the module docstring).

    Parameters
    ----------
    seed : int
        Seed, ``0 <= seed < 2**63``.
    config : MazeConfig, optional

    Returns
    -------
    WallMap
        Quantized walls; bounding box ``[0, size_m]^2``.

    """
    cfg = config if config is not None else MazeConfig()
    edges = passages(seed, cfg)
    pitch = (cfg.size_m - cfg.corridor_m) / (cfg.n_cells - 1)
    c = cfg.corridor_m

    def cell_box(r: int, col: int) -> tuple[float, float, float, float]:
        return (col * pitch, r * pitch, col * pitch + c, r * pitch + c)

    boxes = [box(*cell_box(r, col)) for r in range(cfg.n_cells) for col in range(cfg.n_cells)]
    for (r0, c0), (r1, c1) in edges:
        a, b = cell_box(r0, c0), cell_box(r1, c1)
        boxes.append(box(min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3])))
    free = shapely.union_all(boxes).simplify(0.0)
    return free_space_walls(free, name=f"maze(seed={seed})")


Cell = tuple[int, int]
"""A lattice cell ``(row, col)``; row 0 is at the bottom (y = 0)."""


def passages(seed: int, config: MazeConfig | None = None) -> list[tuple[Cell, Cell]]:
    """Return the maze's passages: pairs of neighbouring lattice cells, tree edges first.

    Parameters
    ----------
    seed : int
    config : MazeConfig, optional

    Returns
    -------
    list of ((row, col), (row, col))
        ``n_cells**2 - 1`` spanning-tree passages in carving order, then the loop passages.

    """
    cfg = config if config is not None else MazeConfig()
    rng = np.random.default_rng(np.random.SeedSequence([check_seed(seed), _STREAM]))
    edges = _spanning_tree(cfg.n_cells, cfg.newest_probability, rng)
    return edges + _loop_edges(cfg.n_cells, edges, cfg.n_loops, cfg.min_loop_cells, rng)


def _spanning_tree(n: int, newest: float, rng: np.random.Generator) -> list[tuple[Cell, Cell]]:
    """Grow a spanning tree of the ``n x n`` lattice; return its edges in carving order."""
    visited = np.zeros((n, n), dtype=bool)
    start = (int(rng.integers(n)), int(rng.integers(n)))
    visited[start] = True
    active = [start]
    edges: list[tuple[Cell, Cell]] = []
    while active:
        i = len(active) - 1 if rng.random() < newest else int(rng.integers(len(active)))
        r, c = active[i]
        options = [
            (r + dr, c + dc)
            for dr, dc in _STEPS
            if 0 <= r + dr < n and 0 <= c + dc < n and not visited[r + dr, c + dc]
        ]
        if not options:
            active.pop(i)
            continue
        nxt = options[int(rng.integers(len(options)))]
        visited[nxt] = True
        edges.append(((r, c), nxt))
        active.append(nxt)
    return edges


def _loop_edges(
    n: int, edges: list[tuple[Cell, Cell]], n_loops: int, min_cells: int, rng: np.random.Generator
) -> list[tuple[Cell, Cell]]:
    """Pick up to ``n_loops`` non-tree passages joining cells far apart in the tree."""
    adj: dict[Cell, list[Cell]] = {(r, c): [] for r in range(n) for c in range(n)}
    for a, b in edges:
        adj[a].append(b)
        adj[b].append(a)
    used = {frozenset(e) for e in edges}
    candidates = [
        ((r, c), (r + dr, c + dc))
        for r in range(n)
        for c in range(n)
        for dr, dc in _STEPS[:2]
        if r + dr < n and c + dc < n and frozenset(((r, c), (r + dr, c + dc))) not in used
    ]
    out: list[tuple[Cell, Cell]] = []
    for j in rng.permutation(len(candidates)):
        if len(out) == n_loops:
            break
        a, b = candidates[int(j)]
        if _graph_distance(adj, a, b) >= min_cells:
            out.append((a, b))
            adj[a].append(b)
            adj[b].append(a)
    return out


def _graph_distance(adj: dict[Cell, list[Cell]], a: Cell, b: Cell) -> int:
    """Breadth-first distance from ``a`` to ``b`` in the passage graph."""
    dist = {a: 0}
    queue = deque([a])
    while queue:
        u = queue.popleft()
        if u == b:
            return dist[u]
        for v in adj[u]:
            if v not in dist:
                dist[v] = dist[u] + 1
                queue.append(v)
    return len(adj)
