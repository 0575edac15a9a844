r"""Wall-segment map files and geometry.

A map is a set of wall segments in metres. The file format is the plain CSV of the paper
authors' public reference code: one segment per line, ``x0,y0,x1,y1``, no header. darepro
also tolerates blank lines and ``#`` comment lines, and drops zero-length segments (a point
is not a wall) and repeated segments (the same two end points, in either order; the first
is kept and :attr:`WallMap.duplicates_dropped` counts the others), but a file with no
segment of positive length is an error.

What counts as a number is exactly an ASCII decimal float (:data:`NUMBER`: ``-1.5``,
``2``, ``.5``, ``3e-2``); Python's ``float()`` would also take ``5_0``, full-width or other
Unicode digits and surrounding Unicode spaces. Lines end at ``\n`` only (a trailing
``\r`` is dropped), so a form feed or U+2028 inside a comment cannot start a new line and
every error names the line a text editor shows. Every coordinate must lie within
:data:`MAX_COORDINATE_M` of the origin, where float64 still resolves far below the
simulator's tolerances.

Shapely geometries (polygons, line strings and their collections) convert to segments with
:func:`segments_from_geometry`; clutter and the environment generators use it.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from darepro.errors import MapFileError, short_repr
from darepro.inputs import read_text
from darepro.outputs import write_text_atomic

NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
"""An ASCII decimal float, the only spelling of a number in map and start files."""

_NOT_FINITE = re.compile(r"[+-]?(?:inf|infinity|nan)", re.IGNORECASE)

MAX_SEGMENTS = 100_000
"""Most wall segments a map file may hold, counted before they are parsed: the paper's
maps hold at most 4,038 (the cave), a floor plan imported from a 4096 x 4096 image a few
tens of thousands. A map at this size builds its world in a few seconds and under 1 GB of
address space (the lidar's segment index of 100,000 short segments in one room: 8 million
entries); a million segments would take minutes and gigabytes."""

MAX_MAP_BYTES = 64 << 20
"""A segment map file larger than this (64 MiB) is refused unread."""

MAX_COORDINATE_M = 1e5
"""Largest absolute coordinate of a map, metres (100 km). The float64 spacing there is
1.5e-11 m, below the 1e-10 m within which the mapping tests a lidar hit against a cell
(``darepro.sim.mapping.HIT_EPS_M``); further out, rounding could break the guarantee that a
free cell is collision-free, so such a map is refused."""

_SPACES = " \t\r"


def parse_number(text: str) -> float | None:
    r"""Return the value of an ASCII decimal float (:data:`NUMBER`), else None.

    Spaces and tabs around it are allowed. Infinity and NaN parse (to be refused as not
    finite by the caller); ``5_0``, Unicode digits and hexadecimal do not.

    >>> parse_number(" -1.5e2"), parse_number("5_0"), parse_number("\uff15")
    (-150.0, None, None)
    """
    t = text.strip(_SPACES)
    if NUMBER.fullmatch(t) or _NOT_FINITE.fullmatch(t):
        return float(t)
    return None


def text_lines(text: str) -> list[str]:
    r"""Split ``text`` at ``\n`` only, dropping one ``\r`` before it (CRLF files).

    >>> text_lines("a\r\n# b\x0cc\nd")
    ['a', '# b\x0cc', 'd']
    """
    return [line[:-1] if line.endswith("\r") else line for line in text.split("\n")]


@dataclass(frozen=True, eq=False)
class WallMap:
    """Wall segments of an environment.

    Parameters
    ----------
    segments : ndarray of shape (N, 4), float64
        ``x0, y0, x1, y1`` of each wall segment, metres; every segment has positive length.
    name : str
        Where the walls came from (file path or generator), for messages and results.

    """

    segments: NDArray[np.float64]
    name: str = "<memory>"
    lines: NDArray[np.int64] | None = None
    """1-based line of each segment in its file (None for walls not read from a file)."""
    duplicates_dropped: int = 0
    """Repeated segments left out when the file was read."""
    points: NDArray[np.float64] | None = None
    """Zero-length segments of the file, ``(K, 2)`` metres: no wall to the lidar or to the
    paper protocol's raster, but a cell each to the public code's (``protocol.walls =
    "line"``), which draws what its file says."""
    notes: tuple[str, ...] = ()
    """What a user should know about how the walls were made, one line each: an image map's
    gaps to the image's edge and what they mean (:mod:`darepro.world.leaks`). Every command
    that reads a map prints them, once (``darepro: note: ...``)."""

    def __post_init__(self) -> None:
        seg = np.ascontiguousarray(self.segments, dtype=np.float64).reshape(-1, 4)
        seg.setflags(write=False)
        object.__setattr__(self, "segments", seg)
        pts = np.ascontiguousarray(
            self.points if self.points is not None else np.zeros((0, 2)), dtype=np.float64
        ).reshape(-1, 2)
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of all segment end points, metres."""
        s = self.segments
        xs = np.concatenate([s[:, 0], s[:, 2]])
        ys = np.concatenate([s[:, 1], s[:, 3]])
        return (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))

    def where(self, k: int) -> str:
        """Return ``FILE:LINE`` of segment ``k`` (or ``NAME segment k`` without lines)."""
        if self.lines is None:
            return f"{self.name} segment {k}"
        return f"{self.name}:{int(self.lines[k])}"

    def digest(self) -> str:
        """SHA-256 of the segment coordinates (independent of file formatting)."""
        return hashlib.sha256(self.segments.tobytes()).hexdigest()

    def __len__(self) -> int:
        return int(self.segments.shape[0])


