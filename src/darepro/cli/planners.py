"""``darepro planners``: list the registered planners."""

from __future__ import annotations

import argparse
import dataclasses

from darepro.sim.planners import get_planner, planner_names


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``planners`` subcommand."""
    p = sub.add_parser("planners", help="list the registered planners and their parameters")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """List planners, one per line, with their parameters and defaults."""
    for name in planner_names():
        spec = get_planner(name)
        params = ""
        if spec.params_type is not None:
            fields = dataclasses.fields(spec.params_type)
            params = " (" + ", ".join(f"{f.name}={f.default!r}" for f in fields) + ")"
        print(f"{name:6s} {spec.summary}{params}")
    return 0
