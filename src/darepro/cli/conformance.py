"""``darepro conformance``: run reference traces of the public code and compare, plan by plan."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

DEFAULT_CONFIG = Path("protocols/public_code.yaml")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``conformance`` subcommand."""
    p = sub.add_parser(
        "conformance",
        help="run reference traces of the authors' public code and report where darepro departs",
        description="For each TRACE_DIR (a reference trace of the authors' public code: "
        "summary.json and plans.csv.gz), run its episode (map, planner, start) under the "
        "public-code protocol and compare every plan: the robot's position, the goal, the "
        "distance driven and the states so far, then the plans, states and d_T at the end. "
        "Print, per trace, 'identical' or the first plan where darepro departs (both sides), "
        "and the time darepro took to the reference's last state (wall clock and CPU) beside the "
        "reference's own wall time. "
        "Where the reference raised, darepro must match it up to there and record the event "
        "where it raised. Exit status 1 if any trace departs.",
    )
    p.add_argument("traces", type=Path, nargs="+", metavar="TRACE_DIR", help="trace folders")
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        help=f"the public-code protocol (default ROOT/{DEFAULT_CONFIG})",
    )
    p.add_argument(
        "--root",
        type=Path,
        default=Path("."),
        help="directory the traces' map paths are relative to (default: the current one)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check every trace; 1 if any departs."""
    from darepro.config import load_episode_config
    from darepro.conformance import check_trace, read_trace
    from darepro.errors import ConfigError

    config = load_episode_config(args.config or args.root / DEFAULT_CONFIG)
    folders = []
    for d in args.traces:
        if d.is_dir():
            folders.append(d)
        elif d.exists():  # a shell glob over a trace collection also meets its README
            print(f"darepro: skipped {d}: not a trace folder", file=sys.stderr)
        else:
            raise ConfigError(f"{d}: no such trace folder")
    if not folders:
        raise ConfigError("no trace folder given; expected folders with summary.json")
    traces = [read_trace(d) for d in folders]  # every folder read before anything runs
    for t in traces:
        if not (args.root / t.map).is_file():
            raise ConfigError(
                f"{t.name}: map {t.map} not found under {args.root}; expected the repository "
                "root (or --root DIR)"
            )
    width = max(len(t.name) for t in traces)
    departed = 0
    for t in traces:
        v = check_trace(t, config, args.root)
        head = f"{t.name:<{width}}  {t.planner:<6}"
        ratio = v.reference_s / v.seconds if v.seconds > 0 else math.inf
        timing = (
            f"{v.seconds:.2f} s ({v.cpu_seconds:.2f} s CPU), reference {v.reference_s:.2f} s "
            f"({ratio:.1f}x)"
        )
        if v.identical:
            upto = f" up to its error ({t.error})" if t.error else ""
            print(f"{head}  identical{upto}: {t.plans} plans, d_T {t.d_T_m:.3f} m; {timing}")
            continue
        departed += 1
        if v.departure is not None:
            print(f"{head}  departs at plan {v.departure}:")
            print(f"{'':<{width}}    darepro:   {_side(v.ours)}")
            print(f"{'':<{width}}    reference: {_side(v.theirs)}")
        else:
            print(f"{head}  departs at the end: {v.what}")
    print(f"{len(traces) - departed} of {len(traces)} traces identical")
    return 1 if departed else 0


def _side(state: object) -> str:
    if state is None:
        return "(no such plan)"
    x, y = state.xy  # type: ignore[attr-defined]
    gx, gy = state.goal_xy  # type: ignore[attr-defined]
    return (
        f"at ({x!r}, {y!r}) m, goal ({gx!r}, {gy!r}) m, "
        f"{state.distance_m!r} m driven, {state.states} states"  # type: ignore[attr-defined]
    )
