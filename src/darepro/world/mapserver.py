"""Map_server map files: the YAML, its PGM or PNG image, and their values.

Reading follows ``nav2_map_server``'s ``map_io`` exactly:

* The YAML (read with darepro's YAML loader: PyYAML's safe loader, refusing repeated keys)
  has the keys ``image`` (a path, relative to the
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
:func:`darepro.world.raster.raster_walls` turns the states into wall segments.

Reading is guarded as config files are (:func:`darepro.config.load_yaml`: repeated keys and
alias bombs), numbers are read as map_server's yaml-cpp reads them (:func:`map_server_number`),
and an image's header is checked against the grid budget before the image is decoded.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from darepro.errors import ConfigError, MapFileError, clip, did_you_mean, short_repr
from darepro.inputs import check_regular
from darepro.world.images import os_reason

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

MIN_RESOLUTION_M = 0.001
MAX_RESOLUTION_M = 1.0
"""Resolutions accepted, metres per pixel: from a millimetre (finer than any floor plan) to a
metre (coarser than the simulator's 0.25 m cells could use)."""

MAX_YAML_BYTES = 1 << 20
"""A map_server YAML file is a few lines; a larger one is refused unread."""


def check_resolution(value: Any, where: str) -> float:
    """Return ``value`` as metres per pixel, or raise :class:`ConfigError` naming ``where``.

    >>> check_resolution(0.05, "--resolution")
    0.05
    """
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or not (MIN_RESOLUTION_M <= value <= MAX_RESOLUTION_M):
        raise ConfigError(
            f"{where}: {short_repr(value)}; expected metres per pixel from "
            f"{MIN_RESOLUTION_M:g} to {MAX_RESOLUTION_M:g}"
        )
    return float(value)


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


_CPP_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
"""A number as map_server's YAML reader (yaml-cpp, ``as<double>``) reads it: ``5e-2`` and
``1E3`` too, which YAML 1.1 (PyYAML) reads as strings."""


def map_server_number(value: Any) -> Any:
    """Return ``value`` as map_server reads a number: a string like ``5e-2`` as a float.

    Anything else is returned unchanged, for the caller to check.

    >>> map_server_number("5e-2"), map_server_number(1), map_server_number("x")
    (0.05, 1, 'x')
    """
    if isinstance(value, str) and _CPP_NUMBER.fullmatch(value.strip()):
        return float(value.strip())
    return value


def read_map_yaml(p: Path) -> dict[str, Any]:
    """Read and check a map_server YAML file; return its values (see :func:`read_raster`)."""
    from darepro.config import load_yaml

    try:
        size = p.stat().st_size
        if not p.is_dir():
            check_regular(p)
    except FileNotFoundError:
        raise MapFileError(str(p), None, "no such map file") from None
    except OSError as exc:
        raise MapFileError(str(p), None, f"cannot read map file: {os_reason(exc)}") from None
    if size > MAX_YAML_BYTES:
        raise MapFileError(
            str(p),
            None,
            f"{size} bytes; expected a map_server YAML of a few lines (at most "
            f"{MAX_YAML_BYTES} bytes)",
        )
    try:
        doc = load_yaml(p)
    except ConfigError as exc:  # the message starts with the file's name (and line)
        raise _yaml_error(p, str(exc)) from None
    if not isinstance(doc, dict):
        raise MapFileError(
            str(p), None, f"expected a map_server YAML mapping with keys {', '.join(YAML_KEYS)}"
        )
    for key in doc:
        if key not in YAML_KEYS:
            raise MapFileError(
                str(p),
                None,
                f"unknown key {short_repr(key)}{did_you_mean(clip(str(key), 40), YAML_KEYS)}; "
                f"a map_server map has the keys {', '.join(YAML_KEYS)}",
            )
    missing = [k for k in YAML_REQUIRED if k not in doc]
    if missing:
        raise MapFileError(
            str(p), None, f"missing key(s) {', '.join(missing)} (map_server requires them)"
        )
    for key in ("resolution", "occupied_thresh", "free_thresh"):
        doc[key] = map_server_number(doc[key])
    if isinstance(doc["origin"], list):
        doc["origin"] = [map_server_number(v) for v in doc["origin"][:4]] + doc["origin"][4:]

    def bad(key: str, expected: str) -> MapFileError:
        return MapFileError(str(p), None, f"{key}: {short_repr(doc[key])}; expected {expected}")

    if not isinstance(doc["image"], str) or not doc["image"]:
        raise bad("image", "the image file's path")
    try:
        res = check_resolution(doc["resolution"], "resolution")
    except ConfigError as exc:
        raise MapFileError(str(p), None, str(exc)) from None
    origin = doc["origin"]
    if (
        not isinstance(origin, list)
        or len(origin) != 3
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in origin
        )
        or max(abs(v) for v in origin[:2]) > MAX_ORIGIN_M
    ):
        raise bad(
            "origin",
            f"[x, y, yaw], three numbers (metres within {MAX_ORIGIN_M:g} m of 0, metres, radians)",
        )
    negate = doc["negate"]
    if isinstance(negate, float) or not isinstance(negate, int) or negate not in (0, 1):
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
    if not isinstance(mode, str) or mode not in MODES:
        hint = did_you_mean(clip(str(mode), 40), MODES) if isinstance(mode, str) else ""
        raise MapFileError(
            str(p),
            None,
            f"mode: {short_repr(mode)}{hint}; expected one of {', '.join(MODES)}",
        )
    return {
        "image": doc["image"],
        "resolution": res,
        "origin": [float(v) for v in origin],
        "negate": bool(negate),
        "occupied_thresh": float(doc["occupied_thresh"]),
        "free_thresh": float(doc["free_thresh"]),
        "mode": mode,
    }


def _yaml_error(p: Path, text: str) -> MapFileError:
    """Return a :class:`MapFileError` from the config loader's ``FILE[:LINE]: what`` message."""
    rest = text[len(str(p)) :] if text.startswith(str(p)) else f": {text}"
    line = None
    m = re.match(r":(\d+):", rest)
    if m:
        line = int(m.group(1))
        rest = rest[m.end() :]
    return MapFileError(str(p), line, rest.lstrip(": "))


MAX_ORIGIN_M = 1e5
"""An origin beyond 100 km of 0 is refused: float64 no longer resolves the mapping's
tolerance there (:data:`darepro.world.mapfile.MAX_COORDINATE_M`)."""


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
    """Write a map_server map: the image (PGM or PNG by ``image_name``) and its YAML file.

    Both appear together, or neither (:func:`map_server_files`,
    :func:`darepro.outputs.write_files`).
    """
    from darepro.outputs import write_files

    files = map_server_files(
        yaml_path,
        image,
        resolution_m,
        origin,
        negate=negate,
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
        mode=mode,
        image_name=image_name,
    )
    write_files(files)
    return files[-1][0]


def map_server_files(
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
) -> list[tuple[Path, bytes]]:
    """Return the files of a map_server map, ``[(image path, bytes), (YAML path, bytes)]``."""
    import imageio.v3 as iio

    yp = Path(yaml_path)
    name = image_name or (yp.stem + ".pgm")
    ext = Path(name).suffix.lower()
    picture = iio.imwrite("<bytes>", image, extension=ext)
    doc = {
        "image": name,
        "resolution": float(resolution_m),
        "origin": [float(v) for v in origin],
        "negate": int(negate),
        "occupied_thresh": float(occupied_thresh),
        "free_thresh": float(free_thresh),
        "mode": mode,
    }
    return [(yp.parent / name, picture), (yp, yaml.safe_dump(doc, sort_keys=False).encode())]
