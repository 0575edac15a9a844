"""Occupancy images as maps: ROS ``map_server`` YAML files, PGM and PNG images.

Reading follows ``nav2_map_server``'s ``map_io`` exactly:

* The YAML (read with PyYAML's safe loader) has the keys ``image`` (a path, relative to the
  YAML file's folder unless absolute), ``resolution`` (metres per pixel), ``origin``
  (``[x, y, yaw]``, the pose of the *lower-left* pixel's lower-left corner), ``negate``
  (0/1 or a boolean), ``occupied_thresh`` and ``free_thresh``, all required as in
  map_server, and ``mode`` (``trinary``, the default, ``scale`` or ``raw``). Any other key is
  an error (a misspelt key would otherwise be silently ignored).
* A pixel's ``shade`` is the mean of its colour channels scaled to 0..1 (for a grey image,
  its grey value; in trinary mode an alpha channel is averaged in, as map_server does);
  ``occ = shade`` if ``negate`` else ``1 - shade``. Trinary: ``occ > occupied_thresh`` is
  occupied (100), ``occ < free_thresh`` free (0), anything else unknown (-1), so the grey
  205 that ``map_saver`` writes for unknown is unknown with ``free_thresh = 0.196``.
  Scale: the same, but a pixel that is not fully opaque is unknown and one between the
  thresholds gets ``rint(100 (occ - free) / (occupied - free))``. Raw: the value is
  ``round(255 shade)`` if it lies in 0..100, else unknown.
* The image's row 0 is the top (largest y); pixel ``(row, col)`` of an ``H``-row image
  covers ``x in origin_x + res [col, col + 1]``, ``y in origin_y + res [H - 1 - row, H - row]``
  (then rotated by ``yaw`` about the origin), so its centre is at
  ``origin + res (col + 0.5, H - row - 0.5)``.

A bare ``.pgm``/``.png`` has no metadata: its resolution must be given, its origin defaults
to ``(0, 0, 0)``, and the thresholds are those of ``map_saver``'s YAML (trinary,
``negate: 0``, ``occupied_thresh: 0.65``, ``free_thresh: 0.196``).

For the simulator the map_server values become three states: occupied (100), free (0) and
unknown (everything else: -1 and the scale mode's in-between values); in raw mode a value
``v`` is occupied if ``v / 100 > occupied_thresh`` and free if ``v / 100 < free_thresh``.
:func:`raster_walls` turns the states into wall segments (see there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from numpy.typing import NDArray
from scipy import ndimage

from darepro.errors import MapFileError, did_you_mean
from darepro.world.mapfile import WallMap

OCCUPIED = np.int8(100)
FREE = np.int8(0)
UNKNOWN = np.int8(-1)

MODES = ("trinary", "scale", "raw")
YAML_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
YAML_KEYS = (*YAML_REQUIRED, "mode")
IMAGE_SUFFIXES = (".pgm", ".png")
YAML_SUFFIXES = (".yaml", ".yml")

DEFAULT_OCCUPIED_THRESH = 0.65
"""Thresholds for a bare image, those ``map_saver`` writes into its YAML."""
DEFAULT_FREE_THRESH = 0.196

MIN_OBSTACLE_M2 = 0.01
"""Default speck size: solid blobs (occupied or unknown) smaller than this area (a 10 cm
square; 4 pixels at 0.05 m, 11 at 0.03 m) inside free space are removed as sensor noise."""

HATCH_M = 0.2
"""Spacing of the hatch lines drawn across solid islands, below the 0.25 m grid cell, so
that no free cell of the simulator's raster is enclosed inside an island."""

