"""While a command runs, ``os._exit`` from its own main thread is refused, in one line.

``sys.exit`` raises ``SystemExit``, which the plugin guard reports (a planner "exited the
interpreter"). ``os._exit`` ends the process at once, skipping every handler: a plugin
planner that called ``os._exit(0)`` made ``darepro episode`` end with exit status 0, no
``result.json`` and no message. :func:`refusing_hard_exit` replaces ``os._exit`` for the
command's duration with a function that raises :class:`HardExit` in the command's main
thread, so that the plugin guard reports it as it reports any exception of a planner
(naming the planner, the step and its frames), and anywhere else the command line ends
with exit status 2 and one line. A call from another thread of the command prints one
line and ends the process with a non-zero status (0 becomes 2); a forked child
(``multiprocessing``) keeps the real ``os._exit``, and a call kept past the command (an
``atexit`` hook of the plugin) does nothing, so the command keeps its own exit status.

What is not covered: a plugin calling the C library's ``_exit`` itself (``posix._exit``,
``ctypes``), or killing its own process: the exit status is then non-zero (a signal), or
zero with no result file, which a workflow's missing-output check reports.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterator
from typing import NoReturn


class HardExit(BaseException):
    """``os._exit`` called while a darepro command ran (see the module docstring)."""


@contextlib.contextmanager
def refusing_hard_exit() -> Iterator[None]:
    """Replace ``os._exit`` with :func:`_refuse` inside the block."""
    real = os._exit
    pid = os.getpid()
    active = True

    def _refuse(status: int) -> NoReturn:
        if os.getpid() != pid:  # a forked child: its exit is its own
            real(status)
        if not active:  # kept by a plugin past this command
            if os._exit is not real:  # another command's guard (a later one, same process)
                os._exit(status)
            return  # type: ignore[misc]  # an atexit hook: the command has its own status
        what = f"os._exit({status!r}) was called"
        if threading.current_thread() is not threading.main_thread():
            print(
                f"darepro: error: {what} in thread {threading.current_thread().name!r}; the "
                "command ends without writing its outputs",
                file=sys.stderr,
                flush=True,
            )
            from darepro.outputs import discard_all

            discard_all()  # this process runs no finally: its temporary files go now
            real(status if isinstance(status, int) and status != 0 else 2)
        raise HardExit(
            f"{what}, which would end darepro before it writes its outputs; expected a planner "
            "to return (a Decision, or None) or to raise"
        )

    os._exit = _refuse
    try:
        yield
    finally:
        os._exit = real
        active = False
