"""Time single episodes under the ablation's protocols, and report their d_T.

    .venv/bin/python benchmarks/bench_protocols.py --map maps/office.csv --planner nf \\
        --protocols paper,paper+mapping,public --start 0

Each protocol is an ablation row name (darepro.analysis.ablation.rows) or a signature; one
episode per protocol, in this process, one after another. Prints d_T, steps, plans,
termination and the wall time of the episode loop (``--max-steps`` ends them early, for a
cost ratio between protocols measured in one run) (the first episode also pays for
compiling the numba kernels unless they are cached).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from darepro.analysis.ablation import row_by_name, settings, signature
from darepro.config import EpisodeConfig, PlannerConfig, apply_sets
from darepro.sim.planners import planner_params_type
from darepro.sim.setup import prepare


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", required=True)
    ap.add_argument("--planner", default="nf")
    ap.add_argument("--protocols", default="paper,public")
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--max-steps", type=int, default=None, help="end episodes after this many")
    args = ap.parse_args()
    for name in args.protocols.split(","):
        on = row_by_name(name).on
        params = planner_params_type(args.planner)
        base = EpisodeConfig(
            planner=PlannerConfig(args.planner, params() if params is not None else None)
        )
        cfg = apply_sets(base, settings(on, args.planner))
        if args.max_steps is not None:
            cfg = dataclasses.replace(cfg, max_steps=args.max_steps)
        episode = prepare(cfg, args.map, args.start).episode()
        t0 = time.perf_counter()
        for _ in episode.run():
            pass
        dt = time.perf_counter() - t0
        res = episode.result
        assert res is not None
        print(
            f"{name:18s} {signature(on, args.planner):30s} {args.planner} d_T={res.d_T_m:8.1f} m "
            f"steps={res.steps:6d} plans={res.plans:5d} {res.termination} "
            f"known={res.known_interior_fraction:.4f} {res.extra or ''} wall={dt:6.1f} s",
            flush=True,
        )


if __name__ == "__main__":
    main()
