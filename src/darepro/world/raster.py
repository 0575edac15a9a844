"""Occupancy images as the simulator's walls: :func:`raster_walls` and its inverse.

An image map (:mod:`darepro.world.mapserver` reads map_server YAML files, PGM and PNG
images) becomes wall segments as :func:`raster_walls` describes: the image's edge bounds
the world, the interior is judged on the simulator's grid, genuine leaks are named.
:func:`walls_to_image` rasterises walls back into a map_saver image. The reading API is
re-exported here (``from darepro.world.raster import read_raster, write_map_server``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from darepro.config import GridConfig
from darepro.errors import ConfigError, MapFileError, short_repr
from darepro.world.images import read_image
from darepro.world.leaks import (
    LEAK_PROBE_M,
    MAX_CLOSE_GAPS_PX,
    MAX_CLOSE_SHARE,
    Closure,
    Gap,
    leak_gaps,
    leak_notes,
    measure_closure,
    refuse_closure,
)
from darepro.world.mapfile import WallMap
from darepro.world.mapserver import (
    DEFAULT_FREE_THRESH,
    DEFAULT_OCCUPIED_THRESH,
    FREE,
    IMAGE_SUFFIXES,
    MAX_RESOLUTION_M,
    MIN_RESOLUTION_M,
    MODES,
    OCCUPIED,
    UNKNOWN,
    YAML_KEYS,
    YAML_SUFFIXES,
    OccupancyRaster,
    check_resolution,
    is_raster_path,
    map_server_number,
    occupancy_values,
    read_map_yaml,
    write_map_server,
)

__all__ = [
    "DEFAULT_FREE_THRESH",
    "DEFAULT_OCCUPIED_THRESH",
    "FREE",
    "IMAGE_SUFFIXES",
    "LEAK_PROBE_M",
    "MAX_CLOSE_GAPS_PX",
    "MAX_CLOSE_SHARE",
    "MAX_RESOLUTION_M",
    "MIN_RESOLUTION_M",
    "MODES",
    "OCCUPIED",
    "UNKNOWN",
    "YAML_KEYS",
    "YAML_SUFFIXES",
    "Closure",
    "Gap",
    "OccupancyRaster",
    "RasterImport",
    "RasterOptions",
    "check_resolution",
    "decimal_places",
    "is_raster_path",
    "map_server_number",
    "occupancy_values",
    "raster_walls",
    "read_map_yaml",
    "read_raster",
    "walls_to_image",
    "write_map_server",
]

MIN_OBSTACLE_M2 = 0.01
"""Default speck size: solid blobs (occupied or unknown) smaller than this area (a 10 cm
square; 4 pixels at 0.05 m, 11 at 0.03 m) inside free space are removed as sensor noise."""

HATCH_M = 0.2
"""Spacing of the hatch lines drawn across solid islands, below the 0.25 m grid cell, so
that no free cell of the simulator's raster is enclosed inside an island."""

MAX_CLOSE_GAPS_M = 10.0
"""Widest gap ``--close-gaps`` closes, metres (in pixels: :data:`MAX_CLOSE_GAPS_PX`)."""


