"""Output files: written beside their target under an owner and a lock, renamed into place.

Every file darepro writes goes through this module, so that a reader never sees half a
file, a failed write leaves the old file as it was, and two runs never destroy each
other's work.

* Every command checks its output paths first (:func:`darepro.output_paths.check_outputs`).
* A :class:`Staged` file is a hidden temporary file beside its target,
  ``.NAME.OWNER.RANDOM.tmp`` (``.part`` for a recording), where ``OWNER`` is
  ``HOST-PID-START``: the writing process's host, process id and start time (clock ticks
  since boot, from ``/proc``). Its owner holds an exclusive ``flock`` on it for as long as
  it exists. :meth:`Staged.commit` renames it over the target; on any failure it is
  removed and the target is left as it was.
* :func:`write_files` writes several files together (a map and its start locations):
  all are staged first, then renamed; if one fails, none changes.
* :func:`claim` stages a long run's output when the run starts (an episode's
  ``result.json`` and its recording). A temporary file of the same target whose owner is
  alive (its lock is held, or its process is running) belongs to another run: the second
  run is refused with one line naming it, never left to overwrite the first. One whose
  owner is dead (its lock is free and its process gone) was left by a killed run: it is
  removed, and :func:`claim` says so.

A write that fails for lack of room (``ulimit -f``, a full disk, a quota) ends in an
:class:`~darepro.errors.OutputError` naming the file and the limit.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import io
import os
import re
import secrets
import socket
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from darepro.errors import OutputError

_TEMP_NAME_CHARS = 120
"""A target name longer than this is shortened (and a hash added) in its temporary files'
names, which must still fit in :data:`NAME_MAX`."""

TEMP_SUFFIXES = (".tmp", ".part")


# ---------------------------------------------------------------------- owners


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9]", "", socket.gethostname())[:16] or "host"


def process_start(pid: int) -> int | None:
    """Return the start time of process ``pid`` (clock ticks since boot), or None if none.

    Read from ``/proc/PID/stat``; a process id reused by another process has another start
    time, so ``(pid, start)`` names one process.
    """
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
    except OSError:
        return None
    try:
        return int(stat[stat.rindex(b")") + 2 :].split()[19])
    except (ValueError, IndexError):  # pragma: no cover - a /proc of another layout
        return None


def owner_tag() -> str:
    """Return this process's owner tag, ``HOST-PID-START`` (see the module docstring)."""
    pid = os.getpid()
    return f"{_host()}-{pid}-{process_start(pid) or 0}"


_TAG = re.compile(r"\.(?P<host>[A-Za-z0-9]*)-(?P<pid>\d+)-(?P<start>\d+)\.[0-9a-f]+\.(tmp|part)$")


def _owner_alive(name: str) -> bool | None:
    """Whether the process named in a temporary file's name runs; None if it cannot be told."""
    m = _TAG.search(name)
    if m is None or m.group("host") != _host():
        return None
    start = process_start(int(m.group("pid")))
    return start is not None and str(start) == m.group("start")


def temp_prefix(target: Path) -> str:
    """Return the start of the names of ``target``'s temporary files (``.NAME.``)."""
    name = target.name
    if len(os.fsencode(name)) > _TEMP_NAME_CHARS:
        import hashlib

        digest = hashlib.sha256(os.fsencode(name)).hexdigest()[:10]
        name = os.fsdecode(os.fsencode(name)[:_TEMP_NAME_CHARS]).rstrip("\ufffd") + "~" + digest
    return f".{name}."


def _temp_files(target: Path) -> list[Path]:
    prefix = temp_prefix(target)
    try:
        names = os.listdir(target.parent if str(target.parent) else ".")
    except OSError:
        return []
    return sorted(
        target.parent / n for n in names if n.startswith(prefix) and n.endswith(TEMP_SUFFIXES)
    )


