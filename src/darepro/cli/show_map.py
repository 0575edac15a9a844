"""``darepro show-map``: a Fig. 3-style preview of any map, the image beside its walls."""

from __future__ import annotations

import argparse
from pathlib import Path

from darepro.cli.map_options import add_map_options, raster_options, say_notes
from darepro.errors import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``show-map`` subcommand."""
    p = sub.add_parser(
        "show-map",
        help="draw a map (any format) as the simulator sees it, to a PNG",
        description=(
            "Draw a map as the simulator's world (Fig. 3 style: interior white, walls black, "
            "start locations pink, a scan from start 0 and the 30 x 30 m window); for an "
            "image map, also the image as read (free, occupied, unknown) with the imported "
            "walls over it."
        ),
    )
    p.add_argument("map", metavar="FILE", type=Path, help="map file (.csv, .yaml, .pgm, .png)")
    p.add_argument("--out", required=True, type=Path, help="picture to write (.png or .pdf)")
    add_map_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Draw the picture."""
    if args.out.suffix.lower() not in (".png", ".pdf"):
        raise ConfigError(f"--out: {str(args.out)!r}; expected a .png or .pdf file")
    from darepro.output_paths import Output, check_outputs

    check_outputs([Output("--out", args.out)], [args.map])
    from darepro.world.preview import show_map

    world = show_map(args.map, args.out, raster_options(args))
    print(f"{args.map} -> {args.out}")
    say_notes(world.walls.notes)
    return 0
