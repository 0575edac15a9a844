"""Input files: read only from a regular file, and never more than a bound.

A map, its start locations, a map_server YAML and a config are small files. A name that
points at a FIFO would block the reader for ever, and one that points at a device
(``/dev/zero``, ``/dev/urandom``) has no size to check beforehand and would be read until
memory runs out. :func:`read_text` refuses both at once and reads at most ``limit`` bytes,
raising :class:`OSError` with a reason the callers print as they print any other read
error (``cannot read map file: ...``).
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

_KINDS = {
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
}


def check_regular(path: str | Path) -> None:
    """Raise :class:`OSError` unless ``path`` is a regular file or a folder.

    A folder is left to the caller's own ``IsADirectoryError``; a missing file to its
    ``FileNotFoundError`` (the ``os.stat`` here raises it).

    >>> check_regular("/dev/null")
    Traceback (most recent call last):
    ...
    OSError: [Errno 22] is a character device, not a regular file: '/dev/null'
    """
    kind = _KINDS.get(stat.S_IFMT(os.stat(path).st_mode))
    if kind is not None:
        raise OSError(errno.EINVAL, f"is {kind}, not a regular file", str(path))


def read_bytes(path: str | Path, limit: int) -> bytes:
    """Return the bytes of a regular file of at most ``limit`` bytes.

    Raises
    ------
    OSError
        For a file that is not regular (:func:`check_regular`), one over ``limit`` bytes
        (``EFBIG``, the reason says the limit), or any error of reading it.

    """
    check_regular(path)
    chunks, n = [], 0
    with open(path, "rb") as f:  # in pieces: read(limit) would allocate the whole bound
        while n <= limit and (chunk := f.read(min(1 << 20, limit + 1 - n))):
            chunks.append(chunk)
            n += len(chunk)
    data = b"".join(chunks)
    if len(data) > limit:
        raise OSError(
            errno.EFBIG, f"larger than {limit} bytes (at most {limit >> 10} KiB)", str(path)
        )
    return data


def read_text(path: str | Path, limit: int) -> str:
    """Return the UTF-8 text of a regular file of at most ``limit`` bytes.

    Raises
    ------
    OSError
        As :func:`read_bytes`.
    UnicodeDecodeError
        For bytes that are not UTF-8.

    """
    return read_bytes(path, limit).decode("utf-8")