def read_segments(path: str | Path) -> WallMap:
    """Read a wall-segment CSV file.

    Parameters
    ----------
    path : str or Path
        File of lines ``x0,y0,x1,y1`` (metres).

    Returns
    -------
    WallMap
        The segments of positive length, in file order, each once, with their line numbers.

    Raises
    ------
    MapFileError
        Naming the file and line for a missing or unreadable file, a field that is not an
        ASCII decimal number, a wrong number of columns, NaN or infinity, a coordinate
        beyond :data:`MAX_COORDINATE_M`, or a file without any segment of positive length;
        naming the file for one over :data:`MAX_MAP_BYTES` or :data:`MAX_SEGMENTS`.

    """
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_MAP_BYTES and p.is_file():
            raise MapFileError(
                str(p),
                None,
                f"{size} bytes; expected a map file of at most {MAX_MAP_BYTES >> 20} MiB "
                f"({MAX_SEGMENTS} segments)",
            )
        text = read_text(p, MAX_MAP_BYTES)
    except FileNotFoundError:
        raise MapFileError(str(p), None, "no such map file") from None
    except IsADirectoryError:
        raise MapFileError(str(p), None, "is a directory; expected a map file") from None
    except UnicodeDecodeError as exc:
        raise MapFileError(
            str(p), None, f"not a text file (byte {exc.start} is not UTF-8); expected CSV"
        ) from None
    except OSError as exc:
        raise MapFileError(str(p), None, f"cannot read map file: {exc.strerror}") from None
    lines = text_lines(text)
    if len(lines) > MAX_SEGMENTS:  # count the segment lines before parsing any
        n = sum(1 for raw in lines if (t := raw.strip(_SPACES)) and not t.startswith("#"))
        if n > MAX_SEGMENTS:
            raise MapFileError(
                str(p),
                None,
                f"{n} segment lines; expected at most {MAX_SEGMENTS} (a wall drawn as many "
                "pieces, or dust, can be merged or removed; see darepro.world.mapfile."
                "MAX_SEGMENTS)",
            )
    rows: list[tuple[float, float, float, float]] = []
    linenos: list[int] = []
    points: list[tuple[float, float]] = []
    for lineno, raw in enumerate(lines, start=1):
        line = raw.strip(_SPACES)
        if not line or line.startswith("#"):
            continue
        n_fields = line.count(",") + 1
        if n_fields != 4:
            raise MapFileError(
                str(p),
                lineno,
                f"expected 4 comma-separated numbers x0,y0,x1,y1, "
                f"got {n_fields} field(s): {short_repr(line)}",
            )
        values = []
        for k, f in enumerate(line.split(","), start=1):
            v = parse_number(f)
            if v is None:
                raise MapFileError(
                    str(p),
                    lineno,
                    f"field {k} is not a number: {short_repr(f.strip(_SPACES))}; expected "
                    "an ASCII decimal number such as -1.25 or 3e2",
                )
            if not math.isfinite(v):
                raise MapFileError(
                    str(p), lineno, f"field {k} is not finite: {short_repr(f.strip(_SPACES))}"
                )
            if abs(v) > MAX_COORDINATE_M:
                raise MapFileError(
                    str(p),
                    lineno,
                    f"field {k} = {v!r} m is beyond +-{MAX_COORDINATE_M:g} m, where float64 "
                    "cannot resolve the simulator's tolerances; expected map coordinates "
                    "within 100 km of the origin (a typo? otherwise shift the map)",
                )
            values.append(v)
        x0, y0, x1, y1 = values
        if x0 == x1 and y0 == y1:
            points.append((x0, y0))
            continue
        rows.append((x0, y0, x1, y1))
        linenos.append(lineno)
    if not rows:
        what = f"only zero-length segments ({len(points)})" if points else "no segments"
        raise MapFileError(
            str(p), None, f"map file has {what}; expected lines x0,y0,x1,y1 in metres"
        )
    seg = np.array(rows, dtype=np.float64)
    keep = first_occurrences(seg)
    return WallMap(
        seg[keep],
        name=str(p),
        lines=np.array(linenos, dtype=np.int64)[keep],
        duplicates_dropped=len(seg) - len(keep),
        points=np.array(points, dtype=np.float64).reshape(-1, 2),
    )