@dataclass(frozen=True)
class RasterOptions:
    """How an occupancy image becomes walls (see :func:`raster_walls`).

    Parameters
    ----------
    resolution_m : float or None
        Metres per pixel of a bare image (a YAML file carries its own; giving both is an
        error unless they agree).
    origin : tuple of float or None
        ``(x, y, yaw)`` of a bare image's lower-left pixel; default ``(0, 0, 0)``.
    unknown : "wall" or "free"
        What unknown pixels are: walls (default; a map's unknown margin closes it) or free.
    min_obstacle_m2 : float
        Solid blobs smaller than this are removed (:data:`MIN_OBSTACLE_M2`); 0 keeps all.
    close_gaps_m : float
        Close gaps in the walls up to this width, metres; 0 (default) closes none (a gap up
        to 1 m through which the interior reaches the image's edge is named in a note; the
        map opens, the image's edge bounding the world). A closure that would remove more
        than :data:`MAX_CLOSE_SHARE` of the interior is refused (:mod:`darepro.world.leaks`).
    force_close_gaps : bool
        Close them even when that removes more than :data:`MAX_CLOSE_SHARE` of the interior.
    interior_at : tuple of float or None
        A point (metres) inside the interior; default: the free region of the map's start
        locations (``NAME.starts.csv`` beside it), else the largest one.
    grid : GridConfig
        The simulator's grid: the interior and its leaks are judged on its cells, and its
        cell budget bounds the image before it is decoded.

    """

    resolution_m: float | None = None
    origin: tuple[float, float, float] | None = None
    unknown: Literal["wall", "free"] = "wall"
    min_obstacle_m2: float = MIN_OBSTACLE_M2
    close_gaps_m: float = 0.0
    interior_at: tuple[float, float] | None = None
    force_close_gaps: bool = False
    grid: GridConfig = field(default_factory=GridConfig)

    def __post_init__(self) -> None:
        if self.resolution_m is not None:
            check_resolution(self.resolution_m, "--resolution")
        if self.origin is not None and (
            len(self.origin) != 3 or not all(math.isfinite(v) for v in self.origin)
        ):
            raise ConfigError(
                f"--origin: {short_repr(self.origin)} is not three finite numbers x,y,yaw"
            )
        if self.unknown not in ("wall", "free"):
            raise ConfigError(f"--unknown: {short_repr(self.unknown)}; expected 'wall' or 'free'")
        v = self.min_obstacle_m2
        if not (math.isfinite(v) and v >= 0):
            raise ConfigError(f"--min-obstacle: {v!r}; expected a finite area >= 0 m²")
        v = self.close_gaps_m
        if not (math.isfinite(v) and 0 <= v <= MAX_CLOSE_GAPS_M):
            raise ConfigError(
                f"--close-gaps: {v!r}; expected a width from 0 to {MAX_CLOSE_GAPS_M:g} m"
            )
        if self.force_close_gaps and self.close_gaps_m == 0:
            raise ConfigError("--force-close-gaps: only used with --close-gaps W (metres)")
        if self.interior_at is not None and (
            len(self.interior_at) != 2 or not all(math.isfinite(v) for v in self.interior_at)
        ):
            raise ConfigError(
                f"--interior-at: {short_repr(self.interior_at)}; expected two finite numbers X,Y "
                "(metres)"
            )


def read_raster(path: str | Path, options: RasterOptions | None = None) -> OccupancyRaster:
    """Read a map_server YAML file (with its image) or a bare PGM/PNG image.

    The YAML is read with the guards of a config file (:func:`darepro.config.load_yaml`:
    a repeated key is an error, an alias bomb is never expanded into a message), its
    numbers as map_server reads them (``5e-2`` is a number, although YAML 1.1 makes it a
    string). The image's header is checked against the grid budget
    (``options.grid.max_cells``: its pixels, and the simulator's cells over its extent)
    before it is decoded.

    Raises
    ------
    MapFileError
        Naming the file: missing or unreadable file, YAML that is not a mapping, a missing,
        unknown, repeated or ill-typed key, thresholds out of order, an unknown mode, a
        resolution outside :data:`MIN_RESOLUTION_M` .. :data:`MAX_RESOLUTION_M`, an image
        that cannot be decoded or is over the budget, or a bare image without a resolution.

    """
    opts = options or RasterOptions()
    p = Path(path)
    if p.suffix.lower() in YAML_SUFFIXES:
        meta = read_map_yaml(p)
        if opts.resolution_m is not None and opts.resolution_m != meta["resolution"]:
            raise MapFileError(
                str(p),
                None,
                f"--resolution {opts.resolution_m:g} contradicts the file's resolution "
                f"{meta['resolution']:g}; leave --resolution out for a YAML map",
            )
        if opts.origin is not None and tuple(opts.origin) != tuple(meta["origin"]):
            raise MapFileError(
                str(p),
                None,
                f"--origin {opts.origin} contradicts the file's origin {meta['origin']}; "
                "leave --origin out for a YAML map",
            )
        image = Path(meta["image"])
        if not image.is_absolute():
            image = p.parent / image
        name = str(p)
    elif p.suffix.lower() in IMAGE_SUFFIXES:
        if opts.resolution_m is None:
            raise MapFileError(
                str(p),
                None,
                "an image map needs its resolution: pass --resolution M (metres per pixel), "
                "or use a map_server YAML file that names the image",
            )
        meta = {
            "resolution": opts.resolution_m,
            "origin": list(opts.origin or (0.0, 0.0, 0.0)),
            "negate": False,
            "occupied_thresh": DEFAULT_OCCUPIED_THRESH,
            "free_thresh": DEFAULT_FREE_THRESH,
            "mode": "trinary",
        }
        image = p
        name = str(p)
    else:
        raise MapFileError(
            str(p),
            None,
            f"unknown map file type {short_repr(p.suffix)}; expected one of .csv, .yaml, .yml, "
            ".pgm, .png",
        )
    pixels, alpha = read_image(image, name, meta["resolution"], opts.grid)
    values = occupancy_values(
        pixels,
        alpha,
        mode=meta["mode"],
        negate=meta["negate"],
        occupied_thresh=meta["occupied_thresh"],
        free_thresh=meta["free_thresh"],
    )
    values.setflags(write=False)
    ox, oy, yaw = (float(v) for v in meta["origin"])
    return OccupancyRaster(
        values=values,
        resolution_m=float(meta["resolution"]),
        origin=(ox, oy, yaw),
        mode=meta["mode"],
        occupied_thresh=float(meta["occupied_thresh"]),
        free_thresh=float(meta["free_thresh"]),
        path=name,
    )


