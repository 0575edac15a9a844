"""The cave environment (paper, Fig. 3b): organic, non-rectilinear rock walls.

The paper's cave has 3651 m2 of interior in an 80 x 80 m bounding box, "many small
pockets" and "high global connectivity, but low local connectivity". darepro grows one with
a cellular automaton and traces it into polygons:

1. *Automaton*: a coarse grid of ``automaton_cell_m`` cells is filled with rock with
   probability ``rock_probability`` (the border always rock), then ``iterations`` times each
   cell becomes rock when at least 5 of the 9 cells of its 3 x 3 neighbourhood are rock.
   This gives caverns joined by winding passages, with pillars and side pockets.
2. *Smoothing*: the grid is refined to ``raster_m`` cells and blurred with a Gaussian of
   ``smooth_m``; free space is where the blurred field is above the level that leaves the
   fraction ``free_fraction`` of the box free (a quantile, so the area hardly depends on the
   seed).
3. *Passable*: the free space is opened with a disc of diameter ``min_width_m`` (every
   passage narrower than that closes), then only its largest 4-connected component is
   kept and rock islands smaller than ``min_pillar_m2`` are removed.
4. *Tracing*: the outline is traced with ``skimage.measure.find_contours`` on the lightly
   blurred mask, simplified with shapely (``simplify_m``), and scaled to the exact bounding
   box ``size_m x size_m``. The rock is written as outline plus hatching
   (:mod:`darepro.world.generators.geometry`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy import ndimage
from shapely.affinity import affine_transform
from shapely.geometry import LinearRing, Polygon
from skimage.measure import find_contours, label
from skimage.morphology import remove_small_holes

from darepro.config import spec
from darepro.world.generators.geometry import check_seed, free_space_walls
from darepro.world.mapfile import WallMap

_STREAM = 0xCA7E
"""Seed-sequence key of the cave generator's random stream."""


@dataclass(frozen=True)
class CaveConfig:
    """Shape of the generated cave."""

    size_m: float = field(
        default=80.0, metadata=spec("side of the square bounding box", unit="m", gt=10.0)
    )
    automaton_cell_m: float = field(
        default=0.5, metadata=spec("cell of the cellular automaton", unit="m", gt=0.25)
    )
    rock_probability: float = field(
        default=0.45, metadata=spec("initial rock fill of the automaton", gt=0.0, lt=1.0)
    )
    iterations: int = field(default=5, metadata=spec("automaton steps", ge=0, le=50))
    raster_m: float = field(
        default=0.25, metadata=spec("cell of the refined raster that is traced", unit="m", gt=0.0)
    )
    smooth_m: float = field(
        default=0.5, metadata=spec("Gaussian blur of the refined automaton", unit="m", ge=0.0)
    )
    free_fraction: float = field(
        default=0.6, metadata=spec("share of the box left free by the level", gt=0.0, lt=1.0)
    )
    min_width_m: float = field(
        default=1.2, metadata=spec("narrowest passage kept", unit="m", ge=0.5)
    )
    min_pillar_m2: float = field(
        default=2.0, metadata=spec("smaller rock islands are removed", unit="m2", ge=0.0)
    )
    simplify_m: float = field(
        default=0.08, metadata=spec("tolerance of the outline simplification", unit="m", ge=0.0)
    )


def generate(seed: int, config: CaveConfig | None = None) -> WallMap:
    """Generate the cave for ``seed`` (see the module docstring).

    Parameters
    ----------
    seed : int
        Seed, ``0 <= seed < 2**63``.
    config : CaveConfig, optional

    Returns
    -------
    WallMap
        Quantized walls; bounding box ``[0, size_m]^2``.

    """
    cfg = config if config is not None else CaveConfig()
    rng = np.random.default_rng(np.random.SeedSequence([check_seed(seed), _STREAM]))
    free = free_mask(cfg, rng)
    poly = _trace(free, cfg.raster_m, cfg.simplify_m)
    xmin, ymin, xmax, ymax = poly.bounds
    sx, sy = cfg.size_m / (xmax - xmin), cfg.size_m / (ymax - ymin)
    poly = affine_transform(poly, [sx, 0.0, 0.0, sy, -xmin * sx, -ymin * sy])
    return free_space_walls(shapely.make_valid(poly), name=f"cave(seed={seed})")


def free_mask(cfg: CaveConfig, rng: np.random.Generator) -> NDArray[np.bool_]:
    """Return the cave's free space on the refined raster (steps 1-3 of the module docstring).

    Returns
    -------
    ndarray of shape (N, N), bool
        ``N = size_m / raster_m`` rounded; row 0 at the bottom.

    """
    n = max(3, round(cfg.size_m / cfg.automaton_cell_m))
    rock = rng.random((n, n)) < cfg.rock_probability
    for _ in range(cfg.iterations):
        rock[[0, -1], :] = True
        rock[:, [0, -1]] = True
        count = ndimage.uniform_filter(rock.astype(np.float64), size=3, mode="constant", cval=1.0)
        rock = count * 9.0 >= 4.5
    rock[[0, -1], :] = True
    rock[:, [0, -1]] = True
    fine_n = round(cfg.size_m / cfg.raster_m)
    idx = np.minimum((np.arange(fine_n) + 0.5) * cfg.raster_m / cfg.automaton_cell_m, n - 1)
    fine = (~rock)[np.ix_(idx.astype(np.int64), idx.astype(np.int64))].astype(np.float64)
    field_ = ndimage.gaussian_filter(fine, sigma=cfg.smooth_m / cfg.raster_m, mode="constant")
    level = float(np.quantile(field_, 1.0 - cfg.free_fraction))
    free = field_ > level
    free = _open(free, cfg.min_width_m / 2 / cfg.raster_m)
    lab = label(free, connectivity=1)
    if lab.max() == 0:
        return free
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    free = lab == int(np.argmax(sizes))
    min_px = cfg.min_pillar_m2 / cfg.raster_m**2
    return np.asarray(remove_small_holes(free, max_size=int(min_px)), dtype=bool)


def _open(mask: NDArray[np.bool_], radius_px: float) -> NDArray[np.bool_]:
    """Morphological opening with a disc of ``radius_px`` (Euclidean distance transform)."""
    core = ndimage.distance_transform_edt(mask) > radius_px
    return np.asarray(ndimage.distance_transform_edt(~core) <= radius_px, dtype=bool)


def _trace(free: NDArray[np.bool_], cell_m: float, tolerance: float) -> Polygon:
    """Trace a one-component mask into a polygon with holes, metres, simplified."""
    soft = ndimage.gaussian_filter(np.pad(free, 2).astype(np.float64), sigma=0.7)
    rings = []
    for c in find_contours(soft, 0.5):
        xy = (c[:, ::-1] - 2.0 + 0.5) * cell_m  # (row, col) -> (x, y) of pixel centres
        if len(xy) >= 4:
            rings.append(LinearRing(xy))
    polys = sorted((Polygon(r) for r in rings), key=lambda p: -p.area)
    outer = polys[0]
    holes = [p.exterior for p in polys[1:] if outer.contains(p) and not _nested(p, polys[1:])]
    poly = Polygon(outer.exterior, holes).simplify(tolerance, preserve_topology=True)
    poly = shapely.make_valid(poly)
    if poly.geom_type != "Polygon":
        poly = max(shapely.get_parts(poly), key=lambda p: p.area)
    return shapely.normalize(poly)


def _nested(p: Polygon, others: list[Polygon]) -> bool:
    """Return whether ``p`` lies inside a larger ring of ``others`` (a free island in rock)."""
    return any(q is not p and q.area > p.area and q.contains(p) for q in others)
