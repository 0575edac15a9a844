"""Figures that describe an environment: size, interior area, loops, dead ends, passages.

All figures are computed from the ground-truth raster (:class:`~darepro.world.truth.World`,
0.25 m cells by default) except ``free_area_m2``, which is geometric. Each word has one
meaning, here, in ``darepro map-info``, ``show-map``, ``import-map`` and the docs:

* **interior** (``interior_area_m2``): interior cells times the cell area, the free cells
  that no wall touches, enclosed by walls. This is *the* interior area of darepro: the area
  the robot can come to know. It is smaller than the free area by about half a cell along
  every wall face.
* **free area** (``free_area_m2``): the area of the faces of the wall arrangement that
  contain interior cells (shapely ``polygonize`` of the noded walls), square metres: the
  free space the walls enclose, measured on the walls (for an image map, about its free
  pixels).
* ``loops``: the number of independent loops of the free space (its first Betti number):
  interior components minus the Euler number of the interior (8-connected foreground,
  4-connected holes), i.e. the number of wall islands a path can go around.
* ``dead_ends``: end points of the interior's skeleton after pruning spurs (see
  :func:`count_dead_ends`); a room with one door counts as one dead end.
* **passages** (:func:`passage_report`, :func:`narrow_places`): a square of 2 x 2 cells
  (0.5 m), moved one cell at a time along the axes, must reach every part of each interior
  component. Where it cannot (a passage narrower than two cells, a slit one cell wide),
  the robot's conservative map may never open the way, and what lies beyond may stay
  unexplored: each such place is listed (``narrow``).
* **pockets** (``pockets``): interior components that hold no start location; an episode
  from any start never sees them. Each is listed once, here only.
* ``grid_gaps`` (:func:`grid_gaps`): where the raster and the geometry disagree because a
  gap between walls is narrower than the grid can represent: a free face of the walls whose
  interior the raster splits into several components (a door the cells close), and interior
  components that lie in no closed face (an opening in the outer wall that the cells
  close) unless they are pockets, listed as such.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from skimage.measure import euler_number, label
from skimage.morphology import skeletonize

from darepro.world.truth import World

SPUR_RATIO = 2.0
"""A skeleton branch ending freely is a spur (pruned) when it is shorter than this many times
the wall clearance at the junction it leaves from: corner spurs of a room are about 1.4 times
that clearance long, a side corridor or a room behind a door much longer."""


@dataclass(frozen=True)
class PassageReport:
    """Whether every passage of the interior is at least two cells wide.

    Parameters
    ----------
    core_components : int
        4-connected components of the *core*: the union of all 2 x 2 blocks of interior
        cells. One per interior component when a 2 x 2-cell square sliding along the axes
        reaches all of its core.
    stranded_cells : int
        Interior cells that neither lie in the core nor touch it (8-neighbourhood): places
        the square cannot come next to, such as slits one cell wide.
    cut_off : int
        Core components beyond the first in each interior component: parts reached only
        through a passage narrower than two cells (a pocket is no narrow passage).

    """

    core_components: int
    stranded_cells: int
    cut_off: int = 0

    @property
    def ok(self) -> bool:
        """True when no part is cut off by a narrow passage and no cell is stranded."""
        return self.cut_off == 0 and self.stranded_cells == 0


@dataclass(frozen=True)
class Region:
    """A part of the interior, for reports: its size and one of its cells' centres.

    Parameters
    ----------
    cells : int
        Interior cells.
    area_m2 : float
        Their area, square metres.
    xy_m : tuple of float
        Centre of the region's first cell in row-major order, metres; for a part cut off
        by a narrow passage, of its cell nearest the rest (where the passage is).
    parts : int
        Raster components it consists of (1 for a component).

    """

    cells: int
    area_m2: float
    xy_m: tuple[float, float]
    parts: int = 1


@dataclass(frozen=True)
class MapInfo:
    """Summary figures of one map (see the module docstring); units in the names."""

    name: str
    n_segments: int
    bbox_m: tuple[float, float]
    bbox_xy_m: tuple[float, float, float, float]
    cell_size_m: float
    cells: tuple[int, int]
    interior_cells: int
    interior_area_m2: float
    free_area_m2: float
    interior_components: int
    loops: int
    dead_ends: int
    passages: PassageReport
    pockets: tuple[Region, ...] = ()
    grid_gaps: tuple[Region, ...] = ()
    narrow: tuple[Region, ...] = ()
    """Where the passage rule fails: parts cut off by a passage narrower than two cells
    (``parts`` 2) and groups of stranded cells (``parts`` 1); see :func:`narrow_places`."""

    def to_mapping(self) -> dict[str, Any]:
        """Return plain data (for JSON)."""
        return dataclasses.asdict(self)


def map_info(world: World, starts: NDArray[np.int64] | None = None) -> MapInfo:
    """Compute the :class:`MapInfo` of a world; ``starts`` (cells) finds unreachable parts."""
    xmin, ymin, xmax, ymax = world.walls.bbox
    interior = world.interior
    n_comp = int(label(interior, connectivity=2).max())
    pockets = unreachable_components(world, starts) if starts is not None else ()
    listed = {r.xy_m for r in pockets}
    gaps = tuple(r for r in grid_gaps(world) if r.parts > 1 or r.xy_m not in listed)
    return MapInfo(
        name=world.walls.name,
        n_segments=len(world.walls),
        bbox_m=(round(xmax - xmin, 6), round(ymax - ymin, 6)),
        bbox_xy_m=(xmin, ymin, xmax, ymax),
        cell_size_m=world.frame.cell_size,
        cells=world.frame.shape,
        interior_cells=int(interior.sum()),
        interior_area_m2=world.interior_area_m2,
        free_area_m2=free_area_m2(world),
        interior_components=n_comp,
        loops=count_loops(interior),
        dead_ends=count_dead_ends(interior, world.frame.cell_size),
        passages=passage_report(interior),
        pockets=pockets,
        grid_gaps=gaps,
        narrow=narrow_places(world),
    )


def _region(
    world: World, mask: NDArray[np.bool_], parts: int = 1, at: tuple[int, int] | None = None
) -> Region:
    first = at if at is not None else np.unravel_index(int(np.argmax(mask)), mask.shape)
    x, y = world.frame.center_of((int(first[0]), int(first[1]))).tolist()
    n = int(mask.sum())
    return Region(n, n * world.frame.cell_area, (round(x, 6), round(y, 6)), parts)


def unreachable_components(world: World, starts: NDArray[np.int64]) -> tuple[Region, ...]:
    """Return the interior components (8-connected) that hold none of ``starts``.

    Parameters
    ----------
    world : World
    starts : ndarray of shape (K, 2), int64
        Start cells ``(row, col)``.

    """
    labels = label(world.interior, connectivity=2)
    reached = {int(labels[int(r), int(c)]) for r, c in np.asarray(starts).reshape(-1, 2)}
    return tuple(
        _region(world, labels == k) for k in range(1, int(labels.max()) + 1) if k not in reached
    )


def grid_gaps(world: World) -> tuple[Region, ...]:
    """Return where a gap narrower than the grid makes the raster disagree with the walls.

    A closed free face of the walls (shapely ``polygonize``) whose interior cells fall into
    several raster components is one region (``parts`` > 1: a passage the cells close
    joins them); an interior component with no cell centre inside any closed face is one
    region (``parts`` = 1: the walls leave an opening to the outside that the cells close).

    Examples
    --------
    A 4 x 2 m box split by a wall with a 0.1 m door: one face, two raster rooms.

    >>> from darepro.config import GridConfig
    >>> from darepro.world.mapfile import WallMap
    >>> from darepro.world.truth import build_world
    >>> walls = WallMap(np.array([[0, 0, 4, 0], [4, 0, 4, 2], [4, 2, 0, 2], [0, 2, 0, 0],
    ...                           [2, 0, 2, 0.9], [2, 1.0, 2, 2.0]]))
    >>> [r.parts for r in grid_gaps(build_world(walls, GridConfig(), 4.5))]
    [2]

    """
    labels = label(world.interior, connectivity=2)
    rc = np.argwhere(world.interior)
    if rc.size == 0:
        return ()
    lines = shapely.linestrings(world.walls.segments.reshape(-1, 2, 2))
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.union_all(lines))))
    cell_face = np.full(len(rc), -1, dtype=np.int64)
    if faces.size:
        pts, hit = shapely.STRtree(faces).query(
            shapely.points(world.frame.center_of(rc)), predicate="within"
        )
        cell_face[pts] = hit
    comp = labels[rc[:, 0], rc[:, 1]]
    out = []
    for f in np.unique(cell_face[cell_face >= 0]):
        in_face = cell_face == f
        parts = np.unique(comp[in_face])
        if parts.size > 1:
            mask = np.zeros(world.interior.shape, dtype=bool)
            mask[rc[in_face, 0], rc[in_face, 1]] = True
            out.append(_region(world, mask, int(parts.size)))
    for k in np.unique(comp):
        if not (cell_face[comp == k] >= 0).any():
            out.append(_region(world, labels == k))
    return tuple(out)


def count_loops(free: NDArray[np.bool_]) -> int:
    """Return the number of independent loops of a free region (its first Betti number).

    Parameters
    ----------
    free : ndarray of shape (H, W), bool
        8-connected foreground.

    Examples
    --------
    A ring around one wall cell has one loop; a filled square none:

    >>> ring = np.ones((3, 3), bool); ring[1, 1] = False
    >>> count_loops(np.pad(ring, 1)), count_loops(np.pad(np.ones((3, 3), bool), 1))
    (1, 0)

    """
    n = int(label(free, connectivity=2).max())
    return n - int(euler_number(free, connectivity=2))


def passage_report(interior: NDArray[np.bool_]) -> PassageReport:
    """Check that a 2 x 2-cell square can reach every part of the interior.

    Parameters
    ----------
    interior : ndarray of shape (H, W), bool

    Returns
    -------
    PassageReport

    Examples
    --------
    Two 3 x 3 rooms joined by a door two cells wide pass; one cell wide, they do not:

    >>> g = np.zeros((5, 9), bool); g[1:4, 1:4] = g[1:4, 5:8] = True
    >>> g[2:4, 4] = True; passage_report(g).ok
    True
    >>> g[3, 4] = False; passage_report(g)
    PassageReport(core_components=2, stranded_cells=0, cut_off=1)

    """
    core, stranded, cut = _passage_masks(interior)
    n_core = int(label(core, connectivity=1).max())
    return PassageReport(
        core_components=n_core, stranded_cells=int(stranded.sum()), cut_off=len(cut)
    )


def _passage_masks(
    interior: NDArray[np.bool_],
) -> tuple[
    NDArray[np.bool_],
    NDArray[np.bool_],
    list[tuple[NDArray[np.bool_], NDArray[np.bool_]]],
]:
    """Return the core, the stranded cells and the cut-off core parts of ``interior``.

    A cut-off part is a 4-connected core component other than the largest of its interior
    component (8-connected), with the interior cells next to it; each comes with that
    largest core component, the part it is cut off from.
    """
    core = ndimage.binary_opening(interior, structure=np.ones((2, 2), dtype=bool))
    eight = np.ones((3, 3), dtype=bool)
    near = ndimage.binary_dilation(core, structure=eight)
    comp = label(interior, connectivity=2)
    parts = label(core, connectivity=1)
    cut = []
    for k in range(1, int(comp.max()) + 1):
        ids, sizes = np.unique(parts[(comp == k) & core], return_counts=True)
        order = ids[np.argsort(-sizes, kind="stable")]
        for i in order[1:]:
            grown = ndimage.binary_dilation(parts == i, structure=eight)
            cut.append((grown & interior, parts == order[0]))
    return core, interior & ~near, cut


def narrow_places(world: World) -> tuple[Region, ...]:
    """Return where the passage rule fails, as regions: cut-off parts, then stranded cells.

    A cut-off part (``parts`` 2) is reached only through a passage narrower than two cells;
    a group of stranded cells (8-connected, ``parts`` 1) is a slit or corner that a 2 x 2
    square cannot come next to. The robot's conservative map may never open either.
    """
    _core, stranded, cut = _passage_masks(world.interior)
    out = [_region(world, m, 2, at=_passage_cell(m, main)) for m, main in cut]
    groups = label(stranded, connectivity=2)
    out += [_region(world, groups == k) for k in range(1, int(groups.max()) + 1)]
    return tuple(out)


def _passage_cell(part: NDArray[np.bool_], main: NDArray[np.bool_]) -> tuple[int, int]:
    """Return the cell of ``part`` nearest ``main``: where the narrow passage to it is.

    >>> part = np.zeros((3, 6), bool); part[:, 4:] = True
    >>> main = np.zeros((3, 6), bool); main[:, :2] = True
    >>> _passage_cell(part, main)
    (0, 4)
    """
    far = ndimage.distance_transform_edt(~main)
    far = np.where(part, far, np.inf)
    r, c = np.unravel_index(int(np.argmin(far)), far.shape)
    return int(r), int(c)


def free_area_m2(world: World) -> float:
    """Return the geometric area of the wall faces that hold interior cells, square metres."""
    lines = shapely.linestrings(world.walls.segments.reshape(-1, 2, 2))
    noded = shapely.union_all(lines)
    faces = shapely.get_parts(shapely.polygonize(shapely.get_parts(noded)))
    if faces.size == 0:
        return 0.0
    rc = np.argwhere(world.interior)
    xy = world.frame.center_of(rc)
    tree = shapely.STRtree(faces)
    hits = tree.query(shapely.points(xy), predicate="within")[1]
    return float(shapely.area(faces[np.unique(hits)]).sum())


def count_dead_ends(interior: NDArray[np.bool_], cell_size: float = 1.0) -> int:
    """Return the number of dead ends: end points of the pruned skeleton of ``interior``.

    The skeleton (scikit-image ``skeletonize``) is pruned repeatedly: a branch from an end
    point to a junction is removed when it is shorter than :data:`SPUR_RATIO` times the
    distance from the junction to the nearest non-interior cell. What is left ends only in
    side corridors, rooms behind a door and other places the robot has to turn back from.

    Parameters
    ----------
    interior : ndarray of shape (H, W), bool
    cell_size : float
        Side of a cell, metres (lengths and distances are compared in cells either way).

    Examples
    --------
    A corridor with a long side branch has three dead ends:

    >>> g = np.zeros((13, 41), bool); g[1:4, 1:40] = True; g[1:12, 19:22] = True
    >>> count_dead_ends(g)
    3

    """
    del cell_size  # the pruning rule is scale free
    skel = skeletonize(np.array(interior, dtype=bool))
    dist = ndimage.distance_transform_edt(interior)
    changed = True
    while changed:
        changed = False
        for end in _end_points(skel):
            branch, junction = _trace(skel, end)
            if junction is None:
                continue  # an isolated segment: both ends count
            length = _path_length([*branch, junction])
            if length < SPUR_RATIO * dist[junction]:
                rows, cols = zip(*branch, strict=True)
                skel[list(rows), list(cols)] = False
                changed = True
    return len(_end_points(skel))


_RING = ((0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1))
"""The 8 neighbours in circular order, for crossing numbers."""


def _crossings(skel: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Count the separate runs of skeleton pixels around each pixel (0 off the skeleton)."""
    p = np.pad(skel, 1)
    ring = [p[1 + dr : p.shape[0] - 1 + dr, 1 + dc : p.shape[1] - 1 + dc] for dr, dc in _RING]
    runs = np.zeros(skel.shape, dtype=np.int64)
    for k in range(len(ring)):
        runs += ring[k] & ~ring[k - 1]  # 0 -> 1 transitions going round
    return np.where(skel, runs, 0)