def first_occurrences(segments: NDArray[np.float64]) -> NDArray[np.int64]:
    """Return the sorted indices of the first of each set of equal segments.

    Two segments are equal when they have the same two end points, in either order.

    >>> first_occurrences(np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 0, 0, 1.0]])).tolist()
    [0, 2]
    """
    seg = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    a, b = seg[:, :2], seg[:, 2:]
    swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] > b[:, 1]))
    canon = np.where(swap[:, None], np.concatenate([b, a], axis=1), seg) + 0.0  # -0.0 == 0.0
    _, first = np.unique(canon, axis=0, return_index=True)
    return np.sort(first).astype(np.int64)


def format_segments(segments: NDArray[np.float64], decimals: int | None = None) -> str:
    """Return the CSV text of segments, one ``x0,y0,x1,y1`` line each.

    With ``decimals=None`` numbers are written in Python's shortest round-trip form, so
    reading the text back gives identical floats; otherwise rounded to ``decimals`` places.
    """
    lines = []
    for row in np.asarray(segments, dtype=np.float64).reshape(-1, 4):
        if decimals is None:
            lines.append(",".join(repr(float(v)) for v in row))
        else:
            lines.append(",".join(f"{v:.{decimals}f}" for v in row))
    return "\n".join(lines) + "\n"


def write_segments(
    path: str | Path, walls: WallMap | NDArray[np.float64], decimals: int | None = None
) -> None:
    """Write wall segments as CSV (atomically; see :func:`darepro.outputs.write_text_atomic`)."""
    seg = walls.segments if isinstance(walls, WallMap) else walls
    write_text_atomic(path, format_segments(seg, decimals))


def segments_from_geometry(geometry: BaseGeometry | list[BaseGeometry]) -> NDArray[np.float64]:
    """Return the wall segments of shapely geometries.

    Polygons contribute the edges of their exterior and interior rings, line strings their
    edges; collections contribute their parts. Zero-length edges are dropped.

    Parameters
    ----------
    geometry : shapely geometry or list of them

    Returns
    -------
    ndarray of shape (N, 4), float64
        ``x0, y0, x1, y1`` per segment, metres.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> segments_from_geometry(box(0, 0, 1, 2)).shape
    (4, 4)

    """
    geoms = geometry if isinstance(geometry, list) else [geometry]
    rings = [r for g in geoms for r in _rings_of(g)]
    out = []
    for line in rings:
        xy = np.asarray(line.coords, dtype=np.float64)[:, :2]
        if len(xy) >= 2:
            out.append(np.concatenate([xy[:-1], xy[1:]], axis=1))
    if not out:
        return np.zeros((0, 4), dtype=np.float64)
    seg = np.concatenate(out, axis=0)
    keep = (seg[:, 0] != seg[:, 2]) | (seg[:, 1] != seg[:, 3])
    return np.ascontiguousarray(seg[keep])


def _rings_of(g: BaseGeometry) -> list[BaseGeometry]:
    if g.is_empty or g.geom_type in ("Point", "MultiPoint"):
        return []
    if g.geom_type == "Polygon":
        return [g.exterior, *g.interiors]
    if g.geom_type in ("LineString", "LinearRing"):
        return [g]
    return [r for sub in shapely.get_parts(g) for r in _rings_of(sub)]
