"""Benchmark building the simulator's world of a big image map: the segment index's grid
walk (``truth.build_segment_index``) against the STRtree query it replaced
(``segment_index_reference``), in one run, with the index checked equal.

Usage::

    python benchmarks/bench_world_build.py [--repeats 3]

The map is ``bench_raster.slam_like``: 1700 x 1000 pixels at 0.03 m, about 12 600 wall
segments once imported. "world" is ``build_world`` (raster, interior, segment index);
"index" is the segment index alone. Prints a Markdown table (best of ``--repeats``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the oracles

from bench_raster import RES, slam_like
from darepro.config import EpisodeConfig
from darepro.world import truth
from darepro.world.maps import import_raster
from darepro.world.raster import write_map_server
from oracles import segment_index_reference


def best_of(repeats: int, fn, *args) -> tuple[float, object]:
    """Return the least wall time of ``repeats`` calls of ``fn(*args)`` and its last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    d = Path(tempfile.mkdtemp())
    img = slam_like()
    write_map_server(d / "slam.yaml", img, RES, (-1.5, -2.0, 0.0))
    walls = import_raster(d / "slam.yaml").walls
    cfg = EpisodeConfig()
    reach = cfg.sensor.max_range_m
    frame = truth.frame_for(walls, cfg.grid)
    t_new, new = best_of(args.repeats, truth.build_segment_index, walls.segments, frame, reach)
    t_ref, ref = best_of(args.repeats, segment_index_reference, walls.segments, frame, reach)
    assert isinstance(new, truth.SegmentIndex) and isinstance(ref, truth.SegmentIndex)
    same = np.array_equal(new.starts, ref.starts) and np.array_equal(new.items, ref.items)
    t_world, _ = best_of(args.repeats, truth.build_world, walls, cfg.grid, reach)
    real = truth.build_segment_index
    truth.build_segment_index = segment_index_reference  # the world as it was built
    try:
        t_world_ref, _ = best_of(args.repeats, truth.build_world, walls, cfg.grid, reach)
    finally:
        truth.build_segment_index = real
    h, w = img.shape
    print(
        f"{w} x {h} px at {RES} m, {len(walls)} segments, {len(new.items)} bucket-segment "
        f"pairs, index identical: {same}; best of {args.repeats}\n"
    )
    print("| step | STRtree query (s) | grid walk (s) | ratio |")
    print("|---|---:|---:|---:|")
    print(f"| segment index | {t_ref:.3f} | {t_new:.3f} | {t_ref / t_new:.1f}x |")
    print(f"| world (raster, interior, index) | {t_world_ref:.3f} | {t_world:.3f} | "
          f"{t_world_ref / t_world:.1f}x |")  # fmt: skip
    if not same:
        raise SystemExit("the two indexes differ")


if __name__ == "__main__":
    main()
