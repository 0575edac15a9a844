"""``darepro map-info``: size, interior area, loops and dead ends of a map file."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``map-info`` subcommand."""
    p = sub.add_parser(
        "map-info",
        help="print a map's bounding box, interior area, loops and dead ends",
        description="Describe a wall-segment map file (see darepro.world.mapinfo).",
    )
    p.add_argument("map", metavar="FILE", type=Path, help="wall-segment CSV file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--picture",
        type=Path,
        metavar="PNG",
        help="also draw the map and its start locations to this file",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the figures (and draw the picture)."""
    from darepro.config import EpisodeConfig  # here, so that `map-info --help` is instant
    from darepro.world import load_world
    from darepro.world.mapinfo import map_info
    from darepro.world.starts import start_cells

    world = load_world(args.map, EpisodeConfig())
    info = map_info(world)
    if args.json:
        print(json.dumps(info.to_mapping(), indent=2))
    else:
        w, h = info.bbox_m
        print(f"map               {info.name}")
        print(f"segments          {info.n_segments}")
        print(f"bbox_m            {w:g} x {h:g}")
        print(f"cells             {info.cells[0]} x {info.cells[1]} of {info.cell_size_m:g} m")
        print(f"interior_area_m2  {info.interior_area_m2:.2f} ({info.interior_cells} cells)")
        print(f"free_area_m2      {info.free_area_m2:.2f} (geometric)")
        print(f"components        {info.interior_components}")
        print(f"loops             {info.loops}")
        print(f"dead_ends         {info.dead_ends}")
        ok = "ok" if info.passages.ok else "NARROW"
        print(
            f"passages          {ok} (core components {info.passages.core_components}, "
            f"stranded cells {info.passages.stranded_cells})"
        )
    if args.picture is not None:
        from darepro.analysis.fig_maps import map_picture

        map_picture(world, start_cells(world, args.map), args.picture)
    return 0
