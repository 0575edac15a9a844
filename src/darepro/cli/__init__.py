"""The ``darepro`` command line: one subcommand per pipeline stage.

Each subcommand lives in its own module with a ``register(subparsers)`` function; a bad
input ends with a one-line ``darepro: error: ...`` message and exit status 2, and nothing
half-written is left behind.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from darepro import __version__
from darepro.cli import (
    aggregate,
    check,
    check_planner,
    episode,
    fig_maps,
    make_clutter,
    make_figure,
    make_map,
    make_table,
    map_info,
    planners,
    report,
    snapshot,
    view,
    write_config,
)
from darepro.errors import DareproError

COMMANDS = [
    episode,
    planners,
    make_map,
    map_info,
    make_clutter,
    fig_maps,
    view,
    snapshot,
    write_config,
    aggregate,
    make_table,
    make_figure,
    report,
    check,
    check_planner,
]


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="darepro",
        description=(
            "Reproduce 'Information Gain Is Not All You Need' (Ericson, Pedro, Jensfelt, 2025)."
        ),
    )
    parser.add_argument("--version", action="version", version=f"darepro {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status: int = args.func(args)
    except DareproError as exc:
        print(f"darepro: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("darepro: interrupted", file=sys.stderr)
        return 130
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
