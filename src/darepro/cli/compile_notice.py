"""The one line a first episode prints while numba compiles the simulator's kernels.

The kernels are compiled with ``cache=True``: the first episode after an install compiles
them (the progress bar would sit at 0% meanwhile) and stores them beside the sources, and
every later process loads them. :func:`first_compile` tells the two apart by the cache
index of the robot's path search, which every episode uses.
"""

from __future__ import annotations

import sys

NOTICE = (
    "darepro: compiling the simulator's numba kernels (once after an install; later runs "
    "load them from the cache)"
)


def first_compile() -> bool:
    """Whether the kernels have not been compiled and cached yet.

    Asks the path search (:func:`darepro.sim.paths.kernels_cached`), whose kernel every
    episode uses; where that cannot tell, the answer is False, and nothing is printed.
    """
    from darepro.sim.paths import kernels_cached

    return not kernels_cached()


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
