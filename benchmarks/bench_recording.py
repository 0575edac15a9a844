"""Benchmark episode recordings: file size and the time recording adds to an episode.

Usage::

    python benchmarks/bench_recording.py                       # maps/office.csv, NF, start 0
    python benchmarks/bench_recording.py --map MAP.csv --planner da --reps 5 --grid-every 16

Runs the same episode without and with recording, alternately, ``--reps`` times in this one
process (after a short warm-up of both, so that kernel compilation and Rerun's first-use
costs are not counted), and prints Markdown tables: one row per run, the ratios
(recorded / plain), and where the recording's bytes go, per entity. On a shared machine
wall time is noisy: the best of the runs is the robust figure, and the CPU time of the main
thread (where the simulator and the recorder run; Rerun encodes and writes in its own
threads) shows the recorder's cost without other processes' interference.

Budget (issue 5): an office recording at default settings is at most 25 MB, and recording
adds at most 20% to the episode's time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import pyarrow as pa
from rerun.chunk import RrdReader

sys.path.insert(0, str(Path(__file__).parent))

from darepro.config import EpisodeConfig, PlannerConfig
from darepro.recording import RecordingConfig, record_episode
from darepro.sim.setup import Setup
from darepro.world.truth import build_world
from synthetic import room_grid

SIZE_BUDGET_MB = 25.0
TIME_BUDGET = 0.20


def timed(fn):
    """Run ``fn``; return its value, wall time, main-thread CPU time, process CPU time (s)."""
    w, t, p = time.perf_counter(), time.thread_time(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.thread_time() - t, time.process_time() - p


def plain(world, start, cfg):
    ep = Setup(cfg).episode(world, start)
    for _ in ep.run():
        pass
    return ep.result


def entity_sizes(path):
    """Per entity: uncompressed Arrow bytes and LZ4-compressed IPC bytes (Rerun uses LZ4)."""
    sizes: dict[str, list[int]] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        rb = chunk.to_record_batch()
        sink = pa.BufferOutputStream()
        opts = pa.ipc.IpcWriteOptions(compression="lz4")
        with pa.ipc.new_stream(sink, rb.schema, options=opts) as w:
            w.write_batch(rb)
        s = sizes.setdefault(chunk.entity_path, [0, 0])
        s[0] += rb.nbytes
        s[1] += sink.getvalue().size
    return sizes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, help="map file (default maps/office.csv, else synthetic)")
    ap.add_argument("--planner", default="nf")
    ap.add_argument("--start", type=int, default=0, help="start location index")
    ap.add_argument("--reps", type=int, default=3, help="runs of each kind")
    ap.add_argument("--grid-every", type=int, default=RecordingConfig().grid_every)
    ap.add_argument("--ray-stride", type=int, default=RecordingConfig().ray_stride)
    args = ap.parse_args()

    cfg = EpisodeConfig(planner=PlannerConfig(args.planner))
    office = Path(__file__).parent.parent / "maps" / "office.csv"
    map_path = args.map if args.map is not None else (office if office.exists() else None)
    setup = Setup(cfg)
    if map_path is None:
        walls = room_grid()
        world = build_world(walls, cfg.grid, cfg.sensor.max_range_m)
        name = f"synthetic {walls.name}"
    else:
        world = setup.world(map_path)
        name = str(map_path)
    start = tuple(int(v) for v in setup.start_cells(world, map_path)[args.start])
    settings = RecordingConfig(grid_every=args.grid_every, ray_stride=args.ray_stride)

    with tempfile.TemporaryDirectory() as tmp:
        rrd = Path(tmp) / "episode.rrd"
        warm = EpisodeConfig(planner=cfg.planner, max_steps=300)
        plain(world, start, warm)
        record_episode(rrd, Setup(warm).episode(world, start), settings)

        runs = []
        for rep in range(args.reps):
            res, *t_plain = timed(lambda: plain(world, start, cfg))
            _, *t_rec = timed(lambda: record_episode(rrd, setup.episode(world, start), settings))
            size_mb = rrd.stat().st_size / 1e6
            runs.append((rep, t_plain, t_rec, size_mb))
        sizes = entity_sizes(rrd)

    print(
        f"## Recording benchmark: {args.planner} on {name}, start {args.start}: "
        f"{res.steps} steps, {res.plans} plans, d_T = {res.d_T_m:.1f} m; "
        f"grid_every={settings.grid_every}, ray_stride={settings.ray_stride}\n"
    )
    print("| rep | run | wall (s) | main-thread CPU (s) | process CPU (s) | file (MB) |")
    print("|---|---|---|---|---|---|")
    for rep, tp, tr, mb in runs:
        print(f"| {rep} | plain | {tp[0]:.3f} | {tp[1]:.3f} | {tp[2]:.3f} | |")
        print(f"| {rep} | recorded | {tr[0]:.3f} | {tr[1]:.3f} | {tr[2]:.3f} | {mb:.2f} |")

    def ratio(k, pick):
        return pick([r[2][k] for r in runs]) / pick([r[1][k] for r in runs]) - 1.0

    size = max(r[3] for r in runs)
    print("\n| measure | added by recording |")
    print("|---|---|")
    print(f"| wall time, best of {args.reps} each | {ratio(0, min):+.1%} |")
    print(f"| wall time, median | {ratio(0, statistics.median):+.1%} |")
    print(f"| main-thread CPU, best | {ratio(1, min):+.1%} |")
    print(f"| process CPU (all threads), best | {ratio(2, min):+.1%} |")
    ok_size = "yes" if size <= SIZE_BUDGET_MB else "NO"
    ok_time = "yes" if ratio(0, min) <= TIME_BUDGET else "NO"
    print(f"\nfile size {size:.2f} MB (budget {SIZE_BUDGET_MB:g} MB: {ok_size}); ")
    print(f"time added {ratio(0, min):+.1%} (budget {TIME_BUDGET:+.0%}: {ok_time})\n")

    total = sum(c for _, c in sizes.values())
    print("| entity | Arrow (MB) | LZ4 (MB) | share |")
    print("|---|---|---|---|")
    for ent, (raw, comp) in sorted(sizes.items(), key=lambda kv: -kv[1][1])[:12]:
        print(f"| {ent} | {raw / 1e6:.2f} | {comp / 1e6:.2f} | {comp / total:.0%} |")


if __name__ == "__main__":
    main()