GAP_PROBE_M = 0.3
"""Gaps up to this width are located and named when a map's interior leaks."""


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
        Close gaps in the walls up to this width, metres; 0 (default) refuses a leaky map
        and names its gaps.
    interior_at : tuple of float or None
        A point (metres) inside the interior; default: the largest enclosed free region.

    """

    resolution_m: float | None = None
    origin: tuple[float, float, float] | None = None
    unknown: Literal["wall", "free"] = "wall"
    min_obstacle_m2: float = MIN_OBSTACLE_M2
    close_gaps_m: float = 0.0
    interior_at: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        from darepro.errors import ConfigError

        if self.resolution_m is not None and not (
            math.isfinite(self.resolution_m) and self.resolution_m > 0
        ):
            raise ConfigError(
                f"--resolution: {self.resolution_m!r} is not a positive number of metres"
            )
        if self.origin is not None and (
            len(self.origin) != 3 or not all(math.isfinite(v) for v in self.origin)
        ):
            raise ConfigError(f"--origin: {self.origin!r} is not three finite numbers x,y,yaw")
        if self.unknown not in ("wall", "free"):
            raise ConfigError(f"--unknown: {self.unknown!r}; expected 'wall' or 'free'")
        for name in ("min_obstacle_m2", "close_gaps_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"{name}: {v!r} must be a finite number >= 0")


@dataclass(frozen=True, eq=False)
class OccupancyRaster:
    """An occupancy image with map_server's values and placement.

    Parameters
    ----------
    values : ndarray of shape (H, W), int8
        map_server's ``OccupancyGrid`` values (-1 unknown, 0 free, 100 occupied, 1..99 in
        scale and raw modes), in image order: row 0 is the top of the map.
    resolution_m : float
    origin : tuple of float
        ``(x, y, yaw)`` of the lower-left corner of the lower-left pixel.
    mode : str
    occupied_thresh, free_thresh : float
    path : str
        The file read (the YAML file, or the bare image), for messages.

    """

    values: NDArray[np.int8]
    resolution_m: float
    origin: tuple[float, float, float]
    mode: str
    occupied_thresh: float
    free_thresh: float
    path: str

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the image."""
        return (int(self.values.shape[0]), int(self.values.shape[1]))

    def states(self) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]]:
        """Return the ``(occupied, free, unknown)`` masks (see the module docstring)."""
        v = self.values
        if self.mode == "raw":
            known = v >= 0
            p = v.astype(np.float64) / 100.0
            occ = known & (p > self.occupied_thresh)
            free = known & (p < self.free_thresh)
        else:
            occ = v == OCCUPIED
            free = v == FREE
        return occ, free, ~(occ | free)

    def to_world(self, u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map image-frame metres (``u`` right, ``v`` up from the lower-left) to the map frame."""
        ox, oy, yaw = self.origin
        if yaw == 0.0:
            return np.stack([ox + u, oy + v], axis=-1)
        c, s = math.cos(yaw), math.sin(yaw)
        return np.stack([ox + c * u - s * v, oy + s * u + c * v], axis=-1)

    def pixel_center_m(self, row: int, col: int) -> tuple[float, float]:
        """Return the map-frame centre of pixel ``(row, col)`` (row 0 at the top), metres."""
        h = self.shape[0]
        res = self.resolution_m
        xy = self.to_world(np.array([(col + 0.5) * res]), np.array([(h - row - 0.5) * res]))
        return (float(xy[0, 0]), float(xy[0, 1]))

    def pixel_of(self, x: float, y: float) -> tuple[int, int]:
        """Return the ``(row, col)`` of the pixel containing map-frame point ``(x, y)``."""
        ox, oy, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = x - ox, y - oy
        u, v = c * dx + s * dy, -s * dx + c * dy
        col = math.floor(u / self.resolution_m)
        row = self.shape[0] - 1 - math.floor(v / self.resolution_m)
        return (row, col)


def is_raster_path(path: str | Path) -> bool:
    """Return whether :func:`read_raster` reads this file type (.yaml, .yml, .pgm, .png)."""
    return Path(path).suffix.lower() in (*YAML_SUFFIXES, *IMAGE_SUFFIXES)


def read_raster(path: str | Path, options: RasterOptions | None = None) -> OccupancyRaster:
    """Read a map_server YAML file (with its image) or a bare PGM/PNG image.

    Raises
    ------
    MapFileError
        Naming the file: missing or unreadable file, YAML that is not a mapping, a missing,
        unknown or ill-typed key, thresholds out of order, an unknown mode, an image that
        cannot be decoded, or a bare image without a resolution.

    """
    opts = options or RasterOptions()
    p = Path(path)
    if p.suffix.lower() in YAML_SUFFIXES:
        meta = _read_yaml(p)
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
            f"unknown map file type {p.suffix!r}; expected one of .csv, .yaml, .yml, .pgm, .png",
        )
    pixels, alpha = _read_image(image, name)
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


def _read_yaml(p: Path) -> dict[str, Any]:
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MapFileError(str(p), None, "no such map file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MapFileError(str(p), None, f"cannot read map file: {exc}") from exc
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        raise MapFileError(str(p), line, f"not valid YAML: {exc}") from None
    if not isinstance(doc, dict):
        raise MapFileError(
            str(p), None, f"expected a map_server YAML mapping with keys {', '.join(YAML_KEYS)}"
        )
    for key in doc:
        if key not in YAML_KEYS:
            raise MapFileError(
                str(p),
                None,
                f"unknown key {key!r}{did_you_mean(str(key), YAML_KEYS)}; a map_server map "
                f"has the keys {', '.join(YAML_KEYS)}",
            )
    missing = [k for k in YAML_REQUIRED if k not in doc]
    if missing:
        raise MapFileError(
            str(p), None, f"missing key(s) {', '.join(missing)} (map_server requires them)"
        )

    def bad(key: str, expected: str) -> MapFileError:
        return MapFileError(str(p), None, f"{key}: {doc[key]!r}; expected {expected}")

    if not isinstance(doc["image"], str) or not doc["image"]:
        raise bad("image", "the image file's path")
    res = doc["resolution"]
    if (
        isinstance(res, bool)
        or not isinstance(res, int | float)
        or not (math.isfinite(res) and res > 0)
    ):
        raise bad("resolution", "a positive number of metres per pixel")
    origin = doc["origin"]
    if (
        not isinstance(origin, list)
        or len(origin) != 3
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in origin
        )
    ):
        raise bad("origin", "[x, y, yaw], three numbers (metres, metres, radians)")
    negate = doc["negate"]
    if negate not in (0, 1) or isinstance(negate, float):
        raise bad("negate", "0 or 1 (or false/true)")
    for key in ("occupied_thresh", "free_thresh"):
        v = doc[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0.0 <= v <= 1.0:
            raise bad(key, "a number from 0 to 1")
    if not doc["free_thresh"] < doc["occupied_thresh"]:
        raise MapFileError(
            str(p),
            None,
            f"thresholds out of order: free_thresh {doc['free_thresh']!r} must be below "
            f"occupied_thresh {doc['occupied_thresh']!r}",
        )
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise MapFileError(
            str(p),
            None,
            f"mode: {mode!r}{did_you_mean(str(mode), MODES)}; expected one of {', '.join(MODES)}",
        )
    return {
        "image": doc["image"],
        "resolution": float(res),
        "origin": [float(v) for v in origin],
        "negate": bool(negate),
        "occupied_thresh": float(doc["occupied_thresh"]),
        "free_thresh": float(doc["free_thresh"]),
        "mode": mode,
    }


def _read_image(image: Path, name: str) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Return the image's shade (mean of colour channels, 0..1) and its alpha (0..1) if any."""
    import imageio.v3 as iio

    where = str(image) if str(image) == name else f"{name}: image {image}"
    if not image.is_file():
        raise MapFileError(where, None, "image file not found")
    try:
        arr = np.asarray(iio.imread(image, plugin="pillow"))
    except Exception as exc:  # imageio raises many types for undecodable data
        raise MapFileError(where, None, f"cannot read the image: {exc}") from None
    if arr.dtype == np.uint8:
        scale = 255.0
    elif arr.dtype == np.uint16:
        scale = 65535.0
    elif arr.dtype == np.bool_:
        scale = 1.0
    else:
        raise MapFileError(
            where, None, f"unsupported pixel type {arr.dtype}; expected 8- or 16-bit"
        )
    a = arr.astype(np.float64) / scale
    if a.ndim == 2:
        shade, alpha = a, None
    elif a.ndim == 3 and a.shape[2] in (1, 2, 3, 4):
        n = a.shape[2]
        has_alpha = n in (2, 4)
        colour = a[:, :, : n - 1] if has_alpha else a
        shade = colour.mean(axis=2)
        alpha = a[:, :, n - 1] if has_alpha else None
    else:
        raise MapFileError(where, None, f"unsupported image shape {arr.shape}")
    if shade.shape[0] < 2 or shade.shape[1] < 2:
        raise MapFileError(where, None, f"image of {shade.shape} pixels is too small")
    return shade, alpha


def occupancy_values(
    shade: NDArray[np.float64],
    alpha: NDArray[np.float64] | None = None,
    *,
    mode: str = "trinary",
    negate: bool = False,
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
    free_thresh: float = DEFAULT_FREE_THRESH,
) -> NDArray[np.int8]:
    """Return map_server's ``OccupancyGrid`` values of an image (module docstring).

    Parameters
    ----------
    shade : ndarray of shape (H, W)
        Mean of the colour channels, 0..1.
    alpha : ndarray of shape (H, W) or None
        Opacity, 0..1 (1 opaque).

    Examples
    --------
    >>> occupancy_values(np.array([[0, 205, 254]]) / 255.0).tolist()
    [[100, -1, 0]]

    """
    out = np.empty(shade.shape, dtype=np.int8)
    if mode == "raw":
        pct = np.round(shade * 255.0)
        ok = (pct >= 0) & (pct <= 100)
        out[...] = UNKNOWN
        out[ok] = pct[ok].astype(np.int8)
        return out
    if mode == "trinary" and alpha is not None:
        # map_server averages the alpha in with the three colour channels in trinary mode.
        shade = (3.0 * shade + alpha) / 4.0
    occ = shade if negate else 1.0 - shade
    if mode == "trinary":
        out[...] = UNKNOWN
    else:  # scale
        mid = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
        out[...] = np.clip(mid, -128, 127).astype(np.int8)
        if alpha is not None:
            out[alpha != 1.0] = UNKNOWN
    out[occ < free_thresh] = FREE
    out[occupied_thresh < occ] = OCCUPIED
    if mode == "scale" and alpha is not None:
        out[alpha != 1.0] = UNKNOWN
    return out


@dataclass(frozen=True)
class Gap:
    """A gap in a map's walls through which the interior leaked."""

    x_m: float
    y_m: float
    width_m: float
    rows: tuple[int, int]
    cols: tuple[int, int]

    def describe(self) -> str:
        """One phrase: where the gap is and how wide."""
        return (
            f"x={self.x_m:.2f}, y={self.y_m:.2f} m ({self.width_m:.2f} m wide; image rows "
            f"{self.rows[0]}-{self.rows[1]}, columns {self.cols[0]}-{self.cols[1]})"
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

    """

    walls: WallMap
    interior: NDArray[np.bool_]
    raster: OccupancyRaster
    n_boundary: int
    n_hatch: int
    specks_removed: int
    gaps_closed: list[Gap] = field(default_factory=list)

    @property
    def interior_area_m2(self) -> float:
        """Area of the interior pixels, square metres."""
        return float(self.interior.sum()) * self.raster.resolution_m**2


def raster_walls(raster: OccupancyRaster, options: RasterOptions | None = None) -> RasterImport:
    """Turn an occupancy image into the walls of the simulator's world.

    1. *Solid* pixels are the occupied ones and, unless ``options.unknown == "free"``, the
       unknown ones.
    2. *Specks*: solid 8-connected blobs with an area below ``options.min_obstacle_m2``
       become free.
    3. *Interior*: the 4-connected free region containing ``options.interior_at``, or else
       the largest free region that does not touch the image's edge. Pixels touching only
       at a corner are not connected (a diagonal wall is closed).
    4. *Leaks*: if the region touches the image's edge it is not enclosed (nor is it when
       a larger free region would be enclosed once narrow gaps are closed: then that one,
       leaking, is the interior, not a closet that happens to be closed). Gaps up to
       ``max(close_gaps_m, GAP_PROBE_M)`` wide are found by a morphological closing of the
       solid pixels; with ``close_gaps_m > 0`` they are closed (only the closed pixels on
       the interior's side of each leaking gap become walls), otherwise the map is refused
       and the gaps named.
    5. *Walls*: the edges between interior and non-interior pixels, exact pixel
       boundaries, with collinear neighbouring edges merged into one segment. Islands of
       non-interior pixels inside the interior (pillars, furniture) are also hatched every
       :data:`HATCH_M`, so that no free cell of the 0.25 m raster lies inside them.

    Raises
    ------
    MapFileError
        Naming the file: no free region, ``interior_at`` outside the image or not free, or a
        leak (naming the gaps, or where the free region reaches the image's edge).

    """
    opts = options or RasterOptions()
    res = raster.resolution_m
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
    comp = _select_region(raster, ~solid, opts)
    gaps: list[Gap] = []
    if opts.interior_at is None and not _touches_edge(comp):
        comp = _larger_leaky_region(raster, solid, comp, opts)
    if _touches_edge(comp):
        comp, gaps = _close_leak(raster, solid, comp, opts)
    segments, n_boundary, n_hatch = _walls_of(raster, comp)
    return RasterImport(
        walls=WallMap(segments, name=raster.path),
        interior=comp,
        raster=raster,
        n_boundary=n_boundary,
        n_hatch=n_hatch,
        specks_removed=specks,
        gaps_closed=gaps,
    )


_FOUR = ndimage.generate_binary_structure(2, 1)


def _touches_edge(mask: NDArray[np.bool_]) -> bool:
    return bool(mask[0, :].any() or mask[-1, :].any() or mask[:, 0].any() or mask[:, -1].any())


def _select_region(
    raster: OccupancyRaster, free: NDArray[np.bool_], opts: RasterOptions
) -> NDArray[np.bool_]:
    labels, n = ndimage.label(free, structure=_FOUR)
    if n == 0:
        raise MapFileError(raster.path, None, "the map has no free pixels")
    if opts.interior_at is not None:
        x, y = opts.interior_at
        r, c = raster.pixel_of(x, y)
        h, w = raster.shape
        if not (0 <= r < h and 0 <= c < w):
            raise MapFileError(
                raster.path, None, f"interior point x={x:g}, y={y:g} m lies outside the image"
            )
        if labels[r, c] == 0:
            raise MapFileError(
                raster.path,
                None,
                f"interior point x={x:g}, y={y:g} m (pixel row {r}, column {c}) is not free",
            )
        return np.asarray(labels == labels[r, c])
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    sizes[0] = 0
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    inner = sizes.copy()
    inner[edge] = 0
    pick = int(np.argmax(inner)) if inner.max() > 0 else int(np.argmax(sizes))
    return np.asarray(labels == pick)


def _closing(solid: NDArray[np.bool_], g: int) -> NDArray[np.bool_]:
    """Solid pixels closed with a (g + 1)-pixel square: gaps up to g pixels wide filled."""
    pad = g + 1
    s = np.pad(solid.astype(np.uint8), pad)
    closed = ndimage.minimum_filter(ndimage.maximum_filter(s, size=g + 1), size=g + 1)
    return np.asarray(closed[pad:-pad, pad:-pad].astype(bool) | solid)


def _larger_leaky_region(
    raster: OccupancyRaster, solid: NDArray[np.bool_], comp: NDArray[np.bool_], opts: RasterOptions
) -> NDArray[np.bool_]:
    """Return the free region of a larger interior that leaks through a narrow gap, if any.

    The largest enclosed region (``comp``) may be a closet while the real interior leaks to
    the image's edge. Closing gaps up to :data:`GAP_PROBE_M` only shrinks free regions, so
    an enclosed region of the closed map larger than ``comp`` lies in another, leaking one.
    """
    width = max(opts.close_gaps_m, GAP_PROBE_M)
    closed = _closing(solid, max(1, math.ceil(width / raster.resolution_m - 1e-9)))
    labels, n = ndimage.label(~closed, structure=_FOUR)
    if n == 0:
        return comp
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    sizes[0] = 0
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    sizes[edge] = 0
    best = int(np.argmax(sizes))
    if sizes[best] <= int(comp.sum()):
        return comp
    r, c = (int(v[0]) for v in np.nonzero(labels == best))
    original, _ = ndimage.label(~solid, structure=_FOUR)
    return np.asarray(original == original[r, c])


def _close_leak(
    raster: OccupancyRaster, solid: NDArray[np.bool_], comp: NDArray[np.bool_], opts: RasterOptions
) -> tuple[NDArray[np.bool_], list[Gap]]:
    width = max(opts.close_gaps_m, GAP_PROBE_M)
    closed = _closing(solid, max(1, math.ceil(width / raster.resolution_m - 1e-9)))
    added = closed & ~solid & comp
    labels, n = ndimage.label(comp & ~closed, structure=_FOUR)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    sizes[0] = 0
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    sizes[edge] = 0
    if opts.interior_at is not None:
        r, c = raster.pixel_of(*opts.interior_at)
        pick = int(labels[r, c])
        if pick in edge:
            pick = 0
    else:
        pick = int(np.argmax(sizes)) if sizes.max() > 0 else 0
    if pick == 0:
        rr, cc = np.nonzero(comp)
        on_edge = (rr == 0) | (cc == 0) | (rr == comp.shape[0] - 1) | (cc == comp.shape[1] - 1)
        r0, c0 = int(rr[on_edge][0]), int(cc[on_edge][0])
        x, y = raster.pixel_center_m(r0, c0)
        raise MapFileError(
            raster.path,
            None,
            f"the interior is not enclosed: its free space reaches the edge of the image at "
            f"row {r0}, column {c0} (x={x:.2f}, y={y:.2f} m), through no gap narrower than "
            f"{width:g} m; draw the outer walls (or unknown pixels) around it",
        )
    inner = labels == pick
    outside = comp & ~closed & ~inner
    grow = ndimage.binary_dilation
    alabels, _ = ndimage.label(added, structure=np.ones((3, 3), bool))
    near_in = np.unique(alabels[grow(inner, _FOUR) & added])
    near_out = np.unique(alabels[grow(outside, _FOUR) & added])
    leaking = np.intersect1d(near_in, near_out)
    leaking = leaking[leaking > 0]
    seal = np.isin(alabels, leaking) & grow(inner, _FOUR)
    gaps = []
    for k in leaking.tolist():
        rr, cc = np.nonzero(seal & (alabels == k))
        if rr.size == 0:
            continue
        x, y = raster.pixel_center_m(int(round(rr.mean())), int(round(cc.mean())))
        extent = max(int(rr.max() - rr.min()), int(cc.max() - cc.min())) + 1
        gaps.append(
            Gap(
                x_m=x,
                y_m=y,
                width_m=extent * raster.resolution_m,
                rows=(int(rr.min()), int(rr.max())),
                cols=(int(cc.min()), int(cc.max())),
            )
        )
    if (
        not gaps
        or opts.close_gaps_m == 0
        or any(gp.width_m > opts.close_gaps_m + 1e-9 for gp in gaps)
    ):
        named = "; ".join(gp.describe() for gp in gaps) or "(none found)"
        need = max((gp.width_m for gp in gaps), default=width)
        raise MapFileError(
            raster.path,
            None,
            f"the interior leaks out of the map through {len(gaps)} gap(s) in its walls: "
            f"{named}; fill the gap(s) in the image or pass --close-gaps {need:.2f}",
        )
    sealed_labels, _ = ndimage.label(comp & ~seal, structure=_FOUR)
    keep = np.unique(sealed_labels[inner])
    keep = keep[keep > 0]
    region = np.isin(sealed_labels, keep)
    if _touches_edge(region):
        region = inner
    return np.asarray(region), gaps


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
    res = raster.resolution_m
    h, w = interior.shape
    padded = np.zeros((h + 2, w + 2), dtype=bool)
    padded[1:-1, 1:-1] = interior
    # Horizontal edge lines k = 0..h lie between image rows k-1 and k, at v = (h - k) res.
    horiz = padded[:-1, 1:-1] != padded[1:, 1:-1]  # (h + 1, w)
    k, c0, c1 = _runs(horiz)
    v = (h - k).astype(np.float64) * res
    hseg = np.stack([c0 * res, v, c1 * res, v], axis=1).astype(np.float64)
    # Vertical edge lines j = 0..w lie between columns j-1 and j, at u = j res.
    vert = padded[1:-1, :-1] != padded[1:-1, 1:]  # (h, w + 1)
    j, r0, r1 = _runs(vert.T)
    u = j.astype(np.float64) * res
    vseg = np.stack([u, (h - r0) * res, u, (h - r1) * res], axis=1).astype(np.float64)
    boundary = np.concatenate([hseg, vseg], axis=0)
    # Hatch the islands: non-interior 8-connected regions that do not touch the edge.
    holes, n = ndimage.label(~interior, structure=np.ones((3, 3), bool))
    hatch = np.zeros((0, 4), dtype=np.float64)
    if n > 1:
        edge = np.unique(np.concatenate([holes[0], holes[-1], holes[:, 0], holes[:, -1]]))
        island = (holes > 0) & ~np.isin(holes, edge)
        step = max(1, math.floor(HATCH_M / res + 1e-9))
        rows = np.arange(step // 2, h, step)
        hr, hc0, hc1 = _runs(island[rows])
        hv = (h - rows[hr] - 0.5) * res
        hatch = np.stack([hc0 * res, hv, hc1 * res, hv], axis=1).astype(np.float64)
    allseg = np.concatenate([boundary, hatch], axis=0)
    a = raster.to_world(allseg[:, 0], allseg[:, 1])
    b = raster.to_world(allseg[:, 2], allseg[:, 3])
    return np.ascontiguousarray(np.concatenate([a, b], axis=1)), len(boundary), len(hatch)


def walls_to_image(
    walls: WallMap, resolution_m: float, margin_m: float = 0.5
) -> tuple[NDArray[np.uint8], tuple[float, float, float]]:
    """Rasterise wall segments into a map_saver-style image (the inverse of an import).

    A pixel whose closed square touches a wall is occupied (0, black), the interior (free
    pixels enclosed by walls, 8-connected) is free (254) and the rest unknown (205), as
    ``map_saver`` writes them. Returns the image (row 0 at the top) and its origin.
    """
    from darepro.grid import GridFrame
    from darepro.world.truth import interior_mask, rasterize_segments

    xmin, ymin, xmax, ymax = walls.bbox
    x0, y0 = xmin - margin_m, ymin - margin_m
    cols = math.ceil((xmax + margin_m - x0) / resolution_m)
    rows = math.ceil((ymax + margin_m - y0) / resolution_m)
    frame = GridFrame((x0, y0), resolution_m, (rows, cols))
    occ = rasterize_segments(walls.segments, frame)
    inside = interior_mask(occ)
    img = np.full(occ.shape, 205, dtype=np.uint8)
    img[inside] = 254
    img[occ] = 0
    return np.ascontiguousarray(img[::-1]), (float(x0), float(y0), 0.0)


def write_map_server(
    yaml_path: str | Path,
    image: NDArray[np.uint8],
    resolution_m: float,
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
    *,
    negate: int = 0,
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
    free_thresh: float = DEFAULT_FREE_THRESH,
    mode: str = "trinary",
    image_name: str | None = None,
) -> Path:
    """Write a map_server map: the image (PGM or PNG by ``image_name``) and its YAML file."""
    import imageio.v3 as iio

    from darepro.world.mapfile import write_bytes_atomic, write_text_atomic

    yp = Path(yaml_path)
    name = image_name or (yp.stem + ".pgm")
    ext = Path(name).suffix.lower()
    write_bytes_atomic(yp.parent / name, iio.imwrite("<bytes>", image, extension=ext))
    doc = {
        "image": name,
        "resolution": float(resolution_m),
        "origin": [float(v) for v in origin],
        "negate": int(negate),
        "occupied_thresh": float(occupied_thresh),
        "free_thresh": float(free_thresh),
        "mode": mode,
    }
    write_text_atomic(yp, yaml.safe_dump(doc, sort_keys=False))
    return yp