def _end_points(skel: NDArray[np.bool_]) -> list[tuple[int, int]]:
    rows, cols = np.nonzero(_crossings(skel) == 1)
    return [(int(r), int(c)) for r, c in zip(rows, cols, strict=True)]


def _trace(
    skel: NDArray[np.bool_], end: tuple[int, int]
) -> tuple[list[tuple[int, int]], tuple[int, int] | None]:
    """Walk from an end point to the first junction; return the branch and the junction."""
    h, w = skel.shape
    seen = {end}
    branch = [end]
    cur = end
    while True:
        nbrs = [
            (cur[0] + dr, cur[1] + dc)
            for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, -1), (-1, 1))
            if 0 <= cur[0] + dr < h and 0 <= cur[1] + dc < w and skel[cur[0] + dr, cur[1] + dc]
        ]
        new = [q for q in nbrs if q not in seen]
        if not new:
            return branch, None
        nxt = new[0]  # 4-neighbours come first, so a staircase is walked pixel by pixel
        if _is_junction(skel, nxt):
            return branch, nxt
        seen.add(nxt)
        branch.append(nxt)
        cur = nxt


def _is_junction(skel: NDArray[np.bool_], rc: tuple[int, int]) -> bool:
    r, c = rc
    window = np.zeros((3, 3), dtype=bool)
    r0, c0 = max(r - 1, 0), max(c - 1, 0)
    sub = skel[r0 : r + 2, c0 : c + 2]
    window[
        r0 - (r - 1) : r0 - (r - 1) + sub.shape[0], c0 - (c - 1) : c0 - (c - 1) + sub.shape[1]
    ] = sub
    return bool(_crossings(window)[1, 1] >= 3)


def _path_length(path: list[tuple[int, int]]) -> float:
    a = np.asarray(path, dtype=np.float64)
    if len(a) < 2:
        return 0.0
    return float(np.hypot(*np.diff(a, axis=0).T).sum())


__all__ = [
    "MapInfo",
    "PassageReport",
    "Region",
    "count_dead_ends",
    "count_loops",
    "free_area_m2",
    "grid_gaps",
    "map_info",
    "narrow_places",
    "passage_report",
    "unreachable_components",
]
