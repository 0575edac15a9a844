"""What darepro does under an address-space limit (``ulimit -v``, ``ulimit -d``).

An HPC scheduler often limits a job's *address space*, which counts every library mapped
in and every store reserved, touched or not. Several libraries reserve far more than they
use, which is harmless without a limit and fatal under one: Rust's allocator in Rerun
aborts the process (``memory allocation failed``, SIGABRT) and numba's LLVM throws
``std::bad_alloc`` when a reservation fails, with no chance for darepro to say anything.
What was measured (a maze NF episode with ``--record``, ``VmPeak``, without a limit):

* **Rerun's allocator** (mimalloc) reserves 1 GiB *arenas*: one when Rerun loads, another
  when the first data is logged (3.6 GB in all; 1.5 GB with ``MIMALLOC_ARENA_RESERVE=0``).
* **glibc's malloc** gives each new thread an arena of its own, reserving 64 MiB each (about
  10 threads here: Rerun's batcher, file writer and Tokio workers, OpenBLAS, pyarrow's
  jemalloc); ``M_ARENA_MAX`` 1 keeps one (0.96 GB).
* **Threads**: Tokio starts one worker per core and OpenBLAS one thread per core, each
  with its stack and (above) its arena: on a 64-core node that alone is gigabytes.

:func:`limit_reservations` turns these off under a limit, before any of the libraries
loads, unless the environment already sets them: ``MIMALLOC_ARENA_RESERVE=0``,
``TOKIO_WORKER_THREADS=1``, ``OPENBLAS_NUM_THREADS=1`` and ``mallopt(M_ARENA_MAX, 1)``.
Then a recorded maze NF episode peaks at about 875 MB (915 MB while numba compiles the
kernels, once after an install). :func:`check_record_room` refuses ``--record`` at start,
in one line saying the address space it needs, where the limit is below that.
"""

from __future__ import annotations

import contextlib
import math
import os

from darepro.errors import OutOfMemoryError, memory_limits

M_ARENA_MAX = -8
"""glibc's ``mallopt`` parameter for the number of malloc arenas (``malloc.h``)."""

ENVIRONMENT = {
    "OPENBLAS_NUM_THREADS": "1",  # OpenBLAS reserves a buffer per thread when NumPy loads
    "MIMALLOC_ARENA_RESERVE": "0",  # Rerun's allocator: no 1 GiB arenas reserved up front
    "TOKIO_WORKER_THREADS": "1",  # Rerun's I/O runtime: one worker, not one per core
}
"""Environment set under an address-space limit (where not set already)."""

RECORD_GROWTH_MB = 70
"""Address space, MB, that a recorded episode adds to the process once its maps are loaded
and Rerun has loaded, besides :data:`RECORD_BYTES_PER_CELL` (Rerun's streams and threads,
the recorder's buffers; measured in the documentation, "The workflow and clusters",
"Memory limits": 54 to 66 MB on a room of 1,280 cells)."""

RECORD_BYTES_PER_CELL = 1536
"""Address space, bytes, that a recorded episode adds per cell of the grid (the robot's
map, the planners' stores, the recorder's grid frames): up to 1.4 KiB on the paper's maps,
for the information-gain planner (its footprint cache)."""

COMPILE_MB = 60
"""Address space, MB, that numba's LLVM takes on top while it compiles the simulator's
kernels, once after an install (measured 41 MB)."""


def limit_reservations() -> bool:
    """Under an address-space limit, turn off the reservations listed in the module docstring.

    Returns whether a limit is set. Called by the command line before anything heavy is
    imported (the environment is read when each library loads).
    """
    if not memory_limits():
        return False
    for key, value in ENVIRONMENT.items():
        os.environ.setdefault(key, value)
    if "MALLOC_ARENA_MAX" not in os.environ:
        import ctypes

        with contextlib.suppress(OSError, AttributeError):  # not glibc: nothing to do
            ctypes.CDLL(None).mallopt(M_ARENA_MAX, 1)
    return True


def address_space_mb() -> float | None:
    """Return this process's address space now (``VmSize``), MB, or None where unknown."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) / 1024
    except (OSError, ValueError):
        return None
    return None


RESERVE_MB = 150
"""Address space, MB, kept free when an input is checked against a limit: for what an
episode still loads and allocates after its map is read (numba's compiled kernels, the
robot's map and its stores)."""


def limit_text() -> str:
    """Return the tightest memory limit, as messages name it (``ulimit -v N (RLIMIT_AS, M MB)``)."""
    limits = memory_limits()
    return min(limits, key=lambda item: item[1])[0] if limits else "none"


def room_left_mb() -> float | None:
    """Return the address space, MB, that the tightest limit leaves for an input, or None.

    The limit less this process's address space now and :data:`RESERVE_MB`; None without
    a limit (or where the address space cannot be read).
    """
    limits = memory_limits()
    now = address_space_mb()
    if not limits or now is None:
        return None
    return min(size for _, size in limits) / 2**20 - now - RESERVE_MB


def check_record_room(cells: int, compiling: bool = False, what: str = "--record") -> None:
    """Refuse a recorded episode whose address space would pass the limit; one line.

    Called once the maps are loaded and Rerun has loaded: the process's address space now,
    plus :data:`RECORD_GROWTH_MB`, :data:`RECORD_BYTES_PER_CELL` per cell of the largest
    grid (``cells``) and, while numba compiles, :data:`COMPILE_MB`, must fit under every
    limit (``ulimit -v``, ``-d``).
    """
    limits = memory_limits()
    now = address_space_mb()
    if not limits or now is None:
        return
    more = RECORD_GROWTH_MB + cells * RECORD_BYTES_PER_CELL / 2**20
    more += COMPILE_MB if compiling else 0
    need = now + more
    text, size = min(limits, key=lambda item: item[1])
    if need * 2**20 > size:
        raise OutOfMemoryError(
            f"{what}: a recorded episode of this map needs about {need:.0f} MB of address "
            f"space ({now:.0f} MB loaded, {more:.0f} MB more for a grid of {cells} cells"
            f"{', numba compiling' if compiling else ''} and Rerun's streams), above the limit "
            f"{text}; raise the limit to ulimit -v {math.ceil(need * 1.05) * 1024} or leave "
            "out --record (docs/workflow.md, Memory limits)"
        )
