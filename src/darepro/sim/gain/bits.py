"""Bit masks of the gain estimators: patch row words and row-packed grids.

A footprint is a ``(2P+1) x (2P+1)`` patch around a viewpoint, one 64-bit word per row,
bit ``j`` for column ``j`` (:func:`bits_of_patch`); a region of the map is packed by row,
64 columns a word (:func:`pack_rows`), and :func:`patch_bits` cuts a patch out of it.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.grid import OCCUPIED


def bits_of_patch(mask: NDArray[np.bool_]) -> NDArray[np.uint64]:
    """Pack a ``(n, n)`` boolean patch (``n <= 64``) into ``n`` row words, bit ``j`` = column ``j``.

    >>> bits_of_patch(np.array([[1, 0, 1], [0, 1, 0]], bool)).tolist()
    [5, 2]
    """
    n = mask.shape[1]
    weights = np.left_shift(np.uint64(1), np.arange(n, dtype=np.uint64))
    return (mask.astype(np.uint64) * weights).sum(axis=1, dtype=np.uint64)


def pack_rows(mask: NDArray[np.bool_]) -> NDArray[np.uint64]:
    """Bit-pack each row of ``mask`` into 64-column words (bit j of word k = column 64k + j).

    >>> pack_rows(np.array([[1, 0, 1]], bool)).tolist()
    [[5]]
    """
    rows, cols = mask.shape
    out = np.empty((rows, (cols + 63) // 64), dtype=np.uint64)
    _pack_rows_kernel(np.ascontiguousarray(mask, dtype=np.bool_), out)
    return out


@numba.njit(cache=True)
def _pack_rows_kernel(mask: NDArray[np.bool_], out: NDArray[np.uint64]) -> None:  # pragma: no cover
    rows, cols = mask.shape
    one = np.uint64(1)
    for i in range(rows):
        for k in range(out.shape[1]):
            word = np.uint64(0)
            for j in range(64 * k, min(64 * k + 64, cols)):
                if mask[i, j]:
                    word |= one << np.uint64(j - 64 * k)
            out[i, k] = word


def occluders_of(
    grid: NDArray[np.uint8],
    predicted: NDArray[np.uint8] | None,
    window: tuple[int, int, int, int] | None,
    box: tuple[int, int, int, int] | None = None,
) -> NDArray[np.bool_]:
    """Occupied cells of the robot's map, with predicted occupied cells of the window added.

    Over the whole grid, or over ``box = (r0, r1, c0, c1)`` only (half-open bounds).
    """
    b0, b1, d0, d1 = box if box is not None else (0, grid.shape[0], 0, grid.shape[1])
    occ = grid[b0:b1, d0:d1] == OCCUPIED
    if predicted is not None and window is not None:
        r0, r1, c0, c1 = window
        i0, i1, j0, j1 = max(r0, b0), min(r1, b1), max(c0, d0), min(c1, d1)
        if i0 < i1 and j0 < j1:
            occ[i0 - b0 : i1 - b0, j0 - d0 : j1 - d0] |= (
                predicted[i0 - r0 : i1 - r0, j0 - c0 : j1 - c0] == OCCUPIED
            )
    return occ


@numba.njit(cache=True)
def patch_bits(
    bits: NDArray[np.uint64], r: int, c: int, p: int, out: NDArray[np.uint64]
) -> None:  # pragma: no cover
    """Row words of the (2p+1)^2 patch centred on (r, c) of a row-packed mask; outside is 0."""
    h, n_words = bits.shape
    size = 2 * p + 1
    keep = (np.uint64(1) << np.uint64(size)) - np.uint64(1)
    zero = np.uint64(0)
    c0 = c - p
    for i in range(size):
        rr = r - p + i
        if rr < 0 or rr >= h:
            out[i] = zero
            continue
        if c0 >= 0:
            w0 = c0 // 64
            sh = c0 - 64 * w0
            val = (bits[rr, w0] >> np.uint64(sh)) if w0 < n_words else zero
            if sh > 0 and w0 + 1 < n_words:
                val |= bits[rr, w0 + 1] << np.uint64(64 - sh)
        else:
            val = bits[rr, 0] << np.uint64(-c0)
        out[i] = val & keep
