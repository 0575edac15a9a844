"""Numba kernels of the world module: here, so that importing the rest imports no numba.

:func:`traverse_cells` is called by :func:`darepro.world.truth.rasterize_segments_as_lines`
(the public-code protocol's walls) and, compiled into its kernels, by
:mod:`darepro.sim.mapping`.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray


@numba.njit(cache=True)
def traverse_cells(
    u0: float, v0: float, u1: float, v1: float, out: NDArray[np.bool_]
) -> None:  # pragma: no cover - compiled
    """Set in ``out`` the cells a segment passes through (cell units, column u, row v).

    Grid traversal (Amanatides and Woo): start in the cell containing ``(u0, v0)``; step
    into the next cell across whichever grid line the segment meets first (the vertical one
    on a tie), up to the cell containing ``(u1, v1)``. Cells outside ``out`` are skipped.
    """
    rows, cols = out.shape
    c = int(math.floor(u0))
    r = int(math.floor(v0))
    c_end = int(math.floor(u1))
    r_end = int(math.floor(v1))
    du = u1 - u0
    dv = v1 - v0
    step_c = 1 if du > 0 else -1
    step_r = 1 if dv > 0 else -1
    if du != 0.0:
        nxt_u = c + 1.0 if du > 0 else float(c)
        t_u = (nxt_u - u0) / du
        dt_u = abs(1.0 / du)
    else:
        t_u = math.inf
        dt_u = math.inf
    if dv != 0.0:
        nxt_v = r + 1.0 if dv > 0 else float(r)
        t_v = (nxt_v - v0) / dv
        dt_v = abs(1.0 / dv)
    else:
        t_v = math.inf
        dt_v = math.inf
    n_max = abs(c_end - c) + abs(r_end - r) + 1
    for _ in range(n_max):
        if 0 <= r < rows and 0 <= c < cols:
            out[r, c] = True
        if r == r_end and c == c_end:
            break
        if t_u <= t_v:
            if t_u > 1.0:
                break
            c += step_c
            t_u += dt_u
        else:
            if t_v > 1.0:
                break
            r += step_r
            t_v += dt_v
