"""Wall-segment map files and geometry.

A map is a set of wall segments in metres. The file format is the plain CSV of the paper
authors' public reference code: one segment per line, ``x0,y0,x1,y1``, no header. darepro
also tolerates blank lines and ``#`` comment lines, and drops zero-length segments (a point
is not a wall), but a file with no segment of positive length is an error.

Shapely geometries (polygons, line strings and their collections) convert to segments with
:func:`segments_from_geometry`; clutter and the environment generators use it.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from darepro.errors import MapFileError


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

    def __post_init__(self) -> None:
        seg = np.ascontiguousarray(self.segments, dtype=np.float64).reshape(-1, 4)
        seg.setflags(write=False)
        object.__setattr__(self, "segments", seg)

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of all segment end points, metres."""
        s = self.segments
        xs = np.concatenate([s[:, 0], s[:, 2]])
        ys = np.concatenate([s[:, 1], s[:, 3]])
        return (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))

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
        The segments of positive length, in file order.

    Raises
    ------
    MapFileError
        Naming the file and line for a missing file, a non-numeric field, a wrong number of
        columns, NaN or infinity, or a file without any segment of positive length.

    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MapFileError(str(p), None, "no such map file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MapFileError(str(p), None, f"cannot read map file: {exc}") from exc
    rows: list[tuple[float, float, float, float]] = []
    n_zero = 0
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.split(",")
        if len(fields) != 4:
            raise MapFileError(
                str(p),
                lineno,
                f"expected 4 comma-separated numbers x0,y0,x1,y1, "
                f"got {len(fields)} field(s): {line!r}",
            )
        values = []
        for k, f in enumerate(fields, start=1):
            try:
                v = float(f)
            except ValueError:
                raise MapFileError(
                    str(p), lineno, f"field {k} is not a number: {f.strip()!r}"
                ) from None
            if not math.isfinite(v):
                raise MapFileError(str(p), lineno, f"field {k} is not finite: {f.strip()!r}")
            values.append(v)
        x0, y0, x1, y1 = values
        if x0 == x1 and y0 == y1:
            n_zero += 1
            continue
        rows.append((x0, y0, x1, y1))
    if not rows:
        what = f"only zero-length segments ({n_zero})" if n_zero else "no segments"
        raise MapFileError(
            str(p), None, f"map file has {what}; expected lines x0,y0,x1,y1 in metres"
        )
    return WallMap(np.array(rows, dtype=np.float64), name=str(p))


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


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    A reader never sees a half-written file, and a failed write leaves nothing behind. The
    file gets the usual permissions (``0o666`` less the umask), not ``mkstemp``'s ``0o600``.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` as UTF-8 atomically; see :func:`write_bytes_atomic`."""
    write_bytes_atomic(path, text.encode("utf-8"))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_segments(
    path: str | Path, walls: WallMap | NDArray[np.float64], decimals: int | None = None
) -> None:
    """Write wall segments as CSV (atomically; see :func:`write_text_atomic`)."""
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
