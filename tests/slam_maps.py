"""SLAM-built map_server maps as a lab brings them, drawn procedurally (no file in maps/).

Both are drawn as ``map_saver`` writes a SLAM map (0 occupied, 254 free, 205 unknown) at
0.05 m per pixel, with ragged walls one to three pixels thick and specks of noise
(:mod:`nav2_like`'s helpers):

* :func:`office`: a 32 x 18 m office, as a robot maps it by driving the corridor: a
  corridor 2 m wide, nine rooms north of it and eight south of it, each with a door 0.7 to
  1.2 m wide. The map is cropped at the south façade, which is glass: the south rooms' floor
  runs to the image's bottom edge. Two north rooms were never entered: their door opens
  onto unknown, with a fan of free pixels seen through it. A door 0.9 m wide at the west end
  leads outside, onto a small free fan that reaches the image's left edge.
* :func:`campus`: a 48 x 32 m building in a 66 x 50 m image, with free space all round it
  out to the image's edges (the robot drove round the outside): two entrances 2 and 3 m
  wide, two doors 0.9 m wide to the outside, rooms and a hall inside.

:func:`write` saves an image as a map_server YAML with its PGM and a start-location file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nav2_like import FREE, OCC, UNKNOWN, _fan, _ragged, _rect, _specks

RES = 0.05
"""Metres per pixel of both maps, as a SLAM run at 5 cm writes them."""

NORTH_DOORS_M = (0.7, 0.8, 0.9, 1.0, 1.2, 0.85, 0.95, 0.75, 1.1)
SOUTH_DOORS_M = (0.8, 0.9, 0.7, 0.85, 0.9, 0.75, 0.7, 0.9)
"""Door widths of the office's north and south rooms, west to east, metres."""


def _px(m: float) -> int:
    return int(round(m / RES))