@dataclass(frozen=True, eq=False)
class RasterImport:
    """The result of :func:`raster_walls`.

    Parameters
    ----------
    walls : WallMap
        Boundary segments of the interior (collinear pixel edges merged) plus hatch lines
        across solid islands.
    interior : ndarray of shape (H, W), bool
        The interior pixels (image order).
    raster : OccupancyRaster
    n_boundary, n_hatch : int
        Segments of the interior's boundary and of the hatching.
    specks_removed : int
        Solid blobs removed as specks.
    gaps_closed : list of Gap
        Gaps closed (with ``close_gaps_m > 0``).
    leaks : list of Gap
        Gaps up to :data:`LEAK_PROBE_M` wide through which the interior reaches the image's
        edge, left open (``--close-gaps`` closes them).
    edge_m : float
        Length of the image's edge that the interior reaches, metres: there the edge of the
        image is the edge of the world, as in map_server.
    closure : Closure or None
        What closing the gaps does: the closure made (``gaps_closed``), else the one that
        would close ``leaks`` (what it would remove), else None.
    interior_m2 : float
        The interior as the simulator's cells hold it (the free pixels whose centre lies in
        an interior cell), square metres.

    """

    walls: WallMap
    interior: NDArray[np.bool_]
    raster: OccupancyRaster
    n_boundary: int
    n_hatch: int
    specks_removed: int
    gaps_closed: list[Gap] = field(default_factory=list)
    leaks: list[Gap] = field(default_factory=list)
    edge_m: float = 0.0
    closure: Closure | None = None
    interior_m2: float = 0.0

    @property
    def free_area_m2(self) -> float:
        """The free area the walls enclose: the interior's free pixels, square metres."""
        return float(self.interior.sum()) * self.raster.resolution_m**2

    def notes(self) -> list[str]:
        """Return what a user should know about the interior's bounds, one line each (or none).

        The same lines are :attr:`walls`' ``notes``, which every command prints.
        """
        return list(self.walls.notes)


