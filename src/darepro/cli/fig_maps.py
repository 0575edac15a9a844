"""``darepro fig-maps``: draw the paper's Fig. 3 (the three environments)."""

from __future__ import annotations

import argparse
from pathlib import Path

DEFAULT_MAPS = [Path("maps/office.csv"), Path("maps/cave.csv"), Path("maps/maze.csv")]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``fig-maps`` subcommand."""
    p = sub.add_parser(
        "fig-maps",
        help="draw Fig. 3: the maps, their starts, a scan and the local window",
        description="Draw Fig. 3 of the paper and write it as PNG and PDF.",
    )
    p.add_argument(
        "--maps",
        nargs="+",
        type=Path,
        default=DEFAULT_MAPS,
        metavar="MAP",
        help="map files (default: maps/office.csv maps/cave.csv maps/maze.csv)",
    )
    p.add_argument(
        "--example",
        type=int,
        default=0,
        metavar="K",
        help="index of the example start in every map (default 0)",
    )
    p.add_argument("--out", required=True, type=Path, help="output file; written as .png and .pdf")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Draw the figure."""
    from darepro.analysis.fig_maps import fig_maps
    from darepro.output_paths import Output, check_outputs

    check_outputs([Output("--out", args.out.with_suffix(s)) for s in (".png", ".pdf")], args.maps)
    for path in fig_maps(args.maps, args.out, example=args.example):
        print(path)
    return 0
