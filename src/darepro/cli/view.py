"""``darepro view``: open an episode recording in the Rerun viewer (native or web).

The viewer is the ``rerun`` binary of the rerun-sdk wheel (package ``rerun_cli``), run by
its path, so that it is found without the virtual environment on ``PATH``.
Every server it starts (the native viewer's own gRPC port, and for ``--web`` the web page
and the gRPC proxy) is bound to 127.0.0.1: Rerun binds every interface by default.

Two things a newcomer would otherwise trip over. Without a display (Linux with neither
``DISPLAY`` nor ``WAYLAND_DISPLAY``) the native viewer cannot open a window, so the web
viewer is served instead, with a message saying so. And the ``rerun`` binary hands a
recording to any viewer already listening on its gRPC port and exits at once, so a
default port that is in use is replaced by a free one (and a port given on the command
line must be free): the recording always opens in the viewer this command starts.

The viewer's own output goes through :func:`viewer_line`: its address lines are dropped
(this command prints the one address to open, with 127.0.0.1, where Rerun's own line says
``localhost``), and its colour codes are removed when the output is not a terminal.

The viewer dies with this command (:func:`relay`): it runs in a process group of its own,
SIGTERM, SIGINT and SIGHUP to this command stop that whole group (and wait for it) before
the command exits with 128 plus the signal's number, and on Linux the viewer is also told
to stop when this command dies in any other way (``PR_SET_PDEATHSIG``), so that no web
server is left holding its ports. The recording opens at its last step (the blueprint's
time panel follows the data, :func:`darepro.recording.map_blueprint`); the command says
how to replay it, and for the web viewer that its first load can take a minute without a
GPU.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import re
import signal
import socket
import subprocess
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from types import FrameType
from typing import Any
from urllib.parse import quote

from darepro.recording import RecordingError

LOCALHOST = "127.0.0.1"
DEFAULT_PORT = 9090
"""Default port of the web page (``--web``)."""
DEFAULT_GRPC_PORT = 9876
"""Default port of the viewer's gRPC server (Rerun's own default)."""
_CONTROL = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
"""A terminal control sequence (ANSI CSI: colours, styles)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` subcommand."""
    p = sub.add_parser(
        "view",
        help="open an episode recording (.rrd) in the Rerun viewer",
        description="Open a recording written by 'darepro episode --record' in a Rerun "
        "viewer that this command starts; with --web (or without a display), serve the web "
        "viewer on 127.0.0.1 instead. A default port that is in use (say, by a viewer "
        "already running) is replaced by a free one, so the recording never goes to a "
        "viewer this command did not start.",
    )
    p.add_argument("recording", type=Path, metavar="FILE.rrd", help="the recording")
    p.add_argument(
        "--web",
        action="store_true",
        help="serve the web viewer at http://127.0.0.1:PORT (localhost only) instead of "
        "opening the native viewer (the default without a display)",
    )
    p.add_argument(
        "--port",
        type=int,
        help=f"web page port for --web (default {DEFAULT_PORT}, or a free one if it is in use)",
    )
    p.add_argument(
        "--grpc-port",
        type=int,
        help=f"port of the viewer's gRPC server (default {DEFAULT_GRPC_PORT}, or a free one "
        "if it is in use)",
    )
    p.set_defaults(func=run)


def _check_port(value: int, flag: str) -> int:
    if not 1 <= value <= 65535:
        raise RecordingError(f"{flag}: {value} is not a port; expected 1 <= PORT <= 65535")
    return value


def port_in_use(port: int) -> bool:
    """Whether a TCP port of 127.0.0.1 cannot be bound (something, say a viewer, holds it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((LOCALHOST, port))
        except OSError:
            return True
    return False


def free_port(avoid: Iterable[int] = ()) -> int:
    """Return a TCP port of 127.0.0.1 that is free now, not one of ``avoid``."""
    for _ in range(100):
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind((LOCALHOST, 0))
            port = int(s.getsockname()[1])
        if port not in set(avoid):
            return port
    raise RecordingError("no free TCP port on 127.0.0.1")  # pragma: no cover


def choose_port(
    requested: int | None, default: int, flag: str, avoid: Iterable[int] = ()
) -> tuple[int, str | None]:
    """Return the port to serve on and, when it is not the one expected, why.

    A port given on the command line must be free (a viewer listening there would be
    handed the recording); a default that is in use is replaced by a free port.

    Raises
    ------
    RecordingError
        When the requested port is out of range or in use.

    """
    avoid = set(avoid)
    if requested is not None:
        port = _check_port(requested, flag)
        if port in avoid or port_in_use(port):
            raise RecordingError(
                f"{flag} {port}: the port is in use on {LOCALHOST} (another Rerun viewer?); "
                f"expected a free port, or leave out {flag} to get one"
            )
        return port, None
    if default not in avoid and not port_in_use(default):
        return default, None
    port = free_port(avoid | {default})
    return port, f"{flag}: port {default} is in use (another viewer?), using {port} instead"


def display_available(
    environ: Mapping[str, str] | None = None, platform: str = sys.platform
) -> bool:
    """Whether the native viewer can open a window.

    Always on macOS and Windows; elsewhere only with ``DISPLAY`` (X11) or
    ``WAYLAND_DISPLAY`` set.

    >>> display_available({}, "linux"), display_available({"DISPLAY": ":0"}, "linux")
    (False, True)
    """
    env = os.environ if environ is None else environ
    if platform in ("darwin", "win32"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def viewer_command(
    recording: Path,
    web: bool = False,
    port: int = DEFAULT_PORT,
    grpc_port: int = DEFAULT_GRPC_PORT,
) -> list[str]:
    """Return the command line that opens ``recording`` (see the module docstring).

    >>> viewer_command(Path("ep.rrd"))[-5:]
    ['ep.rrd', '--bind', '127.0.0.1', '--port', '9876']
    >>> viewer_command(Path("ep.rrd"), web=True)[-8:]  # doctest: +NORMALIZE_WHITESPACE
    ['--serve-web', 'ep.rrd', '--bind', '127.0.0.1', '--web-viewer-port', '9090',
     '--port', '9876']
    """
    base = rerun_executable()
    if web:
        return [
            *base,
            "--serve-web",
            str(recording),
            "--bind",
            LOCALHOST,
            "--web-viewer-port",
            str(port),
            "--port",
            str(grpc_port),
        ]
    return [*base, str(recording), "--bind", LOCALHOST, "--port", str(grpc_port)]


def rerun_executable() -> list[str]:
    """Return the command that starts the wheel's ``rerun`` binary."""
    import rerun_cli

    exe = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform == "win32" else "rerun")
    if exe.is_file():
        return [str(exe)]
    return [sys.executable, "-m", "rerun_cli"]  # other layouts (macOS app bundle)


def web_url(port: int, grpc_port: int) -> str:
    """Return the address of the web viewer served by ``darepro view --web``."""
    proxy = quote(f"rerun+http://{LOCALHOST}:{grpc_port}/proxy", safe="")
    return f"http://{LOCALHOST}:{port}/?url={proxy}"


def check_recording(path: Path) -> Path:
    """Return ``path`` if it is an existing ``.rrd`` file, else raise :class:`RecordingError`."""
    if path.suffix != ".rrd":
        raise RecordingError(f"{path}: expected a Rerun recording, a file ending in .rrd")
    if not path.is_file():
        raise RecordingError(
            f"{path}: no such recording (write one with 'darepro episode --record')"
        )
    return path


def run(args: argparse.Namespace) -> int:
    """Start a viewer of the recording and wait for it to exit; return its exit status."""
    path = check_recording(args.recording)
    web = args.web
    headless = not web and not display_available()
    if headless:
        say(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset), so the native viewer cannot "
            "open a window; serving the web viewer instead"
        )
        web = True
    grpc_port, why = choose_port(args.grpc_port, DEFAULT_GRPC_PORT, "--grpc-port")
    if why:
        say(why)
    port = 0
    if web:
        port, why = choose_port(args.port, DEFAULT_PORT, "--port", avoid=[grpc_port])
        if why:
            say(why)
    elif args.port is not None:
        _check_port(args.port, "--port")
    cmd = viewer_command(path, web=web, port=port, grpc_port=grpc_port)
    if web:
        say(f"serving {path} at {web_url(port, grpc_port)} (Ctrl-C stops)")
        if headless:
            say(
                f"from another machine: ssh -L {port}:{LOCALHOST}:{port} -L "
                f"{grpc_port}:{LOCALHOST}:{grpc_port} THIS_HOST, then open that address there"
            )
        say(
            "in a browser without a GPU (software rendering) the first load can take a "
            "minute: wait for the map to appear"
        )
    else:
        say(f"opening {path} in a new native viewer (gRPC port {grpc_port}; close it to exit)")
    say(REPLAY)
    status = relay(cmd, sys.stderr.isatty())
    if status > 128 and status - 128 in STOP_SIGNALS:
        name = signal.Signals(status - 128).name
        say(f"stopped by {name}; the viewer it started has stopped too")
        return status
    if status != 0 and not web:
        say(
            f"the native viewer exited with status {status} (no usable display or graphics "
            f"driver?); 'darepro view --web {path}' serves the web viewer instead"
        )
    return status


def viewer_line(line: str, terminal: bool) -> str | None:
    r"""Return a line of the viewer's output as this command shows it, or None to drop it.

    The viewer's lines that announce an address are dropped: this command has printed the
    one address to open. Control codes are removed unless the output is a terminal.

    >>> viewer_line("\x1b[32m INFO\x1b[0m Loading ep.rrd\n", terminal=False)
    ' INFO Loading ep.rrd\n'
    >>> viewer_line("Hosting a web-viewer at http://127.0.0.1:9090 - connect at ...", True) is None
    True
    """
    plain = _CONTROL.sub("", line)
    if "http://" in plain or "https://" in plain:
        return None
    return line if terminal else plain


REPLAY = (
    "the recording opens at its last step (the whole episode); drag the time cursor at "
    "the bottom, or press the play button there, to replay it from step 0"
)

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
"""Signals that stop this command and the viewer it started (:func:`relay`)."""

STOP_WAIT_S = 10.0
"""Seconds the viewer gets to exit after SIGTERM before it is killed."""


def relay(cmd: list[str], terminal: bool) -> int:
    """Run the viewer, pass its output through :func:`viewer_line`; return its exit status.

    The viewer runs in a process group of its own. SIGTERM, SIGINT (Ctrl-C) and SIGHUP to
    this process stop that group, wait for it, and make the status ``128 + signal``; and on
    Linux the viewer is killed should this process die without a word (SIGKILL). The
    handlers are in place before the viewer starts, so a signal at any moment, its start
    included, leaves no viewer running.
    """
    received: list[int] = []
    started: list[subprocess.Popen[str]] = []

    def stop(signum: int, _frame: FrameType | None) -> None:
        if not received:
            received.append(signum)
            for proc in started:
                _terminate(proc)

    with _handling(STOP_SIGNALS, stop):
        if received:  # stopped before the viewer started
            return 128 + received[0]
        linux = sys.platform.startswith("linux")
        proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            errors="replace",
            start_new_session=True,  # its own group: stopped as one, whoever got the signal
            preexec_fn=functools.partial(_die_with_parent, os.getpid()) if linux else None,
        )
        started.append(proc)
        if received:  # the signal came while it started
            _terminate(proc)
        assert proc.stdout is not None
        try:
            for line in proc.stdout:
                shown = viewer_line(line, terminal)
                if shown is not None:
                    sys.stderr.write(shown)
                    sys.stderr.flush()
        finally:
            if proc.poll() is None and not received:
                _terminate(proc)  # an error of this command's own: leave nothing behind
            status = _wait(proc)
    return 128 + received[0] if received else status


def _die_with_parent(parent: int) -> None:  # pragma: no cover - runs in the child, before exec
    """Ask Linux to kill the viewer when this process dies (``PR_SET_PDEATHSIG``).

    SIGKILL, not SIGTERM: with nobody left to read its output or to wait for it, a viewer
    asked to stop could linger. A parent that died before the request was made is not
    watched: the child then ends at once, rather than running on with nobody to stop it.
    """
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:
        os._exit(1)


@contextlib.contextmanager
def _handling(
    signals: Iterable[signal.Signals], handler: Callable[[int, FrameType | None], None]
) -> Iterator[None]:
    """Install ``handler`` for ``signals`` for the ``with`` block, then restore the old ones."""
    before: dict[signal.Signals, Any] = {}
    for sig in signals:
        with contextlib.suppress(ValueError, OSError):  # not the main thread; no SIGHUP
            before[sig] = signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, old in before.items():
            signal.signal(sig, old)


def _terminate(proc: subprocess.Popen[str]) -> None:
    """Send SIGTERM to the viewer's whole process group (the viewer and any child of it)."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGTERM)


def _wait(proc: subprocess.Popen[str]) -> int:
    """Wait for the viewer; kill its group if it has not exited :data:`STOP_WAIT_S` later."""
    try:
        return proc.wait(timeout=STOP_WAIT_S)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        return proc.wait()


def say(message: str) -> None:
    """Print one ``darepro view: ...`` line to standard error."""
    print(f"darepro view: {message}", file=sys.stderr, flush=True)
