"""Benchmark whole episodes: per-episode time, per-step time by phase, planning, memory.

Usage::

    python benchmarks/bench_episodes.py                      # office-scale synthetic map, NF
    python benchmarks/bench_episodes.py --map maps/office.csv --planners nf,da,ig --starts 3
    python benchmarks/bench_episodes.py --map maps/office.csv --planners ig:gain=true

A planner is a name, optionally followed by ``:key=value`` parameters. Prints one Markdown
table row per (planner, start) and a summary per planner. Each episode runs in a process
forked from this one (after the kernels are compiled), one after another on one core, so
that its peak memory can be read; ratios between rows of one run are meaningful even on a
shared, noisy machine, absolute times less so. The CPU column is the episode process's own
CPU time, which other processes on the machine inflate less than the wall time.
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
from darepro.sim.setup import Setup
from darepro.world.truth import build_world
from synthetic import room_grid


def run_one(world, start, cfg):
    """Run one episode; return its result, per-plan times (s), wall and CPU time (s)."""
    ep = Setup(cfg).episode(world, start)
    plan_s = []
    t0, c0 = time.perf_counter(), time.process_time()
    for rec in ep.run():
        if rec.decision is not None:
            plan_s.append(rec.planning_s)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return ep.result, np.array(plan_s), wall, cpu


# Where an episode's time goes: (label, module file suffix, function name), cumulative time.
PROFILE_PARTS = (
    ("sensing: lidar scan", "sim/lidar.py", "scan"),
    (
        "mapping: footprint, integration, frontier and wall penalty (one compiled pass)",
        "sim/robot_map.py",
        "observe_scan",
    ),
    ("planning: robot path search (Dijkstra kernel)", "sim/paths.py", "_dijkstra_kernel"),
    ("planning: predictions", "sim/predictions.py", "predict"),
    ("planning: DA distance fields outside the B&B kernel", "sim/distances.py", "distances"),
    (
        "planning: DA branch and bound (kernel)",
        "planners/distance_advantage.py",
        "_branch_and_bound_kernel",
    ),
    ("planning: IG tree of paths", "sim/gain/tree.py", "tree_in_region"),
    ("planning: IG naive footprints", "sim/gain/footprints.py", "_gather_naive"),
    ("planning: IG true footprints", "sim/gain/footprints.py", "true_rows"),
    ("planning: IG union along the tree", "sim/gain/tree.py", "_tree_gain_kernel"),
    ("planning: decision check", "planners/base.py", "check_decision"),
)


def profile_one(world, start, cfg):
    """Run one episode under cProfile; return [(label, seconds)], plans and the wall time."""
    import cProfile
    import pstats

    prof = cProfile.Profile()
    prof.enable()
    res, _, wall, _ = run_one(world, start, cfg)
    prof.disable()
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    parts = []
    for label, suffix, func in PROFILE_PARTS:
        cum = sum(v[3] for (f, _, name), v in stats.items() if f.endswith(suffix) and name == func)
        parts.append((label, cum))
    t = res.timings_s
    parts.append(
        (
            "planning: everything else",
            t["planning"] - sum(c for lab, c in parts if lab.startswith("planning")),
        )
    )
    return parts, res.plans, t, wall


def _profile_child(conn, world, start, cfg):
    conn.send(profile_one(world, start, cfg))
    conn.close()


def _child(conn, world, start, cfg):
    res, plan_s, wall, cpu = run_one(world, start, cfg)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    conn.send((res, plan_s, wall, cpu, peak_mb))
    conn.close()


def planner_config(token: str) -> PlannerConfig:
    """``ig:gain=true:lambda_m=2`` -> PlannerConfig("ig", {"gain": "true", "lambda_m": 2.0})."""
    name, *pairs = token.split(":")
    params: dict[str, object] = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        try:
            params[key] = float(value)
        except ValueError:
            params[key] = value
    return PlannerConfig(name, params)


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
    ap.add_argument(
        "--profile", action="store_true", help="instead: where the time of start 0 goes, by phase"
    )
    args = ap.parse_args()

    cfg0 = EpisodeConfig()
    setup = Setup(cfg0)
    if args.map is None:
        walls = room_grid()
        world = build_world(walls, cfg0.grid, cfg0.sensor.max_range_m)
        starts = setup.start_cells(world, None)
        name = walls.name
    else:
        world = setup.world(args.map)
        starts = setup.start_cells(world, args.map)
        name = str(args.map)
    print(
        f"map: {name}, {len(world.walls)} walls, grid {world.frame.shape}, "
        f"interior {world.interior_area_m2:.0f} m2"
    )
    # Compile (or load the numba cache) before timing: a short episode of every planner, so
    # that no planner's first timed episode pays for compiling its kernels.
    for planner in ["nf", *args.planners.split(",")]:
        cfg_warm = EpisodeConfig(planner=planner_config(planner), max_steps=40)
        start0 = (int(starts[0][0]), int(starts[0][1]))
        for _ in Setup(cfg_warm).episode(world, start0).run():
            pass

    if args.profile:
        print_profile(world, (int(starts[0][0]), int(starts[0][1])), args.planners)
        return
    print()
    print(
        "| planner | start | d_T (m) | steps | plans | episode (s) | CPU (s) | steps/s "
        "| sensing (us/step) | mapping (us/step) | planning (ms/plan) median | p95 "
        "| peak RSS (MB) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    summary = {}
    for planner in args.planners.split(","):
        cfg = EpisodeConfig(planner=planner_config(planner))
        rows = []
        for k in range(args.starts):
            start = (int(starts[k][0]), int(starts[k][1]))
            res, plan_s, wall, cpu, peak_mb = run_forked(world, start, cfg)
            t = res.timings_s
            n = max(res.steps, 1)
            rows.append((wall, cpu))
            print(
                f"| {planner} | {k} | {res.d_T_m:.1f} | {res.steps} | {res.plans} | {wall:.2f} "
                f"| {cpu:.2f} | {res.steps / wall:.0f} | {1e6 * t['sensing'] / n:.0f} "
                f"| {1e6 * t['mapping'] / n:.0f} "
                f"| {1e3 * np.median(plan_s):.3f} | {1e3 * np.percentile(plan_s, 95):.3f} "
                f"| {peak_mb:.0f} |",
                flush=True,
            )
        summary[planner] = rows
    print()
    for planner, rows in summary.items():
        walls, cpus = np.array(rows).T
        print(
            f"{planner}: episode wall mean {walls.mean():.2f} s, median {np.median(walls):.2f} s; "
            f"CPU mean {cpus.mean():.2f} s, median {np.median(cpus):.2f} s; {len(rows)} starts"
        )
    print("peak RSS: of the process running the episode (numba, NumPy and the world included)")


def print_profile(world, start, planners: str) -> None:
    """Print, per planner, the share of the episode each phase takes (cProfile, start 0)."""
    ctx = multiprocessing.get_context("fork")
    for planner in planners.split(","):
        parent, child = ctx.Pipe()
        cfg = EpisodeConfig(planner=planner_config(planner))
        proc = ctx.Process(target=_profile_child, args=(child, world, start, cfg))
        proc.start()
        parts, plans, t, wall = parent.recv()
        proc.join()
        total = t["total"]
        print(f"\n{planner}: {plans} plans, episode {wall:.2f} s under cProfile")
        print("| phase | s | share | per plan (ms) |")
        print("|---|---|---|---|")
        for label, sec in [
            ("sensing (all)", t["sensing"]),
            ("mapping (all)", t["mapping"]),
            ("planning (all)", t["planning"]),
            *parts,
        ]:
            if sec > 0.0005 * total:
                print(
                    f"| {label} | {sec:.2f} | {100 * sec / total:.1f}% "
                    f"| {1e3 * sec / max(plans, 1):.3f} |"
                )


if __name__ == "__main__":
    main()
