"""Time darepro's public-code protocol against the public code's own wall time, trace by trace.

    .venv/bin/python benchmarks/bench_conformance.py tests/reference/public-code/* --repeat 2

For every reference trace (``tests/reference/public-code/``), runs its episode as
``darepro conformance`` does, ``--repeat`` times in this process after one short warm-up
episode (so that no run pays for compiling the numba kernels), and keeps each trace's
fastest run. Times run from the episode's start to the reference's last state (its end, or
where it raised). Prints one line per trace and then one per planner: the reference's wall
time (``summary.json``'s ``wall_s``, measured on a 2-core machine shared with other work, a
loose figure), darepro's wall-clock and CPU time, and their ratios; the smallest ratio of a
planner's traces is its guaranteed speed-up. A trace that departs is reported and fails the
script (exit 1): timings of a different episode mean nothing here.
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import sys
from pathlib import Path

from darepro.config import load_episode_config
from darepro.conformance import Trace, Verdict, check_trace, read_trace

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("traces", nargs="+", type=Path)
    ap.add_argument("--repeat", type=int, default=1, help="runs per trace (the fastest is kept)")
    ap.add_argument("--config", type=Path, default=ROOT / "protocols" / "public_code.yaml")
    args = ap.parse_args()
    config = load_episode_config(args.config)
    traces = [read_trace(d) for d in args.traces if d.is_dir()]
    threads = os.environ.get("NUMBA_NUM_THREADS", "default")
    machine = platform.processor() or platform.machine()
    print(
        f"# {machine}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"NUMBA_NUM_THREADS={threads}"
    )
    _warm_up(config)
    best: dict[str, Verdict] = {}
    for t in traces:
        for _ in range(args.repeat):
            v = check_trace(t, config, ROOT)
            if not v.identical:
                print(f"{t.name}: departs ({v.departure}, {v.what}); no timing", file=sys.stderr)
                return 1
            if t.name not in best or v.seconds < best[t.name].seconds:
                best[t.name] = v
    print(
        f"{'trace':<12} {'planner':<7} {'reference s':>11} {'darepro s':>9} {'CPU s':>7} "
        f"{'ratio':>7} {'ratio CPU':>9}"
    )
    by_planner: dict[str, list[tuple[Trace, Verdict]]] = collections.defaultdict(list)
    for t in traces:
        v = best[t.name]
        by_planner[t.planner].append((t, v))
        print(
            f"{t.name:<12} {t.planner:<7} {t.wall_s:>11.2f} {v.seconds:>9.2f} "
            f"{v.cpu_seconds:>7.2f} {t.wall_s / v.seconds:>6.1f}x {t.wall_s / v.cpu_seconds:>8.1f}x"
        )
    print()
    print(
        f"{'planner':<7} {'traces':>6} {'reference s':>11} {'darepro s':>9} {'CPU s':>7} "
        f"{'ratio':>7} {'smallest':>8}"
    )
    for planner, rows in by_planner.items():
        ref = sum(t.wall_s for t, _ in rows)
        ours = sum(v.seconds for _, v in rows)
        cpu = sum(v.cpu_seconds for _, v in rows)
        low = min(t.wall_s / v.seconds for t, v in rows)
        print(
            f"{planner:<7} {len(rows):>6} {ref:>11.2f} {ours:>9.2f} {cpu:>7.2f} "
            f"{ref / ours:>6.1f}x {low:>7.1f}x"
        )
    return 0


def _warm_up(config: object) -> None:
    """Compile (or load) every kernel the profile uses with one short episode per planner."""
    import dataclasses

    from darepro.config import EpisodeConfig, PlannerConfig
    from darepro.sim.setup import prepare

    assert isinstance(config, EpisodeConfig)
    for name in ("nf", "da", "ig", "tsp"):
        planner = config.planner if config.planner.name == name else PlannerConfig(name)
        cfg = dataclasses.replace(config, planner=planner, max_steps=40)
        for _ in prepare(cfg, ROOT / "maps" / "maze.csv", 0).episode().run():
            pass


if __name__ == "__main__":
    sys.exit(main())
