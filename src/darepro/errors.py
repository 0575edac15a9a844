"""One error hierarchy for everything darepro raises on bad input.

Every error names what was wrong (the file and line, or the parameter), the bad value and
what was expected. The CLI turns any :class:`DareproError` into a one-line message and a
non-zero exit status; anything else escaping is a bug.
"""

from __future__ import annotations

import difflib
import errno
import reprlib
from collections.abc import Iterable
from typing import Any

MESSAGE_VALUE_CHARS = 80
"""At most this many characters of a bad value are quoted in an error message."""

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = MESSAGE_VALUE_CHARS
_REPR.maxlevel = 3
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 4


class DareproError(Exception):
    """Base class of all errors caused by bad input to darepro."""

    def lines(self) -> list[str]:
        """Return the message, one line per problem (the CLI prefixes each)."""
        return str(self).splitlines() or [type(self).__name__]


class MapFileError(DareproError):
    """A wall-segment map file could not be read.

    Parameters
    ----------
    path : str
        The file.
    line : int or None
        1-based line number, or None when the problem concerns the whole file.
    message : str
        What was wrong and what was expected.

    """

    def __init__(self, path: str, line: int | None, message: str) -> None:
        self.path = path
        self.line = line
        where = f"{path}:{line}" if line is not None else path
        super().__init__(f"{where}: {message}")


class ConfigError(DareproError):
    """A configuration value or key is invalid."""


class UnknownNameError(ConfigError):
    """A name (planner, environment, ...) is not one of the registered ones."""

    def __init__(self, kind: str, name: str, valid: Iterable[str]) -> None:
        valid = sorted(valid)
        self.name = name
        self.valid = valid
        super().__init__(
            f"unknown {kind} {name!r}{did_you_mean(name, valid)}; "
            f"expected one of: {', '.join(valid)}"
        )


class StartLocationError(DareproError):
    """A start location is not a free interior cell of the map."""


class PlannerError(DareproError):
    """A planner from outside darepro (a plugin) raised, or left the interpreter.

    The plugin's own exception is its ``__cause__``; ``DAREPRO_TRACEBACK=1`` (or
    ``darepro --traceback``) prints its whole traceback.
    """


class OutputError(DareproError):
    """An output cannot be written: a bad path, a live run writing it, a full disk.

    Parameters
    ----------
    problems : list of str
        One line each (``darepro.output_paths.check_outputs`` reports every bad output at once).

    """

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class OutOfMemoryError(DareproError):
    """Memory ran out (usually under an address-space limit); see :func:`memory_failure`."""


EPISODE_ADDRESS_SPACE_MB = 700
"""Address space, MB, that an episode of the paper's maps reaches (``VmPeak``; measured in
the documentation, "The workflow and clusters", "Memory limits")."""

LIBRARY_ADDRESS_SPACE_MB = 400
"""Address space, MB, below which a command does not even start: NumPy, SciPy and numba's
LLVM take about 370 MB of it to load, and under a tighter limit SciPy's OpenBLAS waits
forever for a buffer it cannot allocate instead of failing."""


def memory_limits() -> list[tuple[str, int]]:
    """Return the finite memory limits of this process: ``(description, bytes)`` pairs.

    Address space (``RLIMIT_AS``, ``ulimit -v``) and data segment (``RLIMIT_DATA``,
    ``ulimit -d``), as HPC schedulers set them; an empty list when neither is set.
    """
    try:
        import resource
    except ImportError:  # pragma: no cover - not on POSIX
        return []
    out = []
    for name, flag in (("RLIMIT_AS", "-v"), ("RLIMIT_DATA", "-d")):
        soft, _ = resource.getrlimit(getattr(resource, name))
        if soft != resource.RLIM_INFINITY:
            out.append((f"ulimit {flag} {soft // 1024} ({name}, {soft / 2**20:.0f} MB)", soft))
    return out