def _locked_by_someone(path: Path) -> bool | None:
    """Whether another process holds the lock on ``path``; None if it vanished or cannot lock."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC | os.O_NOFOLLOW)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return None
    finally:
        os.close(fd)
    return False


def live_and_dead(target: Path) -> tuple[list[Path], list[Path]]:
    """Return ``target``'s temporary files whose owner is alive, and those left by dead runs.

    Alive: its lock is held, or its owner's process runs on this host (the moment between
    creating a file and locking it). Dead: neither. A file that cannot be told (no lock
    support, another host) counts as alive, so it is never removed.
    """
    live: list[Path] = []
    dead: list[Path] = []
    for f in _temp_files(target):
        locked = _locked_by_someone(f)
        alive = _owner_alive(f.name)
        if locked is None and not f.exists():
            continue  # renamed or removed meanwhile
        if locked is True:
            live.append(f)
        elif locked is False:
            (live if alive else dead).append(f)
        else:  # cannot be locked here: the owner's process decides, if it can be told
            (dead if alive is False else live).append(f)
    return live, dead


# ---------------------------------------------------------------------- staged files


def _lock_new_file(fd: int) -> None:
    """Take the owner's lock on a file just created.

    Another run may hold it for an instant (:func:`_locked_by_someone` probing whether the
    file is a dead run's leftover); the lock is tried again for up to a second. Without
    lock support the owner tag in the name still names this process.
    """
    import time

    for _ in range(100):
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            time.sleep(0.01)
        except OSError:
            return


class Staged:
    """A temporary file beside ``target``, owned and locked by this process (module docstring).

    Parameters
    ----------
    target : Path
        The file it becomes on :meth:`commit`.
    flag : str
        The option that named the target, for messages.
    suffix : str
        ``.tmp``, or ``.part`` for a recording.

    """

    def __init__(self, target: str | Path, flag: str = "", suffix: str = ".tmp") -> None:
        self.target = Path(target)
        self.flag = flag
        self._lock: int | None = None
        self.committed = False
        self.existed = self.target.exists()
        self._made: list[Path] = []  # directories created for it, removed again on discard
        try:
            self._make_parents()
            name = f"{temp_prefix(self.target)}{owner_tag()}.{secrets.token_hex(4)}{suffix}"
            self.path = self.target.parent / name
            fd = os.open(
                self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_CLOEXEC, 0o666
            )  # the usual permissions, 0o666 less the umask
        except OSError as exc:
            raise self.error("cannot create", exc) from None
        self._lock = fd
        _lock_new_file(fd)
        _STAGED.add(self)

    def _make_parents(self) -> None:
        missing = []
        d = self.target.parent
        while not d.exists() and d != d.parent:
            missing.append(d)
            d = d.parent
        for d in reversed(missing):
            d.mkdir(exist_ok=True)
            self._made.append(d)

    def error(self, doing: str, exc: OSError) -> OutputError:
        """Return the one-line error of a failed write of this target."""
        where = f"{self.flag}: " if self.flag else ""
        kept = f"{self.target} is unchanged" if self.existed else "nothing was written"
        return OutputError([f"{where}{doing} {self.target}: {reason(exc)}; {kept}"])

    def write_bytes(self, data: bytes) -> None:
        """Write ``data`` as the file's whole content."""
        try:
            with open(self.path, "wb") as fh:
                fh.write(data)
        except OSError as exc:
            self.discard()
            raise self.error("cannot write", exc) from None

    def commit(self) -> Path:
        """Rename the file over the target; return the target."""
        try:
            os.replace(self.path, self.target)
        except OSError as exc:
            self.discard()
            raise self.error("cannot write", exc) from None
        self.committed = True
        self._release()
        _STAGED.discard(self)
        return self.target

    def discard(self) -> None:
        """Remove the temporary file (the target stays as it was); nothing after a commit."""
        if self.committed:
            return
        with contextlib.suppress(OSError, AttributeError):
            self.path.unlink()
        self._release()
        for d in reversed(self._made):
            with contextlib.suppress(OSError):
                d.rmdir()  # only if empty
        self._made = []
        _STAGED.discard(self)

    def _release(self) -> None:
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def __enter__(self) -> Staged:
        return self

    def __exit__(self, kind: object, value: object, tb: object) -> None:
        if self._lock is None:
            return
        if kind is None:
            self.commit()
        else:
            self.discard()


_STAGED: set[Staged] = set()
"""This process's staged files, neither committed nor discarded yet."""


def discard_all() -> None:
    """Discard every file this process has staged and not committed.

    For a process about to end at once (``os._exit`` from a plugin's thread), which runs no
    ``finally`` and would otherwise leave its temporary files for the next run to sweep.
    """
    for staged in list(_STAGED):
        staged.discard()


def reason(exc: OSError) -> str:
    """Say why a write failed, naming the limit where one was reached."""
    if exc.errno == errno.EFBIG:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
        if soft != resource.RLIM_INFINITY:
            return (
                f"file too large for the file-size limit (ulimit -f {soft // 1024}, {soft} bytes)"
            )
        return "file too large for the file system"
    if exc.errno == errno.ENOSPC:
        return "no space left on the device"
    if exc.errno == errno.EDQUOT:
        return "the disk quota is exceeded"
    if exc.errno == errno.ENAMETOOLONG:
        return "the name is longer than the file system allows"
    return exc.strerror or type(exc).__name__


def write_bytes_atomic(path: str | Path, data: bytes, flag: str = "") -> None:
    """Write ``data`` to ``path`` through a :class:`Staged` file and a rename.

    A reader never sees a half-written file, and a failed write (an
    :class:`~darepro.errors.OutputError` naming the file) leaves the old file as it was and
    no temporary file behind.
    """
    with Staged(path, flag) as staged:
        staged.write_bytes(data)


def write_text_atomic(path: str | Path, text: str, flag: str = "") -> None:
    """Write ``text`` as UTF-8 atomically; see :func:`write_bytes_atomic`."""
    write_bytes_atomic(path, text.encode("utf-8"), flag)


def write_files(files: Sequence[tuple[str | Path, bytes]], flag: str = "") -> None:
    """Write several files so that all of them change, or none (:func:`commit_together`).

    Every file is staged first: a full disk fails here, before any target changes.
    """
    staged: list[Staged] = []
    try:
        for path, data in files:
            s = Staged(path, flag)
            staged.append(s)
            s.write_bytes(data)
    except BaseException:
        for s in staged:
            s.discard()
        raise
    commit_together(staged)


def commit_together(staged: Sequence[Staged | None]) -> None:
    """Rename written :class:`Staged` files into place, all of them or none.

    Each target's previous version is kept as a hard link until every rename is done, and
    put back if a later one fails (where the file system has no hard links, a failure
    after the first rename can leave the earlier targets new). None entries are skipped.
    """
    items = [s for s in staged if s is not None]
    done: list[tuple[Staged, Path | None]] = []
    try:
        for s in items:
            backup = None
            if s.target.exists():
                backup = s.target.parent / (
                    f"{temp_prefix(s.target)}{owner_tag()}.{secrets.token_hex(4)}.tmp"
                )
                try:
                    os.link(s.target, backup)
                except OSError:
                    backup = None
            done.append((s, backup))
            s.commit()
    except BaseException:
        for s, backup in done[:-1]:
            with contextlib.suppress(OSError):
                if backup is not None:
                    os.replace(backup, s.target)
                else:
                    s.target.unlink()
        for s in items:
            s.discard()
        raise
    finally:
        for _, backup in done:
            if backup is not None:
                with contextlib.suppress(OSError):
                    backup.unlink()


def figure_bytes(fig: Any, path: str | Path, **savefig: Any) -> bytes:
    """Return a Matplotlib figure rendered in the format of ``path``'s suffix, in memory.

    Written with :func:`write_bytes_atomic` (or :func:`write_files` for a PNG and PDF
    pair), a picture is never left half-written over an old one.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix[1:].lower(), **savefig)
    return buf.getvalue()


def claim(target: str | Path, flag: str, suffix: str = ".tmp") -> tuple[Staged, list[Path]]:
    """Stage ``target`` for a run that writes it later; refuse if a live run writes it.

    Returns the staged file and the temporary files of dead runs that were removed.

    Raises
    ------
    OutputError
        When another live process has a temporary file of ``target``.

    """
    t = Path(target)
    _, dead = live_and_dead(t)
    removed = []
    for f in dead:
        with contextlib.suppress(OSError):
            f.unlink()
            removed.append(f)
    mine = Staged(t, flag, suffix)
    others = [f for f in live_and_dead(t)[0] if f != mine.path]
    if others:
        mine.discard()
        m = _TAG.search(others[0].name)
        who = f"process {m.group('pid')} on host {m.group('host')}" if m else "another process"
        raise OutputError(
            [
                f"{flag}: another darepro run ({who}) is writing {t} (its temporary file "
                f"{others[0].name}); wait for it to finish or choose another {flag}"
            ]
        )
    return mine, removed
