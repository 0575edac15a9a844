"""``darepro map-info``: size, interior, free area, loops, dead ends, passages and pockets."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

from darepro.cli.map_options import add_map_options, raster_options, say_notes
from darepro.errors import ConfigError

if TYPE_CHECKING:
    from darepro.world.mapinfo import MapInfo, Region


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``map-info`` subcommand."""
    p = sub.add_parser(
        "map-info",
        help="print a map's bounding box, interior, free area, loops, dead ends, passages "
        "and pockets",
        description="Describe a map (any format) as the simulator sees it: the interior (the "
        "free cells the robot can come to know), the free area the walls enclose, loops, "
        "dead ends, narrow passages and pockets (parts of the interior no start reaches), "
        "each with where it is (see darepro.world.mapinfo and docs/maps.md). An image map's "
        "notes (gaps to the image's edge) go to standard error.",
    )
    p.add_argument(
        "map", metavar="FILE", type=Path, help="map file: segment CSV, map_server .yaml, .pgm/.png"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--picture",
        type=Path,
        metavar="PNG",
        help="also draw the map and its start locations to this file",
    )
    add_map_options(p)
    p.set_defaults(func=run)


def _at(r: Region) -> str:
    return f"{r.area_m2:.2f} m² ({r.cells} cells) at x={r.xy_m[0]:g}, y={r.xy_m[1]:g}"


def describe(info: MapInfo, duplicates: int = 0) -> list[str]:
    """Return ``map-info``'s lines: every figure, and each verdict with where and what it means.

    The words are those of :mod:`darepro.world.mapinfo` (interior, free area, passages,
    pockets); each place is listed once.
    """
    w, h = info.bbox_m
    rows, cols = info.cells
    cell = info.cell_size_m
    out = [
        f"map               {info.name}",
        f"segments          {info.n_segments}",
        f"bbox_m            {w:g} x {h:g} (x by y)",
        f"cells             {rows} rows (y) x {cols} columns (x) of {cell:g} m",
        f"interior_area_m2  {info.interior_area_m2:.2f} ({info.interior_cells} free cells no "
        "wall touches: what the robot can come to know)",
        f"free_area_m2      {info.free_area_m2:.2f} (the free space the walls enclose, "
        "geometric; larger by about half a cell along every wall)",
        f"components        {info.interior_components}",
        f"loops             {info.loops}",
        f"dead_ends         {info.dead_ends}",
    ]
    square = f"a {2 * cell:g} m square (2 x 2 cells)"
    if info.passages.ok:
        out.append(f"passages          ok: {square} reaches every part of the interior")
    else:
        out.append(
            f"passages          narrow in {len(info.narrow)} place(s) where {square} cannot "
            "pass: the robot's map may never open them, and what lies beyond may stay "
            "unexplored"
        )
        for r in info.narrow:
            what = (
                f"reached only through a passage narrower than {2 * cell:g} m"
                if r.parts > 1
                else "a slit or corner the square cannot come next to"
            )
            out.append(f"  {_at(r)}: {what}")
    if duplicates:
        out.append(f"duplicates        {duplicates} repeated segments dropped")
    n = len(info.pockets)
    out.append(
        f"pockets           {n} part(s) of the interior that no start reaches"
        + (
            ": no episode sees them, so an episode's explored share of the interior stays "
            "below 100% by theirs"
            if n
            else ""
        )
    )
    out += [f"  {_at(r)}" for r in info.pockets]
    out.append(
        f"grid_gaps         {len(info.grid_gaps)} place(s) where a gap between walls is "
        f"narrower than the {cell:g} m cells can represent"
        + (
            ": the cells close it, so the world differs from the walls there"
            if info.grid_gaps
            else ""
        )
    )
    for r in info.grid_gaps:
        what = (
            f"a free face of the walls split into {r.parts} parts by a gap the cells close"
            if r.parts > 1
            else "interior the walls leave open to the outside, closed by the cells"
        )
        out.append(f"  {what}, {_at(r)}")
    return out


def run(args: argparse.Namespace) -> int:
    """Print the figures (and draw the picture)."""
    # imported here, so that `map-info --help` is instant; and neither the simulator
    # (darepro.sim, the planner registry) nor Rerun or matplotlib, unless --picture
    from darepro.world import load_world
    from darepro.world.mapinfo import map_info
    from darepro.world.starts import start_cells

    if args.picture is not None:
        from darepro.output_paths import Output, check_outputs

        if Path(args.picture).suffix.lower() not in (".png", ".pdf", ".svg"):
            raise ConfigError(
                f"--picture: {str(args.picture)!r}; expected a file name ending in .png, "
                ".pdf or .svg"
            )
        check_outputs([Output("--picture", Path(args.picture))], [args.map])
    world = load_world(args.map, raster=raster_options(args))
    starts = start_cells(world, args.map)
    info = map_info(world, starts)
    if args.json:
        print(json.dumps(info.to_mapping(), indent=2))
    else:
        print("\n".join(describe(info, world.walls.duplicates_dropped)))
    say_notes(world.walls.notes)
    if args.picture is not None:
        from darepro.analysis.fig_maps import map_picture

        map_picture(world, starts, args.picture)
    return 0
