"""Output paths, checked before a command starts working: every problem, one line each.

:func:`check_outputs` is called by every command that writes, before any work: each output
path is checked (a directory where a file is wanted or the other way round, a file in the
way of a directory, a directory that cannot be written, a name longer than the file
system allows, two outputs on one path, an output that is one of the inputs) and every
problem is reported, one line each (:class:`~darepro.errors.OutputError`). Writing itself
is :mod:`darepro.outputs`.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from darepro.errors import OutputError, clip

NAME_MAX = 255
"""Longest file name (one path component), bytes, where the file system does not say."""
PATH_MAX = 4096
"""Longest path, bytes, where the file system does not say."""


@dataclass(frozen=True)
class Output:
    """One output of a command: the option that names it, its path and its kind.

    Parameters
    ----------
    flag : str
        The option, for messages (``--out``, ``--record``, ``--out (start locations)``).
    path : Path
    kind : "file" or "dir"

    """

    flag: str
    path: str | Path
    kind: Literal["file", "dir"] = "file"
    holds: tuple[str, ...] = ()
    """Names of the files a folder output will hold (``result.json``): checked too."""


def check_outputs(outputs: Iterable[Output], inputs: Iterable[str | Path] = ()) -> None:
    """Raise :class:`OutputError` listing every output that cannot be written.

    Nothing is created or changed, except a probe file created and removed at once in each
    existing folder that would receive an output (the only portable test of whether a
    file can be created there; ``os.access`` is wrong for root without
    ``CAP_DAC_OVERRIDE`` and on network file systems).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> check_outputs([Output("--out", d / "a.csv")])
    >>> check_outputs([Output("--out", d / "a.rrd", "dir"), Output("--record", d / "a.rrd")])
    Traceback (most recent call last):
    ...
    darepro.errors.OutputError: --out and --record name the same path ...

    """
    given = list(outputs)
    problems: list[str] = []
    for o in given:
        problems += _problems(o)
    # the files a folder will hold take part in the comparisons below
    outs = given + [Output(o.flag, Path(o.path) / n) for o in given for n in o.holds]
    owner = list(range(len(given))) + [i for i, o in enumerate(given) for _ in o.holds]
    real = [_real(Path(o.path)) for o in outs]
    for i, a in enumerate(outs):
        for j in range(i + 1, len(outs)):
            b = outs[j]
            if real[owner[i]] == real[owner[j]] and (owner[i] != i or owner[j] != j):
                continue  # a held file against its own folder's twin: said once already
            if real[i] == real[j]:
                problems.append(
                    f"{a.flag} and {b.flag} name the same path {_q(a.path)}; expected "
                    "different files"
                )
            else:
                for x, y, rx, ry in ((a, b, real[i], real[j]), (b, a, real[j], real[i])):
                    if x.kind == "file" and rx in ry.parents:
                        problems.append(
                            f"{x.flag} {_q(x.path)} is a file, but {y.flag} {_q(y.path)} lies "
                            "inside it; expected different places"
                        )
    for src in inputs:
        rs = _real(Path(src))
        for o, ro in zip(outs, real, strict=True):
            if ro == rs:
                problems.append(
                    f"{o.flag}: {_q(o.path)} is also an input of this command; expected "
                    "another file, so that the input stays as it is"
                )
    if problems:
        raise OutputError(problems)


def _real(p: Path) -> Path:
    try:
        return Path(os.path.realpath(p))
    except (OSError, ValueError):  # a path the OS refuses: reported by _problems
        return Path(os.path.abspath(p))


def _q(p: Path | str) -> str:
    return repr(clip(str(p), 120))


def _problems(o: Output) -> list[str]:
    """Return what is wrong with one output (each a line), or an empty list."""
    text = str(o.path)
    if not text.strip():
        return [f"{o.flag}: empty path; expected a {'directory' if o.kind == 'dir' else 'file'}"]
    if "\0" in text:
        return [f"{o.flag}: {_q(text)} holds a NUL character; expected a file name"]
    p = Path(text)
    anc = _nearest_existing(Path(os.path.abspath(p)).parent)
    name_max, path_max = _limits(anc)
    for part in p.parts:
        if len(os.fsencode(part)) > name_max:
            return [
                f"{o.flag}: the name {_q(part)} is {len(os.fsencode(part))} bytes long; the "
                f"file system allows at most {name_max} (NAME_MAX)"
            ]
    if len(os.fsencode(os.path.abspath(text))) >= path_max:
        return [f"{o.flag}: {_q(text)} is longer than the file system allows ({path_max} bytes)"]
    try:
        exists, is_dir = p.exists(), p.is_dir()
    except OSError as exc:
        return [f"{o.flag}: cannot look at {_q(text)}: {exc.strerror}"]
    if exists and o.kind == "file" and is_dir:
        return [f"{o.flag}: {_q(text)} is a directory; expected a file name"]
    if exists and o.kind == "dir" and not is_dir:
        return [f"{o.flag}: {_q(text)} is a file; expected a directory"]
    for name in o.holds:
        if exists and (p / name).is_dir():
            return [f"{o.flag}: {_q(p / name)} is a directory; expected none, or a file"]
    if not anc.is_dir():
        return [f"{o.flag}: cannot create {_q(text)}: {_q(anc)} is not a directory"]
    target_dir = p if (o.kind == "dir" and exists) else anc
    why = _cannot_create_in(target_dir)
    if why:
        return [f"{o.flag}: cannot create {_q(text)}: {_q(target_dir)} is not writable ({why})"]
    return []


def _nearest_existing(p: Path) -> Path:
    anc = p if p.is_absolute() else Path.cwd() / p
    anc = Path(os.path.normpath(anc))
    while True:
        try:
            if anc.exists() or anc == anc.parent:
                return anc
        except OSError:
            pass
        anc = anc.parent


def _limits(folder: Path) -> tuple[int, int]:
    d = folder if folder.is_dir() else folder.parent
    try:
        return os.pathconf(d, "PC_NAME_MAX"), os.pathconf(d, "PC_PATH_MAX")
    except (OSError, ValueError):
        return NAME_MAX, PATH_MAX


def _cannot_create_in(folder: Path) -> str:
    """Return why no file can be created in ``folder`` (``""`` if one can)."""
    probe = folder / f".darepro-probe-{os.getpid()}-{secrets.token_hex(4)}"
    try:
        fd = os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_CLOEXEC, 0o600)
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    os.close(fd)
    with contextlib.suppress(OSError):
        probe.unlink()
    return ""
