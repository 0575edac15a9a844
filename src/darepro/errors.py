"""One error hierarchy for everything darepro raises on bad input.

Every error names what was wrong (the file and line, or the parameter), the bad value and
what was expected. The CLI turns any :class:`DareproError` into a one-line message and a
non-zero exit status; anything else escaping is a bug.
"""

from __future__ import annotations

import difflib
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


class EpisodeError(DareproError):
    """An episode cannot run (for example, nothing to explore)."""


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
