"""``darepro import-map``: convert a map_server YAML or PGM/PNG image to a wall-segment CSV."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from darepro.cli.map_options import add_map_options, raster_options, say_notes
from darepro.errors import ConfigError, StartLocationError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``import-map`` subcommand."""
    p = sub.add_parser(
        "import-map",
        help="convert an occupancy image (map_server .yaml, .pgm, .png) to a segment CSV",
        description=(
            "Read a ROS map_server map (or a bare image with --resolution), turn the boundary "
            "of its interior into wall segments and write them as a CSV map that every other "
            "command reads. A start-location file beside the input (NAME.starts.csv) is "
            "checked against the imported map and copied beside the output."
        ),
    )
    p.add_argument("map", metavar="IN", type=Path, help="map_server .yaml, or .pgm/.png")
    p.add_argument("--out", required=True, type=Path, help="wall-segment CSV to write")
    p.add_argument(
        "--new-starts",
        action="store_true",
        help="write start locations sampled on the imported map (farthest-point, seed 0) "
        "instead of copying the input's NAME.starts.csv",
    )
    add_map_options(p)
    p.set_defaults(func=run)


def origin_note(image: Path, origin_given: bool) -> str | None:
    """Say which origin a bare image is placed at, and where a YAML beside it puts it."""
    from darepro.world.mapserver import IMAGE_SUFFIXES, YAML_SUFFIXES

    if origin_given or image.suffix.lower() not in IMAGE_SUFFIXES:
        return None
    note = (
        f"{image} is a bare image: origin 0,0,0 assumed (its lower-left corner at x=0, y=0 m); "
        "pass --origin X,Y[,YAW] to place it elsewhere"
    )
    yaml_origin = _origin_beside(image, YAML_SUFFIXES)
    if yaml_origin is not None:
        yaml_path, origin = yaml_origin
        note += f" ({yaml_path} beside it, which names this image, has origin {origin})"
    return note


def _origin_beside(image: Path, suffixes: tuple[str, ...]) -> tuple[Path, list[float]] | None:
    """Return ``(yaml, origin)`` of a map_server YAML beside ``image`` that names it, if any."""
    from darepro.errors import DareproError
    from darepro.world.mapserver import read_map_yaml

    for suffix in suffixes:
        candidate = image.with_suffix(suffix)
        if not candidate.is_file():
            continue
        try:
            meta = read_map_yaml(candidate)
        except DareproError:
            continue
        if (candidate.parent / meta["image"]).resolve() == image.resolve():
            return candidate, meta["origin"]
    return None


def run(args: argparse.Namespace) -> int:
    """Convert, check the simulator's world and the start locations, then write."""
    from darepro.config import EpisodeConfig
    from darepro.output_paths import Output, check_outputs
    from darepro.outputs import write_files
    from darepro.world.mapfile import format_segments
    from darepro.world.maps import import_raster
    from darepro.world.mapserver import YAML_SUFFIXES, is_raster_path
    from darepro.world.starts import (
        farthest_point_starts,
        read_starts,
        starts_path_for,
        starts_text,
    )
    from darepro.world.truth import build_world

    if not is_raster_path(args.map):
        raise ConfigError(f"{args.map}: expected a .yaml, .yml, .pgm or .png map to import")
    if args.out.suffix.lower() != ".csv":
        raise ConfigError(f"--out: {str(args.out)!r}; expected a .csv file")
    starts_in = starts_path_for(args.map)
    starts_out = starts_path_for(args.out)
    outputs = [Output("--out", args.out)]
    if args.new_starts or starts_in.exists():
        outputs.append(Output("--out (its start locations)", starts_out))
    check_outputs(outputs, [args.map, starts_in])
    opts = raster_options(args)
    origin = origin_note(args.map, args.origin is not None)
    t0 = time.perf_counter()
    imp = import_raster(args.map, opts)
    seconds = time.perf_counter() - t0
    cfg = EpisodeConfig()
    world = build_world(imp.walls, cfg.grid, cfg.sensor.max_range_m)
    if world.interior.sum() == 0:
        raise ConfigError(
            f"{args.map}: the free area ({imp.free_area_m2:.2f} m²) holds no free "
            f"{cfg.grid.cell_size_m:g} m cell of the simulator"
        )
    starts_bytes: bytes | None = None
    if args.new_starts:
        starts_how = "sampled"
    elif starts_in.exists():
        try:
            read_starts(starts_in, world)  # every start a free interior cell of the new map
        except StartLocationError as exc:
            hint = "was the image placed where the starts were made? "
            if origin is not None:
                hint += "origin 0,0,0 was assumed: pass --origin X,Y[,YAW]"
                beside = _origin_beside(args.map, YAML_SUFFIXES)
                if beside is not None:
                    x, y, yaw = beside[1]
                    hint += f" (--origin={x!r},{y!r},{yaw!r} as {beside[0]} beside it says)"
                hint += "; "
            raise StartLocationError(
                f"{exc}; the start locations beside {args.map} do not fit the imported map "
                f"({hint}or pass --new-starts to sample new ones)"
            ) from None
        starts_bytes = starts_in.read_bytes()
        starts_how = f"checked and copied from {starts_in}"
    else:
        starts_how = ""
    if args.new_starts:
        starts_bytes = starts_text(world, farthest_point_starts(world)).encode("utf-8")
    files = [(args.out, format_segments(imp.walls.segments).encode("utf-8"))]
    if starts_bytes is not None:
        files.append((starts_out, starts_bytes))
    write_files(files)  # the map and its start locations: both, or neither
    h, w = imp.raster.shape
    print(
        f"{args.map}: {w} x {h} pixels of {imp.raster.resolution_m:g} m, "
        f"{len(imp.walls)} segments ({imp.n_boundary} boundary, {imp.n_hatch} hatch), "
        f"free area {imp.free_area_m2:.1f} m², interior {world.interior_area_m2:.1f} m² in "
        f"{cfg.grid.cell_size_m:g} m cells, {imp.specks_removed} specks removed, "
        f"{len(imp.gaps_closed)} gaps closed, {seconds:.2f} s -> {args.out}"
    )
    if starts_how:
        print(f"  start locations {starts_how} -> {starts_out}")
    say_notes([origin, *imp.walls.notes])
    return 0