def raster_walls(
    raster: OccupancyRaster,
    options: RasterOptions | None = None,
    seeds: list[tuple[float, float]] | None = None,
) -> RasterImport:
    """Turn an occupancy image into the walls of the simulator's world.

    1. *Solid* pixels are the occupied ones and, unless ``options.unknown == "free"``, the
       unknown ones. The image's edge bounds the world, as in map_server: free pixels at
       the edge get a wall along it.
    2. *Specks*: solid 8-connected blobs with an area below ``options.min_obstacle_m2``
       become free.
    3. *Interior*, judged on the simulator's grid (``options.grid``): the free pixels' walls
       are rasterised as the episode rasterises walls, and the interior is the 8-connected
       component of free cells that holds ``options.interior_at`` (else the points
       ``seeds``, the map's start locations; else the largest component), with the free
       pixels nearest its cells (within a cell's diagonal of them, 4-connected to them). A
       gap the cells close (narrower than about a cell) thus joins nothing: the free
       pixels behind it that lie nearer another component's cells, or farther than that
       from any free cell, are left out, a wall drawn between; those left in hold no free
       cell of the simulator (a thin strip outside a wall may keep a wall of its own).
    4. *Leaks* (:mod:`darepro.world.leaks`): where the interior reaches the image's edge
       through gaps up to :data:`LEAK_PROBE_M` wide (found by closing the non-interior
       pixels, and leading to free cells; those narrower than a cell are SLAM noise the
       cells close, not named), they are named (:attr:`RasterImport.leaks`) with what
       closing them would remove; with ``options.close_gaps_m > 0`` every such gap up to
       that width is closed instead (the pixels on the interior's side become wall) and
       the interior judged again, unless that removes more than :data:`MAX_CLOSE_SHARE`
       of it (refused without ``options.force_close_gaps``).
    5. *Walls*: the edges between interior and non-interior pixels, exact pixel
       boundaries, with collinear neighbouring edges merged into one segment. Islands of
       non-interior pixels inside the interior (pillars, furniture) are also hatched every
       :data:`HATCH_M`, so that no free cell of the 0.25 m raster lies inside them.

    Raises
    ------
    MapFileError
        Naming the file: no free pixel or no free cell of the simulator, ``interior_at``
        outside the image, not free, or in free space narrower than a cell.
    ConfigError
        A ``close_gaps_m`` that would remove more than :data:`MAX_CLOSE_SHARE` of the
        interior, without ``force_close_gaps`` (naming the area).

    """
    opts = options or RasterOptions()
    res = raster.resolution_m
    g = math.ceil(opts.close_gaps_m / res - 1e-9)
    if g > MAX_CLOSE_GAPS_PX:
        raise ConfigError(
            f"--close-gaps: {opts.close_gaps_m:g} m is {g} pixels at {res:g} m per pixel; "
            f"expected at most {MAX_CLOSE_GAPS_PX} pixels"
        )
    occ, _free, unknown = raster.states()
    solid = occ | unknown if opts.unknown == "wall" else occ.copy()
    specks = 0
    if opts.min_obstacle_m2 > 0:
        labels, n = ndimage.label(solid, structure=np.ones((3, 3), bool))
        if n:
            sizes = np.bincount(labels.ravel(), minlength=n + 1)
            small = sizes * res * res < opts.min_obstacle_m2
            small[0] = False
            solid &= ~small[labels]
            specks = int(small.sum())
    free = ~solid
    if not free.any():
        raise MapFileError(raster.path, None, "the map has no free pixels")
    points = _seed_pixels(raster, free, opts, seeds or [])
    region, core = _grid_region(raster, free, points, opts)
    gaps: list[Gap] = []
    leaks: list[Gap] = []
    closure: Closure | None = None
    cell = opts.grid.cell_size_m
    if _touches_edge(region):
        width = opts.close_gaps_m if opts.close_gaps_m > 0 else LEAK_PROBE_M
        found, inner = leak_gaps(raster, region, core, width, points, cell)
        if found and opts.close_gaps_m > 0 and inner is not None:
            sealed, sealed_core = _grid_region(raster, inner, points, opts)
            closure = measure_closure(raster, opts.close_gaps_m, found, core, sealed_core)
            if not closure.small and not opts.force_close_gaps:
                raise refuse_closure(raster.path, closure)
            gaps, region, core = found, sealed, sealed_core
        elif found:
            leaks = found
            closure = _what_closing_removes(raster, region, core, found, points, opts)
    edge_px = (
        int(region[0].sum() + region[-1].sum() + region[:, 0].sum() + region[:, -1].sum())
        if _touches_edge(region)
        else 0
    )
    notes = leak_notes(
        raster.path,
        leaks,
        edge_px * res,
        closure if leaks else None,
        closure if gaps else None,
        opts.close_gaps_m,
    )
    segments, n_boundary, n_hatch = _walls_of(raster, region)
    return RasterImport(
        walls=WallMap(segments, name=raster.path, notes=tuple(notes)),
        interior=region,
        raster=raster,
        n_boundary=n_boundary,
        n_hatch=n_hatch,
        specks_removed=specks,
        gaps_closed=gaps,
        leaks=leaks,
        edge_m=edge_px * res,
        closure=closure,
        interior_m2=float(core.sum()) * res * res,
    )


