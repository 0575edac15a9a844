"""``darepro planners``: list the registered planners."""

from __future__ import annotations

import argparse

from darepro.sim.planners import planner_infos


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``planners`` subcommand."""
    p = sub.add_parser("planners", help="list the registered planners and their parameters")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """List planners: name, label and description, then parameters and predictions.

    Built-in planners are described from their source, so listing them imports no numba
    kernel (:func:`darepro.sim.planners.planner_infos`).
    """
    for info in planner_infos():
        print(f"{info.name:8s} {info.label:9s} {info.summary}")
        if info.params:
            params = ", ".join(f"{k}={v!r}" for k, v in info.params)
            print(f"{'':8s} parameters: {params}")
        print(f"{'':8s} predictions: {info.predictions}")
    return 0
