"""Benchmark whole episodes: per-episode time, per-step time by phase, planning, memory.

Usage::

    python benchmarks/bench_episodes.py                      # office-scale synthetic map, NF
    python benchmarks/bench_episodes.py --map maps/office.csv --planners nf,da,ig --starts 3

Prints one Markdown table row per (planner, start) and a summary per planner. Each episode
runs in a process forked from this one (after the kernels are compiled), one after another
on one core, so that its peak memory can be read; ratios between rows of one run are
meaningful even on a shared, noisy machine, absolute times less so.
"""

from __future__ import annotations

import argparse
import multiprocessing
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from darepro.config import EpisodeConfig, PlannerConfig
from darepro.sim.episode import Episode
from darepro.world import load_world
from darepro.world.starts import start_cells
from darepro.world.truth import build_world
from synthetic import room_grid


def run_one(world, start, cfg):
    """Run one episode; return its result, per-plan times (s) and wall time (s)."""
    ep = Episode(world, start, cfg)
    plan_s = []
    t0 = time.perf_counter()
    for rec in ep.run():
        if rec.decision is not None:
            plan_s.append(rec.planning_s)
    wall = time.perf_counter() - t0
    return ep.result, np.array(plan_s), wall


def _child(conn, world, start, cfg):
    res, plan_s, wall = run_one(world, start, cfg)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    conn.send((res, plan_s, wall, peak_mb))
    conn.close()


def run_forked(world, start, cfg):
    """Run one episode in a forked process; also return that process's peak RSS (MB)."""
    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_child, args=(child, world, start, cfg))
    proc.start()
    out = parent.recv()
    proc.join()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, help="map file (default: synthetic 156 x 64 m room grid)")
    ap.add_argument("--planners", default="nf", help="comma-separated planner names")
    ap.add_argument("--starts", type=int, default=3, help="number of start locations")
    args = ap.parse_args()

    cfg0 = EpisodeConfig()
    if args.map is None:
        walls = room_grid()
        world = build_world(walls, cfg0.grid, cfg0.sensor.max_range_m)
        starts = start_cells(world, None)
        name = walls.name
    else:
        world = load_world(args.map, cfg0)
        starts = start_cells(world, args.map)
        name = str(args.map)
    print(
        f"map: {name}, {len(world.walls)} walls, grid {world.frame.shape}, "
        f"interior {world.interior_area_m2:.0f} m2"
    )
    # Compile (or load the numba cache) before timing.
    warm = Episode(world, (int(starts[0][0]), int(starts[0][1])), EpisodeConfig(max_steps=5))
    for _ in warm.run():
        pass

    print()
    print(
        "| planner | start | d_T (m) | steps | plans | episode (s) | steps/s | sensing (us/step) "
        "| mapping (us/step) | planning (ms/plan) median | p95 | peak RSS (MB) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    summary = {}
    for planner in args.planners.split(","):
        cfg = EpisodeConfig(planner=PlannerConfig(planner))
        rows = []
        for k in range(args.starts):
            start = (int(starts[k][0]), int(starts[k][1]))
            res, plan_s, wall, peak_mb = run_forked(world, start, cfg)
            t = res.timings_s
            n = max(res.steps, 1)
            rows.append(wall)
            print(
                f"| {planner} | {k} | {res.d_T_m:.1f} | {res.steps} | {res.plans} | {wall:.2f} "
                f"| {res.steps / wall:.0f} | {1e6 * t['sensing'] / n:.0f} "
                f"| {1e6 * t['mapping'] / n:.0f} "
                f"| {1e3 * np.median(plan_s):.3f} | {1e3 * np.percentile(plan_s, 95):.3f} "
                f"| {peak_mb:.0f} |",
                flush=True,
            )
        summary[planner] = rows
    print()
    for planner, rows in summary.items():
        print(f"{planner}: mean episode {np.mean(rows):.2f} s over {len(rows)} starts")
    print("peak RSS: of the process running the episode (numba, NumPy and the world included)")


if __name__ == "__main__":
    main()
