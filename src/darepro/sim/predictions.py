"""The oracle map predictor (paper, Sections V-C and VII-A).

Predictions complete the robot's map inside a square local window centred on the robot
(30 x 30 m by default). Each unknown cell of the window takes its state from a *prediction
environment* (the true environment by default; Table II uses the clean floor plan or an
independently cluttered copy instead), but only if it lies within ``c_p`` cells, in
straight-line distance between cell centres, of known space: ``c_p = 0`` predicts nothing,
``c_p = inf`` the whole window. A predicted cell is occupied where the prediction
environment's cell touches a wall, free elsewhere. Known cells are never overridden.

The window of a robot in cell ``(r, c)`` spans rows ``r - h .. r + h`` and columns
``c - h .. c + h`` (clipped to the grid), ``h = round(window_m / (2 * cell_size))``, so it is
``2h + 1`` cells wide (121 cells, 30.25 m, at the defaults).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from darepro.grid import FREE, OCCUPIED, UNKNOWN


@dataclass(frozen=True)
class Window:
    """Half-open cell bounds ``[r0, r1) x [c0, c1)`` of a local window."""

    r0: int
    r1: int
    c0: int
    c1: int

    @property
    def bounds(self) -> tuple[int, int, int, int]:
        """``(r0, r1, c0, c1)``."""
        return (self.r0, self.r1, self.c0, self.c1)

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the window."""
        return (self.r1 - self.r0, self.c1 - self.c0)

    def slices(self) -> tuple[slice, slice]:
        """Index a full grid with these to get the window."""
        return (slice(self.r0, self.r1), slice(self.c0, self.c1))

    def contains(self, rc: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Return whether cells ``(row, col)`` (shape (K, 2)) lie in the window."""
        rc = np.asarray(rc)
        return (
            (rc[..., 0] >= self.r0)
            & (rc[..., 0] < self.r1)
            & (rc[..., 1] >= self.c0)
            & (rc[..., 1] < self.c1)
        )


def window_half_cells(window_m: float, cell_size: float) -> int:
    """Half-width ``h`` of the local window in cells: ``round(window_m / (2 * cell_size))``."""
    return int(round(window_m / (2.0 * cell_size)))


def local_window(robot: tuple[int, int], shape: tuple[int, int], half: int) -> Window:
    """Return the window of half-width ``half`` cells around ``robot``, clipped to ``shape``.

    >>> local_window((2, 10), (20, 30), 3)
    Window(r0=0, r1=6, c0=7, c1=14)
    """
    r, c = robot
    return Window(
        max(0, r - half), min(shape[0], r + half + 1), max(0, c - half), min(shape[1], c + half + 1)
    )


def predict(
    grid: NDArray[np.uint8],
    prediction_occupied: NDArray[np.bool_],
    window: Window,
    c_p: float,
) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
    """Return the robot's map over ``window`` completed by the oracle predictor.

    Parameters
    ----------
    grid : ndarray of shape (H, W), uint8
        The robot's map (not modified).
    prediction_occupied : ndarray of shape (H, W), bool
        Ground-truth occupancy of the prediction environment.
    window : Window
    c_p : float
        Prediction range, cells (``0``: none; ``inf``: the whole window).

    Returns
    -------
    predicted_grid : ndarray of shape window.shape, uint8
        The window of ``grid`` with predicted cells set to ``FREE`` or ``OCCUPIED``.
    predicted : ndarray of shape window.shape, bool
        True where a cell unknown to the robot was predicted.

    Examples
    --------
    >>> g = np.zeros((1, 6), np.uint8); g[0, 0] = FREE
    >>> occ = np.zeros((1, 6), bool); occ[0, 3] = True
    >>> p, m = predict(g, occ, Window(0, 1, 0, 6), c_p=3)
    >>> p.tolist(), m.astype(int).tolist()
    ([[1, 1, 1, 2, 0, 0]], [[0, 1, 1, 1, 0, 0]])

    """
    shape = (window.r1 - window.r0, window.c1 - window.c0)
    out = np.empty(shape, dtype=np.uint8)
    mask = np.empty(shape, dtype=np.bool_)
    if c_p <= 0.0 or math.isinf(c_p):  # nothing predicted, or every cell in range
        within = np.zeros((0, 0), dtype=np.bool_)
    else:
        within = _within_range_of_known(grid, window, c_p)
    _predict_kernel(grid, prediction_occupied, window.r0, window.c0, c_p > 0.0, within, out, mask)
    return out, mask


@numba.njit(cache=True)
def _predict_kernel(
    grid: NDArray[np.uint8],
    prediction_occupied: NDArray[np.bool_],
    r0: int,
    c0: int,
    on: bool,
    within: NDArray[np.bool_],
    out: NDArray[np.uint8],
    mask: NDArray[np.bool_],
) -> None:  # pragma: no cover - compiled
    """Copy the window of ``grid`` into ``out``, predicting its unknown cells in range.

    ``within`` is the window's in-range mask, or empty when every cell is in range.
    """
    everywhere = within.shape[0] == 0
    for i in range(out.shape[0]):
        g_row = grid[r0 + i, c0 : c0 + out.shape[1]]
        p_row = prediction_occupied[r0 + i, c0 : c0 + out.shape[1]]
        for j in range(out.shape[1]):
            g = g_row[j]
            m = on and g == UNKNOWN and (everywhere or within[i, j])
            mask[i, j] = m
            # branch-free: UNKNOWN is 0, and OCCUPIED - FREE is 1
            out[i, j] = g + np.uint8(m) * (FREE + np.uint8(p_row[j]) * (OCCUPIED - FREE))


def _within_range_of_known(
    grid: NDArray[np.uint8], window: Window, c_p: float
) -> NDArray[np.bool_]:
    """Cells of ``window`` within ``c_p`` cells (centre to centre) of a known cell.

    Known cells outside the window count too, up to ``ceil(c_p)`` cells beyond it. The
    squared distances are exact integers (a compiled two-pass Euclidean distance transform,
    Felzenszwalb and Huttenlocher's lower envelope), and a cell is in range when the square
    root of its squared distance is at most ``c_p``: the test a plain reference makes on
    SciPy's transform, to the bit (``tests/oracles.py``).
    """
    er0, er1, ec0, ec1 = _grown(window, c_p, grid.shape)
    out = np.zeros(window.shape, dtype=np.bool_)
    _in_range_kernel(
        grid[er0:er1, ec0:ec1],
        window.r0 - er0,
        window.r1 - er0,
        window.c0 - ec0,
        window.c1 - ec0,
        _largest_square_within(c_p),
        out,
    )
    return out


def _grown(window: Window, c_p: float, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """``window`` grown by ``ceil(c_p)`` cells each way, clipped to ``shape``: (r0, r1, c0, c1)."""
    m = int(math.ceil(c_p))
    return (
        max(0, window.r0 - m),
        min(shape[0], window.r1 + m),
        max(0, window.c0 - m),
        min(shape[1], window.c1 + m),
    )


def _largest_square_within(c_p: float) -> int:
    """Return the largest integer ``k`` with ``sqrt(k) <= c_p`` in float64 (-1 if none)."""
    k = int(math.floor(c_p * c_p)) + 2
    while k >= 0 and math.sqrt(k) > c_p:
        k -= 1
    return k


@numba.njit(cache=True)
def _in_range_kernel(
    grid: NDArray[np.uint8], i0: int, i1: int, j0: int, j1: int, k_max: int, out: NDArray[np.bool_]
) -> None:  # pragma: no cover - compiled
    """Mark the cells of ``grid`` with a known cell at squared distance at most ``k_max``.

    ``out[i - i0, j - j0]`` for rows ``i0 .. i1 - 1`` and columns ``j0 .. j1 - 1``.
    """
    n, m = grid.shape
    big = n + m + 1  # more than any row distance: no known cell in the column
    g = np.empty((n, m), dtype=np.int64)
    for j in range(m):  # per column: the row distance to the nearest known cell
        d = big
        for i in range(n):
            d = 0 if grid[i, j] != UNKNOWN else min(d + 1, big)
            g[i, j] = d
        d = big
        for i in range(n - 1, -1, -1):
            d = 0 if grid[i, j] != UNKNOWN else min(d + 1, big)
            if d < g[i, j]:
                g[i, j] = d
    v = np.empty(m, dtype=np.int64)  # columns of the parabolas of the lower envelope
    z = np.empty(m + 1, dtype=np.float64)  # where each one starts
    for i in range(i0, i1):
        k = -1
        for q in range(m):
            if g[i, q] >= big:
                continue
            fq = g[i, q] * g[i, q] + q * q
            s = -math.inf
            while k >= 0:
                p = v[k]
                s = (fq - (g[i, p] * g[i, p] + p * p)) / (2.0 * (q - p))
                if s <= z[k]:
                    k -= 1
                    s = -math.inf
                else:
                    break
            k += 1
            v[k] = q
            z[k] = s
        if k < 0:
            continue  # no known cell in reach of this row
        z[k + 1] = math.inf
        e = 0
        for j in range(j0, j1):
            while z[e + 1] < j:
                e += 1
            p = v[e]
            d2 = (j - p) * (j - p) + g[i, p] * g[i, p]
            out[i - i0, j - j0] = d2 <= k_max


def predicted_free_cells(
    grid: NDArray[np.uint8],
    free: NDArray[np.bool_],
    prediction_occupied: NDArray[np.bool_],
    region: Window,
    c_p: float,
) -> NDArray[np.bool_]:
    """Known free cells plus the cells of ``region`` predicted free, over the full grid.

    Parameters
    ----------
    grid : ndarray of shape (H, W), uint8
        The robot's map.
    free : ndarray of shape (H, W), bool
        Its known free cells (``grid == FREE``); copied, not modified.
    prediction_occupied : ndarray of shape (H, W), bool
        Cells the predictor never predicts free (:func:`predict`).
    region : Window
        Cells predicted (the local window, or the whole grid).
    c_p : float
        Prediction range, cells.

    """
    pgrid, _ = predict(grid, prediction_occupied, region, c_p)
    out = free.copy()
    out[region.slices()] |= pgrid == FREE
    return out


@dataclass(frozen=True, eq=False)
class Predictor:
    """The oracle predictor of one episode: the prediction environment, window and range.

    Parameters
    ----------
    occupied : ndarray of shape (H, W), bool
        Cells the predictor never predicts free (the prediction environment's
        :attr:`~darepro.world.truth.World.not_predicted_free`).
    half : int
        Half-width of the local window, cells (:func:`window_half_cells`).
    c_p : float
        Prediction range, cells.

    """

    occupied: NDArray[np.bool_]
    half: int
    c_p: float

    def window(self, robot: tuple[int, int], shape: tuple[int, int], grow: int = 0) -> Window:
        """Return the local window around ``robot`` (grown by ``grow`` cells), clipped."""
        return local_window(robot, shape, self.half + grow)

    def predict(
        self, grid: NDArray[np.uint8], window: Window
    ) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
        """:func:`predict` over ``window`` with this predictor's environment and range."""
        return predict(grid, self.occupied, window, self.c_p)

    def free_cells(
        self, grid: NDArray[np.uint8], free: NDArray[np.bool_], region: Window
    ) -> NDArray[np.bool_]:
        """:func:`predicted_free_cells` over ``region``."""
        return predicted_free_cells(grid, free, self.occupied, region, self.c_p)
