"""Information gain along paths: what following a path would reveal (paper, eq. 4).

The gain ``G(s, t)`` of frontier ``t`` is the number of cells, unknown to the robot now,
that the scans taken along the shortest path from ``s`` to ``t`` would make known: the
*union* of the scans' footprints, counted once, not only the scan at ``t``. Two estimators
of a scan's footprint:

* **true** (:func:`~darepro.sim.gain.footprints.true_footprint`): the real would-be scan
  against the true environment, through the same lidar and conservative mapping as the
  episode, so the footprint is exactly what the robot would map from there. It depends
  only on the viewpoint, so each is computed once per episode and cached.
* **naive** (:func:`~darepro.sim.gain.ray_table.naive_footprint`): rays cast on the robot's
  map with predictions applied, unknown cells treated as empty (they do not occlude); every
  cell a ray crosses, up to and including the first occupied one within range, counts.
  Cached per viewpoint and recomputed when an occluder within range changes.

Footprints are bit masks, one 64-bit word per row of the ``(2P+1) x (2P+1)`` patch around
the viewpoint (``P`` = sensor range in cells, plus one). :func:`~darepro.sim.gain.tree.tree_gains`
walks the shortest-path tree of all candidate paths depth first, OR-ing footprints into a
union and undoing them on the way back, so every candidate's gain costs only the nodes of
its own branch. Gain is evaluated at every ``stride``-th cell of a path (counted from the
robot, which has just scanned) and at its goal; ``stride = 1`` is exact.

The package, by seam:

* :mod:`~darepro.sim.gain.bits`: patch row words and row-packed grids;
* :mod:`~darepro.sim.gain.ray_table`: the naive estimator's rays, the same from every cell
  centre, and their casting;
* :mod:`~darepro.sim.gain.footprints`: true and naive footprints and their per-episode
  cache;
* :mod:`~darepro.sim.gain.tree`: the tree of paths, its region, and the union along it.
"""

from darepro.sim.gain.bits import bits_of_patch, occluders_of, pack_rows
from darepro.sim.gain.footprints import DEFAULT_CAPACITY, FootprintCache, true_footprint
from darepro.sim.gain.ray_table import RayTable, Trie, naive_footprint, ray_table
from darepro.sim.gain.tree import (
    TreeInRegion,
    region_layers,
    tree_gains,
    tree_in_region,
    tree_of_paths,
    tree_region,
)

__all__ = [
    "DEFAULT_CAPACITY",
    "FootprintCache",
    "RayTable",
    "TreeInRegion",
    "Trie",
    "bits_of_patch",
    "naive_footprint",
    "occluders_of",
    "pack_rows",
    "ray_table",
    "region_layers",
    "tree_gains",
    "tree_in_region",
    "tree_of_paths",
    "tree_region",
    "true_footprint",
]
