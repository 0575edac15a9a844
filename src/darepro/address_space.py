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
and Rerun has loaded, besides its grid (:data:`RECORD_BYTES_PER_CELL`,
:data:`RECORD_BYTES_PER_INTERIOR_CELL`): Rerun's streams and threads and the recorder's
buffers, 54 to 66 MB on a room of 1,280 cells (measured in the documentation, "The
workflow and clusters", "Memory limits")."""

RECORD_BYTES_PER_CELL = 1024
"""Address space, bytes, that a recorded episode adds per cell of its grid (the robot's
map and the searches' stores, the recorder's grid frames)."""

RECORD_BYTES_PER_INTERIOR_CELL = 768
"""Address space, bytes, that a recorded episode adds per interior cell (the
information-gain planner's footprint cache). With :data:`RECORD_GROWTH_MB` and
:data:`RECORD_BYTES_PER_CELL`: 126, 223 and 217 MB for the maze, the office and the cave,
where the most any planner's recorded episode took was 115, 201 and 179 MB."""

RECORD_PER_EPISODE_MB = 20
"""Address space, MB, that each further recorded episode of one command adds (several
``--start`` values, as the workflow's jobs run five): measured 16."""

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


RESERVE_MB = 32
"""Address space, MB, kept free when an input is checked against a limit (the work right
after it; what an episode needs besides is checked with ``--record``, see
:func:`check_record_room`, and otherwise fails as one ``out of memory`` line)."""

RECORD_START_MB = 820
"""Address space, MB, below which ``--record`` is refused before Rerun loads: darepro's
libraries with Rerun's and pyarrow's take about 750 MB, and the smallest recorded episode
70 MB more. (Under too tight a limit Rerun's allocator would abort the process.)"""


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


def check_record_start(what: str = "--record") -> None:
    """Refuse ``--record`` at once under a limit below :data:`RECORD_START_MB`; one line."""
    limits = memory_limits()
    if not limits:
        return
    text, size = min(limits, key=lambda item: item[1])
    if size < RECORD_START_MB * 2**20:
        raise OutOfMemoryError(
            f"{what}: a recorded episode needs at least about {RECORD_START_MB} MB of address "
            f"space (darepro's libraries with Rerun's about 750 MB, the episode the rest), "
            f"above the limit {text}; raise the limit (ulimit -v {RECORD_START_MB * 1024} for "
            "a small map) or leave out --record (docs/workflow.md, Memory limits)"
        )


def check_record_room(
    cells: int, interior: int, episodes: int = 1, compiling: bool = False, what: str = "--record"
) -> None:
    """Refuse a recorded episode whose address space would pass the limit; one line.

    Called once the maps are loaded and Rerun has loaded: the process's address space now,
    plus :data:`RECORD_GROWTH_MB`, :data:`RECORD_BYTES_PER_CELL` per cell of the grid and
    :data:`RECORD_BYTES_PER_INTERIOR_CELL` per interior cell (of the largest map),
    :data:`RECORD_PER_EPISODE_MB` for each of ``episodes`` after the first and, while
    numba compiles, :data:`COMPILE_MB`, must fit under every limit (``ulimit -v``, ``-d``).
    """
    limits = memory_limits()
    now = address_space_mb()
    if not limits or now is None:
        return
    more = RECORD_GROWTH_MB + cells * RECORD_BYTES_PER_CELL / 2**20
    more += interior * RECORD_BYTES_PER_INTERIOR_CELL / 2**20
    more += RECORD_PER_EPISODE_MB * (episodes - 1)
    more += COMPILE_MB if compiling else 0
    need = now + more
    text, size = min(limits, key=lambda item: item[1])
    if need * 2**20 > size:
        raise OutOfMemoryError(
            f"{what}: a recorded episode of this map needs about {need:.0f} MB of address "
            f"space ({now:.0f} MB loaded, {more:.0f} MB more for a grid of {cells} cells"
            f"{f', {episodes} episodes' if episodes > 1 else ''}"
            f"{', numba compiling' if compiling else ''} and Rerun's streams), above the limit "
            f"{text}; raise the limit to ulimit -v {math.ceil(need * 1.05) * 1024} or leave "
            "out --record (docs/workflow.md, Memory limits)"
        )
