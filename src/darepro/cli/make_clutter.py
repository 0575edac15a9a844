"""``darepro make-clutter``: write a map with clutter triangles added (paper, VII-B)."""

from __future__ import annotations

import argparse
from pathlib import Path

from darepro.world.clutter import ROLES, ClutterConfig, make_clutter


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``make-clutter`` subcommand."""
    defaults = ClutterConfig()
    p = sub.add_parser(
        "make-clutter",
        help="write a cluttered copy of a map for one start location and role",
        description=(
            "Scatter ~1 m solid triangles over the reachable interior of a map, never "
            "disconnecting it or covering a start location, and write walls plus triangles as "
            "a map file. The set depends on (seed, start, role) only."
        ),
    )
    p.add_argument("--map", required=True, type=Path, help="clean wall-segment CSV file")
    p.add_argument("--start", required=True, type=int, metavar="K", help="start location index")
    p.add_argument("--role", required=True, help=f"one of: {', '.join(ROLES)}")
    p.add_argument("--seed", type=int, default=0, help="base clutter seed (default 0)")
    p.add_argument(
        "--density",
        type=float,
        default=defaults.density_per_100m2,
        help="triangles per 100 m² of interior (default %(default)s)",
    )
    p.add_argument("--out", required=True, type=Path, help="cluttered map file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the cluttered map."""
    from darepro.config import from_mapping
    from darepro.output_paths import Output, check_outputs
    from darepro.world.starts import starts_path_for

    starts = starts_path_for(args.out)
    check_outputs(
        [Output("--out", args.out), Output("--out (its start locations)", starts)],
        [args.map, starts_path_for(args.map)],
    )
    cfg = from_mapping(ClutterConfig, {"density_per_100m2": args.density}, where="--density")
    n = make_clutter(args.map, args.start, args.role, args.seed, args.out, cfg)
    print(f"{n} triangles ({args.role}, start {args.start}, seed {args.seed}) -> {args.out}")
    return 0
