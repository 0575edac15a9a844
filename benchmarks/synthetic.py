"""A synthetic office-scale map for benchmarks: a grid of rooms with doors off corridors."""

from __future__ import annotations

import numpy as np

from darepro.world.mapfile import WallMap


def room_grid(
    width_m: float = 156.0,
    height_m: float = 64.0,
    room_m: float = 6.0,
    corridor_m: float = 2.5,
    door_m: float = 1.0,
    seed: int = 0,
) -> WallMap:
    """Rows of rooms along horizontal corridors, each room with one door to a corridor.

    Rooms next to each other also share a door with probability 1/3, which makes loops.
    """
    rng = np.random.default_rng(seed)
    segs: list[tuple[float, float, float, float]] = []
    # outer walls
    segs += [
        (0, 0, width_m, 0),
        (width_m, 0, width_m, height_m),
        (width_m, height_m, 0, height_m),
        (0, height_m, 0, 0),
    ]
    band = 2 * room_m + corridor_m  # room row, corridor, room row
    y = 0.0
    while y + band <= height_m + 1e-9:
        y_lo_top = y + room_m  # top of the lower room row
        y_hi_bot = y + room_m + corridor_m  # bottom of the upper room row
        for yy in (y_lo_top, y_hi_bot):
            x = 0.0
            while x + room_m <= width_m + 1e-9:
                d0 = x + rng.uniform(0.5, room_m - door_m - 0.5)
                segs += [(x, yy, d0, yy), (d0 + door_m, yy, x + room_m, yy)]
                x += room_m
        # partitions between rooms in both rows
        for y0, y1 in ((y, y_lo_top), (y_hi_bot, y + band)):
            x = room_m
            while x < width_m - 1e-9:
                if rng.random() < 1 / 3:
                    d0 = y0 + rng.uniform(0.5, room_m - door_m - 0.5)
                    segs += [(x, y0, x, d0), (x, d0 + door_m, x, y1)]
                else:
                    segs.append((x, y0, x, y1))
                x += room_m
        y += band
        if y + band <= height_m + 1e-9:
            # wall between bands with two openings
            x_open = rng.uniform(10, width_m - 10, size=2)
            xs = sorted(x_open)
            segs += [(0, y, xs[0], y), (xs[0] + 2.0, y, xs[1], y), (xs[1] + 2.0, y, width_m, y)]
    return WallMap(np.array(segs, dtype=np.float64), name=f"room_grid(seed={seed})")
