"""``darepro import-map``: convert a map_server YAML or PGM/PNG image to a wall-segment CSV."""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

from darepro.cli.map_options import add_map_options, raster_options
from darepro.config import EpisodeConfig
from darepro.errors import ConfigError
from darepro.world.mapfile import write_segments
from darepro.world.maps import import_raster
from darepro.world.raster import is_raster_path
from darepro.world.starts import starts_path_for
from darepro.world.truth import build_world


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``import-map`` subcommand."""
    p = sub.add_parser(
        "import-map",
        help="convert an occupancy image (map_server .yaml, .pgm, .png) to a segment CSV",
        description=(
            "Read a ROS map_server map (or a bare image with --resolution), turn the boundary "
            "of its interior into wall segments and write them as a CSV map that every other "
            "command reads. A start-location file beside the input (NAME.starts.csv) is "
            "copied beside the output."
        ),
    )
    p.add_argument("map", metavar="IN", type=Path, help="map_server .yaml, or .pgm/.png")
    p.add_argument("--out", required=True, type=Path, help="wall-segment CSV to write")
    add_map_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Convert, check that the simulator's world has an interior, write."""
    if not is_raster_path(args.map):
        raise ConfigError(f"{args.map}: expected a .yaml, .yml, .pgm or .png map to import")
    if args.out.suffix.lower() != ".csv":
        raise ConfigError(f"--out: {str(args.out)!r}; expected a .csv file")
    t0 = time.perf_counter()
    imp = import_raster(args.map, raster_options(args))
    seconds = time.perf_counter() - t0
    cfg = EpisodeConfig()
    world = build_world(imp.walls, cfg.grid, cfg.sensor.max_range_m)
    if world.interior.sum() == 0:
        raise ConfigError(
            f"{args.map}: the interior ({imp.interior_area_m2:.2f} m²) holds no free "
            f"{cfg.grid.cell_size_m:g} m cell of the simulator"
        )
    write_segments(args.out, imp.walls)
    starts = starts_path_for(args.map)
    if starts.exists():
        shutil.copyfile(starts, starts_path_for(args.out))
    h, w = imp.raster.shape
    print(
        f"{args.map}: {w} x {h} pixels of {imp.raster.resolution_m:g} m, "
        f"{len(imp.walls)} segments ({imp.n_boundary} boundary, {imp.n_hatch} hatch), "
        f"interior {imp.interior_area_m2:.1f} m² ({world.interior_area_m2:.1f} m² in "
        f"{cfg.grid.cell_size_m:g} m cells), {imp.specks_removed} specks removed, "
        f"{len(imp.gaps_closed)} gaps closed, {seconds:.2f} s -> {args.out}"
    )
    for gap in imp.gaps_closed:
        print(f"  closed gap at {gap.describe()}")
    return 0
