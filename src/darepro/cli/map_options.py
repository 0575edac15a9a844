"""Command-line options shared by the commands that read a map of any format.

Not a subcommand: :func:`add_map_options` adds the options that say how an occupancy
image (map_server YAML, PGM, PNG) becomes walls, :func:`raster_options` reads them back.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Iterable
from typing import TYPE_CHECKING

from darepro.errors import ConfigError, short_repr

if TYPE_CHECKING:  # the raster module pulls NumPy, SciPy and the simulator's world
    from darepro.world.raster import RasterOptions

MIN_OBSTACLE_M2 = 0.01
"""Default of ``--min-obstacle``: :data:`darepro.world.raster.MIN_OBSTACLE_M2`, repeated
here so that a command's ``--help`` imports nothing heavy (a test keeps the two equal)."""


def add_map_options(p: argparse.ArgumentParser) -> None:
    """Add the image-map options to a subcommand.

    ``--resolution``, ``--origin``, ``--unknown``, ``--min-obstacle``, ``--close-gaps``,
    ``--force-close-gaps`` and ``--interior-at``.
    """
    g = p.add_argument_group(
        "image maps", "for a map_server .yaml or a bare .pgm/.png map (see docs/maps.md)"
    )
    g.add_argument(
        "--resolution", type=float, metavar="M", help="metres per pixel of a bare .pgm/.png"
    )
    g.add_argument(
        "--origin",
        metavar="X,Y[,YAW]",
        help="pose of a bare image's lower-left pixel (metres, radians; default 0,0,0); "
        "write --origin=X,Y when X is negative",
    )
    g.add_argument(
        "--unknown",
        choices=("wall", "free"),
        default="wall",
        help="unknown pixels are walls (default) or free",
    )
    g.add_argument(
        "--min-obstacle",
        type=float,
        default=MIN_OBSTACLE_M2,
        metavar="M2",
        help="remove solid specks smaller than this, m² (default %(default)s; 0 keeps all)",
    )
    g.add_argument(
        "--close-gaps",
        type=float,
        default=0.0,
        metavar="M",
        help="close the gaps up to this width, metres, through which the interior reaches "
        "the image's edge, leaving out what lies beyond (default 0: close none; each such "
        "gap up to 1 m is named in a note, with the interior closing it would remove); "
        "refused if that removes more than 10%% of the interior",
    )
    g.add_argument(
        "--force-close-gaps",
        action="store_true",
        help="close them even when that removes more than 10%% of the interior (the gaps "
        "are then doors: of rooms, or to free space the robot may explore)",
    )
    g.add_argument(
        "--interior-at",
        metavar="X,Y",
        help="a point inside the interior, metres (default: --start-at where a command has "
        "it, else the start locations in NAME.starts.csv beside the map, else the largest "
        "connected free space)",
    )


_NUMBER = re.compile(r"[ \t]*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?[ \t]*")
"""An ASCII decimal number (:data:`darepro.world.mapfile.NUMBER`, without NumPy's import)."""


def _floats(text: str | None, flag: str, n: tuple[int, ...]) -> tuple[float, ...] | None:
    """Parse ``X,Y[,Z]``: ``n`` finite ASCII decimal numbers, or raise naming ``flag``.

    >>> _floats("1.5,-2", "--interior-at", (2,))
    (1.5, -2.0)
    """
    if text is None:
        return None
    parts = text.split(",")
    expected = f"{' or '.join(str(k) for k in n)} comma-separated finite numbers"
    if len(parts) not in n or not all(_NUMBER.fullmatch(v) for v in parts):
        raise ConfigError(f"{flag}: {short_repr(text)}; expected {expected}")
    values = tuple(float(v) for v in parts)
    if not all(math.isfinite(v) for v in values):  # 1e999
        raise ConfigError(f"{flag}: {short_repr(text)}; expected {expected}")
    return values


def raster_options(args: argparse.Namespace) -> RasterOptions:
    """Return the :class:`RasterOptions` given on the command line."""
    from darepro.world.raster import RasterOptions

    origin = _floats(args.origin, "--origin", (2, 3))
    at = _floats(args.interior_at, "--interior-at", (2,))
    start_at = getattr(args, "start_at", None)
    if at is None and start_at is not None:  # the interior is the free region of the start
        try:
            at = _floats(start_at, "--start-at", (2,))
        except ConfigError:
            at = None  # darepro episode reports a malformed --start-at itself
    return RasterOptions(
        resolution_m=args.resolution,
        origin=(origin[0], origin[1], origin[2] if len(origin) == 3 else 0.0)
        if origin is not None
        else None,
        unknown=args.unknown,
        min_obstacle_m2=args.min_obstacle,
        close_gaps_m=args.close_gaps,
        interior_at=(at[0], at[1]) if at is not None else None,
        force_close_gaps=args.force_close_gaps,
    )


_SAID: set[str] = set()
"""The notes this process has printed: each is printed once, however often its map is read."""


def forget_notes() -> None:
    """Forget the notes said, so that the next command says them again."""
    _SAID.clear()


def say_notes(notes: Iterable[str | None]) -> None:
    """Print each note (a map's, :attr:`darepro.world.WallMap.notes`) once to standard error.

    The commands that read a map (``map-info``, ``show-map``, ``episode``, ``import-map``)
    call it with what they read, so they all say the same about it.
    """
    for note in notes:
        if note and note not in _SAID:
            _SAID.add(note)
            print(f"darepro: note: {note}", file=sys.stderr, flush=True)
