"""Benchmark image maps: import time and segment count of a 1700 x 1000 pixel map at 0.03 m,
and nearest-frontier per-step time on it against the office.

Usage::

    python benchmarks/bench_raster.py [--repeats 3] [--steps 3000]

The map is drawn like a SLAM map: a 51 x 30 m floor of rooms along two corridors with
0.15 m walls, ragged wall faces (boundary pixels flipped at random), 400 specks of noise,
an unknown margin and unknown blobs. Import = reading the YAML and PGM and converting them
to walls (best of ``--repeats``). The episodes run ``--steps`` steps of nearest frontier
from start 0 of each map, alternately, and report the time per step (best of repeats).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from darepro.config import EpisodeConfig, from_mapping, to_mapping
from darepro.sim.setup import Setup
from darepro.world.maps import import_raster
from darepro.world.raster import write_map_server
from darepro.world.truth import World, build_world

RES = 0.03


def slam_like(h: int = 1000, w: int = 1700, seed: int = 0) -> np.ndarray:
    """Return a map_saver-style image (0 occupied, 254 free, 205 unknown), row 0 at the top."""
    rng = np.random.default_rng(seed)
    t = 5  # 0.15 m walls
    img = np.full((h, w), 205, np.uint8)
    m = 30
    img[m : h - m, m : w - m] = 0
    img[m + t : h - m - t, m + t : w - m - t] = 254
    door = 30  # 0.9 m
    # two corridors of 2 m across, rooms of about 4 x 5 m above, between and below
    rows = [m + t, 330, 400, 600, 670, h - m - t]
    for r in rows[1:-1]:
        img[r : r + t, m : w - m] = 0
    for band, (r0, r1) in enumerate(
        [(rows[0], rows[1]), (rows[2] + t, rows[3]), (rows[4] + t, rows[5])]
    ):
        for c in range(m + 150 + 20 * band, w - m - 100, 160):
            img[r0:r1, c : c + t] = 0
        for c in range(m + t + 40, w - m - 100, 160):
            if band in (0, 1):
                img[rows[1 + 2 * band] : rows[1 + 2 * band] + t, c : c + door] = 254
            if band in (1, 2):
                img[rows[2 * band] : rows[2 * band] + t, c + 60 : c + 60 + door] = 254
    # ragged faces: flip a third of the pixels next to a wall face
    occ = img == 0
    face = np.zeros_like(occ)
    face[1:-1, 1:-1] = occ[1:-1, 1:-1] & ~(
        occ[:-2, 1:-1] & occ[2:, 1:-1] & occ[1:-1, :-2] & occ[1:-1, 2:]
    )
    flip = face & (rng.random(occ.shape) < 0.33)
    near_free = np.zeros_like(occ)
    near_free[1:-1, 1:-1] = (img[:-2, 1:-1] == 254) | (img[2:, 1:-1] == 254)
    img[flip & near_free] = 254
    # specks and unknown blobs in the rooms
    free_r, free_c = np.nonzero(img == 254)
    pick = rng.choice(len(free_r), size=400, replace=False)
    img[free_r[pick], free_c[pick]] = 0
    for k in range(12):
        r, c = free_r[pick[k]], free_c[pick[k]]
        img[max(r - 4, 0) : r + 4, max(c - 4, 0) : c + 4] = 205
    return img


def steps_per_second(world: World, start: tuple[int, int], cfg: EpisodeConfig) -> tuple[int, float]:
    ep = Setup(cfg).episode(world, start)
    t0 = time.perf_counter()
    n = 0
    for _ in ep.run():
        n += 1
    return n, (time.perf_counter() - t0) / max(n, 1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    d = Path(tempfile.mkdtemp())
    img = slam_like()
    write_map_server(d / "slam.yaml", img, RES, (-1.5, -2.0, 0.0))
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        imp = import_raster(d / "slam.yaml")
        times.append(time.perf_counter() - t0)
    h, w = img.shape
    print(
        f"map {w} x {h} px at {RES} m: import best {min(times):.2f} s (all "
        f"{', '.join(f'{t:.2f}' for t in times)}), {len(imp.walls)} segments "
        f"({imp.n_boundary} boundary, {imp.n_hatch} hatch), {imp.specks_removed} specks removed, "
        f"interior {imp.interior_area_m2:.1f} m²"
    )
    cfg = from_mapping(EpisodeConfig, {**to_mapping(EpisodeConfig()), "max_steps": args.steps})
    t0 = time.perf_counter()
    slam = build_world(imp.walls, cfg.grid, cfg.sensor.max_range_m)
    print(
        f"world of the image map: {time.perf_counter() - t0:.2f} s, "
        f"{slam.interior_area_m2:.1f} m² interior"
    )
    setup = Setup(cfg)
    office = setup.world("maps/office.csv")
    worlds = {
        "office": (office, tuple(int(v) for v in setup.start_cells(office, "maps/office.csv")[0])),
        "image": (slam, tuple(int(v) for v in setup.start_cells(slam, None)[0])),
    }
    best: dict[str, float] = {}
    for _ in range(args.repeats):
        for name, (world, start) in worlds.items():
            n, per = steps_per_second(world, start, cfg)
            best[name] = min(best.get(name, np.inf), per)
            print(f"  {name}: {n} steps, {1e3 * per:.3f} ms/step")
    print(
        f"NF per step, best of {args.repeats}: office {1e3 * best['office']:.3f} ms "
        f"({len(office.walls)} segments), image map {1e3 * best['image']:.3f} ms "
        f"({len(slam.walls)} segments), ratio {best['image'] / best['office']:.2f}"
    )


if __name__ == "__main__":
    main()
