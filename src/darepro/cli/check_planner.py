"""``darepro check-planner``: run the planner contract checks on one planner."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``check-planner`` subcommand."""
    p = sub.add_parser(
        "check-planner",
        help="run the planner contract checks (reachable frontier goals, valid paths, "
        "determinism) on a planner",
        description="Run whole episodes of a planner on small hand-made maps and check every "
        "decision: the goal is a reachable frontier, the path is 8-connected through known "
        "free cells, the same state gives the same decision, and the map gets explored.",
    )
    p.add_argument(
        "planner",
        help="planner name, entry point, package.module:function, or path/to/file.py:NAME "
        "(a function of the file or a name it registers; no PYTHONPATH needed)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check the planner; a violation is an error (exit status 2)."""
    from darepro.api import check_planner, contract_maps

    check_planner(args.planner)
    print(f"planner {args.planner!r}: contract kept on {', '.join(contract_maps())}")
    return 0
