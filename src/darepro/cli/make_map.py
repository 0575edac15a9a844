"""``darepro make-map``: generate an environment and its start locations."""

from __future__ import annotations

import argparse
from pathlib import Path

from darepro.config import EpisodeConfig
from darepro.world import load_world
from darepro.world.generators import environment_names, get_environment, make_map
from darepro.world.mapfile import write_segments
from darepro.world.starts import N_STARTS, farthest_point_starts, starts_path_for, write_starts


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
    walls = make_map(env.name, args.seed)
    write_segments(args.out, walls, decimals=3)
    world = load_world(args.out, EpisodeConfig())
    starts_file = starts_path_for(args.out)
    write_starts(starts_file, world, farthest_point_starts(world, N_STARTS, seed=args.seed))
    print(
        f"{env.name} (seed {args.seed}): {len(walls)} segments, "
        f"{world.interior_area_m2:.1f} m² interior -> {args.out}, {starts_file}"
    )
    return 0
