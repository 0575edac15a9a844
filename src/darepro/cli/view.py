"""``darepro view``: open an episode recording in the Rerun viewer (native or web).

The viewer is the ``rerun`` binary of the rerun-sdk wheel (package ``rerun_cli``), run by
its path, so that it is found without the virtual environment on ``PATH``.
Every server it starts (the native viewer's own gRPC port, and for ``--web`` the web page
and the gRPC proxy) is bound to 127.0.0.1: Rerun binds every interface by default.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path
from urllib.parse import quote

from darepro.recording import RecordingError

LOCALHOST = "127.0.0.1"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` subcommand."""
    p = sub.add_parser(
        "view",
        help="open an episode recording (.rrd) in the Rerun viewer",
        description="Open a recording written by 'darepro episode --record' in the Rerun "
        "viewer; with --web, serve the web viewer on 127.0.0.1 instead.",
    )
    p.add_argument("recording", type=Path, metavar="FILE.rrd", help="the recording")
    p.add_argument(
        "--web",
        action="store_true",
        help="serve the web viewer at http://127.0.0.1:PORT (localhost only) instead of "
        "opening the native viewer",
    )
    p.add_argument("--port", type=int, default=9090, help="web page port for --web (default 9090)")
    p.add_argument(
        "--grpc-port",
        type=int,
        default=9876,
        help="port of the viewer's gRPC server (default 9876)",
    )
    p.set_defaults(func=run)


def _check_port(value: int, flag: str) -> int:
    if not 1 <= value <= 65535:
        raise RecordingError(f"{flag}: {value} is not a port; expected 1 <= PORT <= 65535")
    return value


def viewer_command(
    recording: Path, web: bool = False, port: int = 9090, grpc_port: int = 9876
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
    """Start the viewer and wait for it to exit; return its exit status."""
    path = check_recording(args.recording)
    port = _check_port(args.port, "--port")
    grpc_port = _check_port(args.grpc_port, "--grpc-port")
    cmd = viewer_command(path, web=args.web, port=port, grpc_port=grpc_port)
    if args.web:
        print(f"serving {path} at {web_url(port, grpc_port)} (Ctrl-C stops)", file=sys.stderr)
    return subprocess.run(cmd, check=False).returncode