def office(seed: int = 0) -> tuple[np.ndarray, list[tuple[float, float]]]:
    """The SLAM office (module docstring): the image and two start points (metres)."""
    rng = np.random.default_rng(seed)
    t = 2  # wall thickness, pixels
    x0, x1 = _px(1.5), _px(33.5)  # the façades: west and east walls (columns)
    top, bottom = _px(1.0), _px(19.0)  # north façade's row; the image ends at the south
    h, w = bottom, _px(35.0)
    img = np.full((h, w), UNKNOWN, np.uint8)
    c0, c1 = _px(9.0), _px(11.0)  # the corridor's rows (2 m)
    _rect(img, top, c0 + t, x0, x1 + t, OCC)  # the north block, carved below
    _rect(img, c1, h, x0, x1 + t, OCC)  # the south block, carved below
    _rect(img, c0, c1, x0 + t, x1, FREE)  # corridor
    _rect(img, c0, c1, x0, x0 + t, OCC)  # its west end, with the door cut below
    _rect(img, c0, c1, x1, x1 + t, OCC)
    room_w = (x1 - x0 - t) // 9
    for k in range(9):  # north rooms
        a = x0 + t + k * room_w
        _rect(img, top + t, c0, a, a + room_w - t, FREE)
        door = _px(NORTH_DOORS_M[k])
        d0 = a + (room_w - t - door) // 2
        _rect(img, c0, c0 + t, d0, d0 + door, FREE)
        if k in (3, 7):  # never entered: unknown behind the door, a fan seen through it
            _rect(img, top + t, c0, a, a + room_w - t, UNKNOWN)
            _fan(img, c0 - 1, d0 + door // 2, -np.pi / 2, 0.35, _px(2.5))
    room_w_s = (x1 - x0 - t) // 8
    for k in range(8):  # south rooms: glass façade, the floor runs to the image's edge
        a = x0 + t + k * room_w_s
        _rect(img, c1 + t, h, a, a + room_w_s - t, FREE)
        door = _px(SOUTH_DOORS_M[k])
        d0 = a + (room_w_s - t - door) // 2
        _rect(img, c1, c1 + t, d0, d0 + door, FREE)
    # the west door, 0.9 m, and the wedge of street the lidar saw through it
    mid = (c0 + c1) // 2
    _rect(img, mid - _px(0.45), mid + _px(0.45), x0, x0 + t, FREE)
    _wedge(img, mid, x0 + _px(1.5), np.pi, 0.45)  # from a robot 1.5 m inside
    _ragged(img, rng, p=0.2)
    _specks(img, rng, 80)
    starts = [(x0 * RES + 3.0, (h - mid) * RES), (x1 * RES - 3.0, (h - mid) * RES)]
    return img, starts


def _wedge(img: np.ndarray, r: int, c: int, angle: float, spread: float) -> None:
    """Free pixels within ``spread`` of ``angle`` seen from ``(r, c)`` out to the image's
    edge, up to the first wall on each ray (a lidar's view through a door, filled)."""
    for a in np.linspace(angle - spread, angle + spread, 400):
        for k in range(max(img.shape)):
            rr, cc = int(round(r + k * np.sin(a))), int(round(c + k * np.cos(a)))
            if not (0 <= rr < img.shape[0] and 0 <= cc < img.shape[1]) or img[rr, cc] == OCC:
                break
            img[rr, cc] = FREE


def campus(seed: int = 0) -> tuple[np.ndarray, list[tuple[float, float]]]:
    """The building with free space round it (module docstring): image and start points."""
    rng = np.random.default_rng(seed)
    t = 3
    h, w = _px(50.0), _px(66.0)
    img = np.full((h, w), FREE, np.uint8)  # outside: seen free out to the edges
    r0, r1, b0, b1 = _px(9.0), _px(41.0), _px(9.0), _px(57.0)  # the building's outline
    _rect(img, r0, r1, b0, b1, OCC)
    _rect(img, r0 + t, r1 - t, b0 + t, b1 - t, FREE)
    # inside: a hall in the west half, two rows of rooms off a corridor in the east half
    cx = _px(33.0)
    _rect(img, r0, r1, cx, cx + t, OCC)
    _rect(img, _px(24.0), _px(26.5), cx, cx + t, FREE)  # hall to corridor, 2.5 m
    mid0, mid1 = _px(23.5), _px(26.5)  # corridor rows (3 m)
    _rect(img, mid0 - t, mid0, cx, b1, OCC)
    _rect(img, mid1, mid1 + t, cx, b1, OCC)
    for k, a in enumerate(range(cx + t, b1 - t, _px(6.0))):
        _rect(img, r0, mid0, a, a + t, OCC)  # north rooms' side walls
        _rect(img, mid1, r1, a, a + t, OCC)
        door = _px(0.8 + 0.1 * (k % 4))
        _rect(img, mid0 - t, mid0, a + _px(2.0), a + _px(2.0) + door, FREE)
        _rect(img, mid1, mid1 + t, a + _px(2.5), a + _px(2.5) + door, FREE)
    # pillars of the hall, seen from all round
    for pr in range(_px(14.0), _px(38.0), _px(6.0)):
        for pc in range(_px(14.0), _px(30.0), _px(6.0)):
            _rect(img, pr, pr + _px(0.4), pc, pc + _px(0.4), OCC)
    # entrances: 3 m south into the hall, 2 m west into the hall; 0.9 m doors north and east
    _rect(img, r1 - t, r1, _px(18.0), _px(21.0), FREE)
    _rect(img, _px(20.0), _px(22.0), b0, b0 + t, FREE)
    _rect(img, r0, r0 + t, _px(26.0), _px(26.9), FREE)
    _rect(img, _px(24.6), _px(25.5), b1 - t, b1, FREE)
    # outside: parked cars and a hedge (seen from all round) and unseen patches
    for k in range(6):
        c = _px(12.0 + 7.0 * k)
        _rect(img, _px(3.0), _px(5.0), c, c + _px(4.2), OCC)
    _rect(img, _px(44.0), _px(44.6), _px(5.0), _px(40.0), OCC)
    _rect(img, _px(45.5), _px(50.0), _px(45.0), _px(60.0), UNKNOWN)
    _ragged(img, rng, p=0.2)
    _specks(img, rng, 200)
    starts = [(20.0, 28.0), (50.0, 30.0)]
    return img, starts


def write(folder: Path, name: str, img: np.ndarray, starts: list[tuple[float, float]]) -> Path:
    """Write ``NAME.yaml`` (map_saver's keys), ``NAME.pgm`` and ``NAME.starts.csv``."""
    from darepro.world.raster import write_map_server

    folder.mkdir(parents=True, exist_ok=True)
    path = write_map_server(folder / f"{name}.yaml", img, RES)
    lines = ["x_m,y_m", *(f"{x:.3f},{y:.3f}" for x, y in starts)]
    (folder / f"{name}.starts.csv").write_text("\n".join(lines) + "\n")
    return path