def _need() -> str:
    return (
        f"an episode of the paper's maps needs about {EPISODE_ADDRESS_SPACE_MB} MB of address "
        "space (ulimit -v 1000000 is enough; docs/workflow.md, Memory limits)"
    )


def too_little_memory() -> OutOfMemoryError | None:
    """Return an error if a memory limit is below :data:`LIBRARY_ADDRESS_SPACE_MB`, else None."""
    low = [text for text, size in memory_limits() if size < LIBRARY_ADDRESS_SPACE_MB * 2**20]
    if not low:
        return None
    return OutOfMemoryError(
        f"too little memory to start: the limit {' and '.join(low)} is below the "
        f"{LIBRARY_ADDRESS_SPACE_MB} MB that darepro's libraries take to load; {_need()}"
    )


_MEMORY_WORDS = (
    "cannot allocate memory",
    "could not allocate",
    "unable to allocate",
    "failed to map segment",
    "could not find/load shared object",
    "out of memory",
)


def memory_failure(exc: BaseException) -> OutOfMemoryError | None:
    """Return an :class:`OutOfMemoryError` describing ``exc`` if memory ran out, else None.

    A :class:`MemoryError` always counts. Under a memory limit, a shared library that
    cannot be mapped, a thread or array that cannot be allocated, or a C extension failing
    without an exception (numba's cache under pressure) count as well: that is how NumPy,
    SciPy, shapely and llvmlite fail when the limit is reached while they load or work.

    >>> memory_failure(ValueError("x")) is None
    True
    """
    limits = [text for text, _ in memory_limits()]
    text = str(exc).lower()
    is_memory = isinstance(exc, MemoryError) or (
        isinstance(exc, OSError) and exc.errno == errno.ENOMEM
    )
    if not is_memory and limits:
        is_memory = isinstance(exc, SystemError) or (
            isinstance(exc, ImportError | OSError | RuntimeError)
            and any(w in text for w in _MEMORY_WORDS)
        )
    if not is_memory:
        return None
    where = (
        f"under the limit {' and '.join(limits)}"
        if limits
        else "with no ulimit set (the machine's memory ran out)"
    )
    return OutOfMemoryError(
        f"out of memory {where} ({type(exc).__name__}: {clip(str(exc) or 'no message', 100)}); "
        f"{_need()}"
    )


def traceback_wanted() -> bool:
    """Whether the whole traceback of an error's cause (a plugin's exception) is wanted.

    ``DAREPRO_TRACEBACK=1``, which ``darepro --traceback`` sets for its run.
    """
    import os

    return os.environ.get("DAREPRO_TRACEBACK", "").strip().lower() not in ("", "0", "no", "off")


def short_repr(value: Any, limit: int = MESSAGE_VALUE_CHARS) -> str:
    """Return ``repr(value)`` cut to about ``limit`` characters, in bounded time and memory.

    A YAML alias bomb or a line of a million fields must not make the message the problem:
    :mod:`reprlib` never expands more than a few items per level.

    >>> short_repr("x" * 1000)[:12], len(short_repr("x" * 1000)) <= 90
    ("'xxxxxxxxxxx", True)
    >>> short_repr([list(range(10))] * 10)
    '[[0, 1, 2, 3, ...], [0, 1, 2, 3, ...], [0, 1, 2, 3, ...], [0, 1, 2, 3, ...], ...]'
    """
    text = _REPR.repr(value)
    if len(text) > 2 * limit:
        text = text[: 2 * limit] + "..."
    return text


def clip(text: str, limit: int = 2 * MESSAGE_VALUE_CHARS) -> str:
    """Return ``text`` cut to ``limit`` characters (``...`` marks a cut).

    >>> clip("abcdef", 4)
    'abcd...'
    """
    return text if len(text) <= limit else text[:limit] + "..."


def did_you_mean(name: str, valid: Iterable[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest valid name, or ``""``.

    >>> did_you_mean("planer", ["planner", "seed"])
    " (did you mean 'planner'?)"
    """
    close = difflib.get_close_matches(name, list(valid), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""