def _what_closing_removes(
    raster: OccupancyRaster,
    region: NDArray[np.bool_],
    core: NDArray[np.bool_],
    leaks: list[Gap],
    points: list[tuple[int, int]],
    opts: RasterOptions,
) -> Closure | None:
    """Measure the closure ``--close-gaps W`` would make, ``W`` the widest of ``leaks``.

    It is the very closure that option makes (the same gaps found at ``W``, sealed, the
    interior judged again), so what a note says it removes is what it would remove.
    """
    width = max(g.width_m for g in leaks)
    found, inner = leak_gaps(raster, region, core, width, points, opts.grid.cell_size_m)
    if not found or inner is None:
        return None
    _, closed_core = _grid_region(raster, inner, points, opts)
    return measure_closure(raster, width, found, core, closed_core)


_FOUR = ndimage.generate_binary_structure(2, 1)
_EIGHT = np.ones((3, 3), bool)


def _touches_edge(mask: NDArray[np.bool_]) -> bool:
    return bool(mask[0, :].any() or mask[-1, :].any() or mask[:, 0].any() or mask[:, -1].any())


def _seed_pixels(
    raster: OccupancyRaster,
    free: NDArray[np.bool_],
    opts: RasterOptions,
    seeds: list[tuple[float, float]],
) -> list[tuple[int, int]]:
    """Return the pixels the interior must hold: ``interior_at``'s (checked), else the seeds'.

    Start locations outside the image or on solid pixels are left out here; the start
    checker names them when the episode reads them.
    """
    h, w = raster.shape
    if opts.interior_at is not None:
        x, y = opts.interior_at
        r, c = raster.pixel_of(x, y)
        if not (0 <= r < h and 0 <= c < w):
            raise MapFileError(
                raster.path, None, f"interior point x={x:g}, y={y:g} m lies outside the image"
            )
        if not free[r, c]:
            raise MapFileError(
                raster.path,
                None,
                f"interior point x={x:g}, y={y:g} m (pixel row {r}, column {c}) is not free",
            )
        return [(r, c)]
    out = []
    for x, y in seeds:
        r, c = raster.pixel_of(x, y)
        if 0 <= r < h and 0 <= c < w and free[r, c]:
            out.append((r, c))
    return out


def _cell_labels_of_pixels(
    raster: OccupancyRaster, labels: NDArray[np.int32], frame: Any
) -> NDArray[np.int32]:
    """Return, for each pixel, the label of the grid cell holding its centre (0 off the grid)."""
    h, w = raster.shape
    res = raster.resolution_m
    u = (np.arange(w, dtype=np.float64) + 0.5) * res
    v = (h - np.arange(h, dtype=np.float64) - 0.5) * res
    if raster.origin[2] == 0.0:  # separable: the cell column depends on the pixel column only
        ox, oy = raster.origin[0], raster.origin[1]
        cc = np.floor((ox + u - frame.origin_xy[0]) / frame.cell_size).astype(np.int64)
        rr = np.floor((oy + v - frame.origin_xy[1]) / frame.cell_size).astype(np.int64)
        rows, cols = np.broadcast_arrays(rr[:, None], cc[None, :])
    else:
        uu, vv = np.meshgrid(u, v)
        rc = frame.cell_of(raster.to_world(uu, vv))
        rows, cols = rc[..., 0], rc[..., 1]
    inside = (rows >= 0) & (rows < labels.shape[0]) & (cols >= 0) & (cols < labels.shape[1])
    out = np.zeros((h, w), dtype=np.int32)
    out[inside] = labels[rows[inside], cols[inside]]
    return out


