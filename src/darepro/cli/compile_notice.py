"""The one line a first episode prints while numba compiles the simulator's kernels.

The kernels are compiled with ``cache=True``: the first episode after an install compiles
them (the progress bar would sit at 0% meanwhile) and stores them beside the sources, and
every later process loads them. :func:`first_compile` tells the two apart by the cache
index of the robot's path search, which every episode uses.
"""

from __future__ import annotations

import os
import sys
from typing import Any

NOTICE = (
    "darepro: compiling the simulator's numba kernels (once after an install; later runs "
    "load them from the cache)"
)


def first_compile() -> bool:
    """Whether the kernels have not been compiled and cached yet.

    Reads numba's cache index path of the path-search kernel, which is not public API: with
    a numba that lays its cache out otherwise the answer is False, and nothing is printed.
    """
    try:
        from darepro.sim import paths

        kernel: Any = paths._dijkstra_kernel
        index = kernel._cache._cache_file._index_path
    except (ImportError, AttributeError):
        return False
    return not os.path.exists(index)


def say_if_compiling() -> bool:
    """Print :data:`NOTICE` to standard error when :func:`first_compile` holds; return it.

    The kernels compile during the first step of the first episode: the episode's progress
    bar starts after that step when this returns True, so that its time and rate leave the
    compilation out (:class:`darepro.cli.episode.Progress`).
    """
    compiling = first_compile()
    if compiling:
        print(NOTICE, file=sys.stderr, flush=True)
    return compiling
