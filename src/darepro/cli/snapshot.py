"""``darepro snapshot``: the planner state early in an episode, for Fig. 2."""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import numpy as np

from darepro.config import load_episode_config
from darepro.errors import ConfigError
from darepro.experiments import DA
from darepro.output_paths import Output, check_outputs
from darepro.outputs import write_bytes_atomic
from darepro.sim.planners.distance_advantage import advantage_field
from darepro.sim.setup import prepare


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``snapshot`` subcommand."""
    p = sub.add_parser(
        "snapshot",
        help="save the distance-advantage state at one planning step of an episode (Fig. 2)",
        description="Run a distance-advantage episode up to the first plan at or after "
        "--step and save the robot's map, its frontiers, the local window and the distance "
        "advantage of every reachable unexplored cell to an .npz file.",
    )
    p.add_argument("--map", required=True, type=Path, help="wall-segment CSV file")
    p.add_argument("--start", type=int, default=0, metavar="K", help="start location index")
    p.add_argument("--seed", type=int, default=None, help="episode seed")
    p.add_argument(
        "--step", type=int, required=True, help="snapshot at the first plan at or after this step"
    )
    p.add_argument("--config", type=Path, help="episode config YAML")
    p.add_argument("--out", required=True, type=Path, help="output .npz file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the episode to the snapshot step and write the state."""
    if args.step < 0:
        raise ConfigError(f"--step: {args.step} is out of range; expected >= 0")
    check_outputs([Output("--out", args.out)], [args.map] + ([args.config] if args.config else []))
    config = load_episode_config(args.config, seed=args.seed, planner={"name": DA})
    prepared = prepare(config, args.map, args.start, what="--start")
    world = prepared.world
    episode = prepared.episode()
    for rec in episode.run():
        if rec.step >= args.step and rec.decision is not None:
            ctx = episode.planning_context(rec.cell, rec.robot_map, rec.step)
            view, field = advantage_field(ctx)
            buf = io.BytesIO()
            np.savez_compressed(
                buf,
                grid=rec.robot_map.grid,
                frontier=rec.robot_map.frontier,
                window=np.array(view.window.bounds, dtype=np.int64),
                advantage=field,
                robot=np.array(rec.cell, dtype=np.int64),
                goal=np.array(rec.decision.goal, dtype=np.int64),
                path=rec.decision.path,
                origin_xy=np.array(world.frame.origin_xy),
                cell_size=np.float64(world.frame.cell_size),
                step=np.int64(rec.step),
                distance_m=np.float64(rec.distance_m),
            )
            write_bytes_atomic(args.out, buf.getvalue())
            print(f"snapshot of {args.map} start {args.start} at step {rec.step}: {args.out}")
            return 0
    raise ConfigError(
        f"--step: the episode ended at step {rec.step} before reaching step {args.step}"
    )