def _grid_region(
    raster: OccupancyRaster,
    free: NDArray[np.bool_],
    points: list[tuple[int, int]],
    opts: RasterOptions,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Return the interior pixels as judged on the simulator's grid, and their core.

    The core is the free pixels whose centre lies in a free interior cell of the chosen
    component(s); the interior adds the free pixels nearest to them (next to walls, where
    the cells touch a wall), 4-connected to the core.
    """
    from darepro.world.truth import frame_for, interior_mask, rasterize_segments

    segs, _, _ = _walls_of(raster, free)
    walls = WallMap(segs, name=raster.path)
    frame = frame_for(walls, opts.grid)
    cells = interior_mask(rasterize_segments(walls.segments, frame))
    labels, n = ndimage.label(cells, structure=_EIGHT)
    s = opts.grid.cell_size_m
    if n == 0:
        raise MapFileError(
            raster.path,
            None,
            f"no free {s:g} m cell of the simulator fits in the map's free space (its free "
            "regions are all narrower than a cell); expected a floor plan at its true scale "
            "(check the resolution)",
        )
    pixlab = _cell_labels_of_pixels(raster, labels.astype(np.int32), frame)
    pixlab[~free] = 0
    core_all = pixlab > 0
    if not core_all.any():  # pragma: no cover - a free cell always holds a pixel centre
        raise MapFileError(raster.path, None, f"no pixel lies in a free {s:g} m cell")
    nearest = pixlab
    if (free & ~core_all).any():
        # a free pixel next to a wall is within a cell's diagonal of a free cell's pixels;
        # one farther lies in free space narrower than a cell (a sliver behind a gap the
        # cells close), where no cell of the simulator is free: it is left out
        dist, idx = ndimage.distance_transform_edt(~core_all, return_indices=True)
        near = dist <= math.sqrt(2.0) * s / raster.resolution_m + 1.0
        nearest = np.where(core_all, pixlab, np.where(near, pixlab[idx[0], idx[1]], 0))
        del dist, idx
    if points:
        chosen = np.unique([int(nearest[r, c]) for r, c in points])
    else:
        sizes = np.bincount(labels.ravel(), minlength=n + 1)
        sizes[0] = 0
        chosen = np.array([int(np.argmax(sizes))])
    core = core_all & np.isin(pixlab, chosen)
    cand = free & np.isin(nearest, chosen)
    parts, _ = ndimage.label(cand, structure=_FOUR)
    keep = np.unique(parts[core])
    region = np.isin(parts, keep[keep > 0])
    if opts.interior_at is not None and not all(region[r, c] for r, c in points):
        r, c = points[0]
        x, y = opts.interior_at
        raise MapFileError(
            raster.path,
            None,
            f"interior point x={x:g}, y={y:g} m (pixel row {r}, column {c}) lies in free "
            f"space that holds no free {s:g} m cell of the simulator; expected a point in a "
            "room",
        )
    return np.asarray(region), np.asarray(core)


def _runs(
    edges: NDArray[np.bool_],
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Return ``(line, start, stop)`` of the runs of True along axis 1 (stop exclusive)."""
    padded = np.zeros((edges.shape[0], edges.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = edges
    d = np.diff(padded, axis=1)
    ls, starts = np.nonzero(d == 1)
    _, stops = np.nonzero(d == -1)
    return ls.astype(np.int64), starts.astype(np.int64), stops.astype(np.int64)


def _walls_of(
    raster: OccupancyRaster, interior: NDArray[np.bool_]
) -> tuple[NDArray[np.float64], int, int]:
    h, w = interior.shape
    padded = np.zeros((h + 2, w + 2), dtype=bool)
    padded[1:-1, 1:-1] = interior
    # In half pixels from the image's lower-left corner: horizontal edge lines k = 0..h lie
    # between image rows k-1 and k, at v = 2 (h - k); vertical lines j = 0..w at u = 2 j.
    horiz = padded[:-1, 1:-1] != padded[1:, 1:-1]  # (h + 1, w)
    k, c0, c1 = _runs(horiz)
    v = 2 * (h - k)
    hseg = np.stack([2 * c0, v, 2 * c1, v], axis=1)
    vert = padded[1:-1, :-1] != padded[1:-1, 1:]  # (h, w + 1)
    j, r0, r1 = _runs(vert.T)
    vseg = np.stack([2 * j, 2 * (h - r0), 2 * j, 2 * (h - r1)], axis=1)
    boundary = np.concatenate([hseg, vseg], axis=0)
    # Hatch the islands: non-interior 8-connected regions that do not touch the edge.
    holes, n = ndimage.label(~interior, structure=np.ones((3, 3), bool))
    hatch = np.zeros((0, 4), dtype=np.int64)
    if n > 1:
        edge = np.unique(np.concatenate([holes[0], holes[-1], holes[:, 0], holes[:, -1]]))
        island = (holes > 0) & ~np.isin(holes, edge)
        step = max(1, math.floor(HATCH_M / raster.resolution_m + 1e-9))
        rows = np.arange(step // 2, h, step)
        hr, hc0, hc1 = _runs(island[rows])
        hv = 2 * (h - rows[hr]) - 1
        hatch = np.stack([2 * hc0, hv, 2 * hc1, hv], axis=1)
    allseg = np.concatenate([boundary, hatch], axis=0).astype(np.int64)
    a = _half_pixels_to_world(raster, allseg[:, 0], allseg[:, 1])
    b = _half_pixels_to_world(raster, allseg[:, 2], allseg[:, 3])
    return np.ascontiguousarray(np.concatenate([a, b], axis=1)), len(boundary), len(hatch)


def decimal_places(*values: float, most: int = 9) -> int | None:
    """Return the fewest decimal places that write every value exactly, or None (> ``most``).

    Of the value's shortest round-trip form (``repr``): 0.05 has 2, -0.5 has 1, 1e-05 has 5.

    >>> decimal_places(0.05, -0.5), decimal_places(1 / 3)
    (2, None)
    """
    from decimal import Decimal

    d = 0
    for v in values:
        exp = Decimal(repr(float(v))).as_tuple().exponent
        if not isinstance(exp, int):
            return None
        d = max(d, -exp)
    return d if d <= most else None


def _half_pixels_to_world(
    raster: OccupancyRaster, u2: NDArray[np.int64], v2: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Map image-frame half pixels (``u2`` right, ``v2`` up) to map-frame metres.

    Without yaw, and when the resolution and the origin are short decimals (0.05 and -0.5,
    as map_saver writes them), each coordinate is the float nearest to its exact decimal
    value, computed as one division of integers: a CSV of the walls then reads ``12.7``,
    not ``12.700000000000001``.
    """
    res = raster.resolution_m
    ox, oy, yaw = raster.origin
    d = decimal_places(res, ox, oy) if yaw == 0.0 else None
    if d is not None:
        scale = 10**d
        r_i, ox_i, oy_i = (round(v * scale) for v in (res, ox, oy))
        big = max(abs(ox_i), abs(oy_i)) + r_i * int(max(u2.max(initial=0), v2.max(initial=0)))
        if (r_i / scale, ox_i / scale, oy_i / scale) == (res, ox, oy) and big < 2**52:
            x = (2 * ox_i + u2 * r_i).astype(np.float64) / (2 * scale)
            y = (2 * oy_i + v2 * r_i).astype(np.float64) / (2 * scale)
            return np.stack([x, y], axis=-1)
    return raster.to_world(u2 / 2 * res, v2 / 2 * res)


def walls_to_image(
    walls: WallMap,
    resolution_m: float,
    margin_m: float = 0.5,
    max_pixels: int = GridConfig().max_cells,
) -> tuple[NDArray[np.uint8], tuple[float, float, float]]:
    """Rasterise wall segments into a map_saver-style image (the inverse of an import).

    A pixel whose closed square touches a wall is occupied (0, black), the interior (free
    pixels enclosed by walls, 8-connected) is free (254) and the rest unknown (205), as
    ``map_saver`` writes them. Returns the image (row 0 at the top) and its origin. An
    image over ``max_pixels`` is refused before it is allocated.
    """
    from darepro.grid import GridFrame
    from darepro.world.truth import interior_mask, rasterize_segments

    xmin, ymin, xmax, ymax = walls.bbox
    x0, y0 = xmin - margin_m, ymin - margin_m
    d = decimal_places(xmin, ymin, margin_m)
    if d is not None:  # the origin in shortest form: -0.5, not -0.5000000000000001
        x0, y0 = round(x0, d), round(y0, d)
    cols = math.ceil((xmax + margin_m - x0) / resolution_m)
    rows = math.ceil((ymax + margin_m - y0) / resolution_m)
    if rows * cols > max_pixels:
        raise MapFileError(
            walls.name,
            None,
            f"the walls span {xmax - xmin:g} x {ymax - ymin:g} m, an image of {cols} x {rows} "
            f"pixels at {resolution_m:g} m per pixel; expected at most {max_pixels} pixels "
            "(a coarser --resolution)",
        )
    frame = GridFrame((x0, y0), resolution_m, (rows, cols))
    occ = rasterize_segments(walls.segments, frame)
    inside = interior_mask(occ)
    img = np.full(occ.shape, 205, dtype=np.uint8)
    img[inside] = 254
    img[occ] = 0
    return np.ascontiguousarray(img[::-1]), (float(x0), float(y0), 0.0)
