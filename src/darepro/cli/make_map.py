"""``darepro make-map``: generate an environment and its start locations."""

from __future__ import annotations

import argparse
from pathlib import Path

from darepro.output_paths import Output, check_outputs
from darepro.outputs import Staged, commit_together
from darepro.world import load_world
from darepro.world.generators import environment_names, get_environment, make_map
from darepro.world.mapfile import format_segments
from darepro.world.starts import N_STARTS, farthest_point_starts, starts_path_for, starts_text


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``make-map`` subcommand."""
    p = sub.add_parser(
        "make-map",
        help="generate an environment (office, cave, maze) and its start locations",
        description=(
            "Generate an environment from a seed and write it as a wall-segment CSV file, "
            f"with its {N_STARTS} start locations in NAME.starts.csv beside it. "
            "The same seed gives the same files, byte for byte."
        ),
    )
    p.add_argument(
        "environment", metavar="ENVIRONMENT", help=f"one of: {', '.join(environment_names())}"
    )
    p.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    p.add_argument("--out", required=True, type=Path, help="map file to write (NAME.csv)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Generate and write the map and its starts."""
    env = get_environment(args.environment)  # an unknown name fails here, listing the valid ones
    starts_file = starts_path_for(args.out)
    check_outputs([Output("--out", args.out), Output("--out (its start locations)", starts_file)])
    walls = make_map(env.name, args.seed)
    map_file = Staged(args.out, "--out")
    start_file = Staged(starts_file, "--out (its start locations)")
    try:  # the map and its start locations appear together, or neither
        map_file.write_bytes(format_segments(walls.segments, decimals=3).encode("utf-8"))
        world = load_world(map_file.path)  # the map as its file reads
        starts = farthest_point_starts(world, N_STARTS, seed=args.seed)
        start_file.write_bytes(starts_text(world, starts).encode("utf-8"))
        commit_together([map_file, start_file])
    finally:
        map_file.discard()
        start_file.discard()
    print(
        f"{env.name} (seed {args.seed}): {len(walls)} segments, "
        f"{world.interior_area_m2:.1f} m² interior -> {args.out}, {starts_file}"
    )
    return 0
