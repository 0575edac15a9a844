"""Benchmark the TSP planner's tour solvers, elkai (LKH-3) against networkx's Christofides.

Usage::

    python benchmarks/bench_tsp.py                         # maze, 600 steps, 40 segments
    python benchmarks/bench_tsp.py --map maps/office.csv --steps 1500 --max-clusters 40

Runs a ``tsp`` episode with a large ``max_clusters`` and records every distance matrix the
planner solves (robot + frontier segments, as in a real episode); then solves each one with
both solvers, one after another on one core, and prints the mean time per tour and the tour
lengths relative to the better of the two (and to the exact Held-Karp tour where it is
small enough). Ratios between the two solvers of one run are meaningful on a shared, noisy
machine; absolute times less so.
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import numpy as np

import darepro.sim.planners.tsp as tsp
from darepro.config import EpisodeConfig, PlannerConfig
from darepro.sim.setup import prepare


def cost(d, order):
    return d[0, order[0]] + sum(d[a, b] for a, b in itertools.pairwise(order))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, default=Path("maps/maze.csv"))
    ap.add_argument("--steps", type=int, default=600, help="episode steps (matrices recorded)")
    ap.add_argument("--max-clusters", type=int, default=40)
    ap.add_argument("--every", type=int, default=10, help="keep every n-th matrix")
    args = ap.parse_args()

    params = {"max_clusters": args.max_clusters, "solver": "elkai"}
    cfg = EpisodeConfig(planner=PlannerConfig("tsp", params), max_steps=args.steps)
    episode = prepare(cfg, args.map, 0).episode()
    matrices = []
    solve = tsp.open_tour

    def recording(d, solver="elkai", lkh_runs=1, exact_up_to=tsp.EXACT_UP_TO):
        if d.shape[0] - 1 > 3:
            matrices.append(d.copy())
        return solve(d, solver, lkh_runs, exact_up_to)

    tsp.open_tour = recording
    for _ in episode.run():
        pass
    tsp.open_tour = solve
    matrices = matrices[:: args.every]
    sizes = [m.shape[0] - 1 for m in matrices]
    print(f"{len(matrices)} tours from {args.map}, {min(sizes)}-{max(sizes)} segments")
    print("| solver | mean time per tour (ms) | mean length / best | worst | exact ratio (n<=12) |")
    print("|---|---|---|---|---|")
    lengths, times = {}, {}
    for solver in ("elkai", "christofides"):
        t0 = time.perf_counter()
        lengths[solver] = np.array([cost(d, solve(d, solver, 1, 0)) for d in matrices])
        times[solver] = (time.perf_counter() - t0) / len(matrices)
    best = np.minimum(lengths["elkai"], lengths["christofides"])
    small = [i for i, n in enumerate(sizes) if n <= tsp.EXACT_UP_TO]
    exact = np.array([cost(matrices[i], solve(matrices[i])) for i in small])
    for solver in ("elkai", "christofides"):
        r = lengths[solver] / best
        ex = lengths[solver][small] / exact if small else np.array([np.nan])
        print(
            f"| {solver} | {1000 * times[solver]:.2f} | {r.mean():.4f} | {r.max():.4f} | "
            f"{ex.mean():.4f} |"
        )


if __name__ == "__main__":
    main()
