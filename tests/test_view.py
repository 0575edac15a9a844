"""``darepro view`` without a display and with its ports taken (no real display needed).

The viewer processes these tests start are real (the ``rerun`` binary of the wheel); the
web viewer serves without a display, and a native viewer pointed at a display that does
not exist fails the way it would on a headless machine.
"""

import contextlib
import errno
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
import warnings

import psutil
import pytest

from catalogue import CATALOGUE
from darepro.cli import main
from darepro.cli.view import (
    DEFAULT_GRPC_PORT,
    choose_port,
    display_available,
    port_in_use,
)
from darepro.recording import RecordingError
from darepro.world.mapfile import write_segments
from ports import free_port, free_ports


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("view")
    walls, _ = CATALOGUE["l_room_with_door"]()
    room = tmp / "room.csv"
    write_segments(room, walls)
    rrd = tmp / "ep.rrd"
    args = ["episode", "--map", str(room), "--out", str(tmp / "ep"), "--record", str(rrd)]
    assert main([*args, "--quiet"]) == 0
    return rrd


@pytest.fixture(autouse=True)
def no_server_left(request):
    """After each test, no Rerun server of this module's recording may run on (a leaked one
    spins and slows every later test): any left is killed and reported as a warning."""
    yield
    if "recording" not in request.fixturenames:
        return
    rrd = str(request.getfixturevalue("recording"))
    deadline = time.monotonic() + 10
    while True:
        left = []
        for q in psutil.process_iter(["cmdline", "ppid"]):
            with contextlib.suppress(psutil.Error):
                if rrd in (q.info["cmdline"] or []) and q.info["ppid"] == 1:
                    left.append(q)
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    for q in left:
        with contextlib.suppress(psutil.Error):
            q.kill()
    if left:
        warnings.warn(f"{request.node.name} left a Rerun server running: {left}", stacklevel=1)


def _listener(port=0):
    """A socket listening on 127.0.0.1:port (a stand-in for a viewer already running)."""
    s = socket.socket()
    s.bind(("127.0.0.1", port))
    s.listen()
    s.setblocking(False)
    return s


def _headless_env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return {**env, "RUST_LOG": "warn", **extra}


def _start_view(args, env):
    return subprocess.Popen(
        [sys.executable, "-m", "darepro.cli", "view", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _stop(proc):
    for q in [*psutil.Process(proc.pid).children(recursive=True), proc]:
        with contextlib.suppress(psutil.NoSuchProcess):
            q.terminate()
    proc.wait(timeout=20)


def _read_until(proc, needle, timeout=60):
    """Lines of the process's stderr up to the first that contains ``needle``."""
    lines, deadline = [], time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if needle in line:
            return lines
    raise AssertionError(f"no {needle!r} in {lines}")


def _listening_ports(proc):
    procs = [psutil.Process(proc.pid), *psutil.Process(proc.pid).children(recursive=True)]
    return {c.laddr.port for q in procs for c in q.net_connections() if c.status == "LISTEN"}


def _http_status(url, timeout=60):
    deadline = time.monotonic() + timeout
    while True:
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                return r.status
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def test_display_detection():
    assert not display_available({}, "linux")
    assert display_available({"DISPLAY": ":0"}, "linux")
    assert display_available({"WAYLAND_DISPLAY": "wayland-0"}, "linux")
    assert display_available({}, "darwin")


def test_without_a_display_the_web_viewer_is_served(recording):
    port, grpc = free_ports(2)
    proc = _start_view(
        [str(recording), "--port", str(port), "--grpc-port", str(grpc)], _headless_env()
    )
    try:
        lines = _read_until(proc, "view: serving")
        assert "no display" in lines[0] and "web viewer instead" in lines[0]
        assert f"http://127.0.0.1:{port}/" in lines[-1]
        assert _http_status(f"http://127.0.0.1:{port}/") == 200
        assert proc.poll() is None  # still serving
    finally:
        _stop(proc)


def test_a_native_viewer_that_cannot_open_says_what_to_do(recording):
    grpc = free_port()
    env = _headless_env(DISPLAY=":31999")  # an X display that does not exist
    proc = subprocess.run(
        [sys.executable, "-m", "darepro.cli", "view", str(recording), "--grpc-port", str(grpc)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode != 0
    assert f"'darepro view --web {recording}'" in proc.stderr


def test_a_default_port_in_use_is_replaced_by_a_free_one():
    held = _listener()
    try:
        taken = held.getsockname()[1]
        assert port_in_use(taken)
        port, why = choose_port(None, taken, "--grpc-port")
        assert port != taken and not port_in_use(port)
        assert why == f"--grpc-port: port {taken} is in use (another viewer?), using {port} instead"
        assert choose_port(None, port, "--port") == (port, None)
        assert choose_port(None, port, "--port", avoid=[port])[0] != port
    finally:
        held.close()


def test_a_requested_port_in_use_is_an_error(recording, capsys):
    held = _listener()
    try:
        taken = held.getsockname()[1]
        with pytest.raises(RecordingError, match=f"--port {taken}: the port is in use"):
            choose_port(taken, 9090, "--port")
        assert main(["view", "--web", str(recording), "--port", str(taken)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"darepro: error: --port {taken}: the port is in use")
        assert main(["view", "--web", str(recording), "--grpc-port", "0"]) == 2
        assert "--grpc-port: 0 is not a port" in capsys.readouterr().err
    finally:
        held.close()


def test_a_viewer_on_the_default_port_is_not_handed_the_recording(recording):
    """Something listens on Rerun's default gRPC port: the command starts its own viewer."""
    try:
        held = _listener(DEFAULT_GRPC_PORT)
    except OSError as exc:  # already held by another process: just as taken
        assert exc.errno == errno.EADDRINUSE
        held = None
    port = free_port()
    proc = _start_view(["--web", str(recording), "--port", str(port)], _headless_env())
    try:
        lines = _read_until(proc, "view: serving")
        said = "".join(lines)
        assert f"port {DEFAULT_GRPC_PORT} is in use" in said
        used = int(said.split("using ")[1].split()[0])
        assert used != DEFAULT_GRPC_PORT
        assert _http_status(f"http://127.0.0.1:{port}/") == 200
        deadline = time.monotonic() + 30
        while not {port, used} <= _listening_ports(proc) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert {port, used} <= _listening_ports(proc)
        if held is not None:  # nobody connected to the stand-in viewer
            with pytest.raises(BlockingIOError):
                held.accept()
    finally:
        _stop(proc)
        if held is not None:
            held.close()


def _serving(args, env, ports, timeout=60):
    """Start ``darepro view`` and wait until the viewer listens on every one of ``ports``."""
    proc = _start_view(args, env)
    deadline = time.monotonic() + timeout
    while not set(ports) <= _listening_ports(proc):
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline, f"not listening on {ports}"
        time.sleep(0.2)
    return proc


def _freed(ports, timeout=10):
    deadline = time.monotonic() + timeout
    while any(port_in_use(p) for p in ports) and time.monotonic() < deadline:
        time.sleep(0.1)
    return not any(port_in_use(p) for p in ports)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_a_stop_signal_stops_the_viewer_server_and_frees_its_ports(recording, sig):
    """``kill PID`` (or Ctrl-C to the PID alone, or a closed terminal) of ``darepro view
    --web``: the rerun server it started stops too, and neither port is held after."""
    port, grpc = free_ports(2)
    args = ["--web", str(recording), "--port", str(port), "--grpc-port", str(grpc)]
    proc = _serving(args, _headless_env(), [port, grpc])
    servers = psutil.Process(proc.pid).children(recursive=True)
    assert servers
    try:
        proc.send_signal(sig)
        assert proc.wait(timeout=30) == 128 + sig
        _, gone_alive = psutil.wait_procs(servers, timeout=10)
        assert not gone_alive
        assert _freed([port, grpc])
        assert f"stopped by {sig.name}" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            _stop(proc)


def _servers_on(grpc: int) -> list[psutil.Process]:
    """Rerun servers of any parent, alive, started for the gRPC port ``grpc``."""
    out = []
    for q in psutil.process_iter(["cmdline"]):
        cmd = q.info["cmdline"] or []
        if "--serve-web" in cmd and "--port" in cmd and str(grpc) in cmd:
            out.append(q)
    return out


@pytest.mark.parametrize("delay_s", [0.0, 0.02, 0.05, 0.1, 0.3])
def test_a_stop_signal_while_the_server_starts_leaves_no_server(recording, delay_s):
    """SIGTERM as the server is being started (the moment after the last line before it):
    no rerun server is left running, orphaned, whatever the moment."""
    port, grpc = free_ports(2)
    args = ["--web", str(recording), "--port", str(port), "--grpc-port", str(grpc)]
    proc = _start_view(args, _headless_env())
    try:
        _read_until(proc, "opens at its last step")
        time.sleep(delay_s)
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 15
        while _servers_on(grpc) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = _servers_on(grpc)
        for q in left:
            q.kill()
        assert not left and _freed([port, grpc])
    finally:
        if proc.poll() is None:
            _stop(proc)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_viewer_server_dies_with_a_killed_darepro_view(recording):
    port, grpc = free_ports(2)
    args = ["--web", str(recording), "--port", str(port), "--grpc-port", str(grpc)]
    proc = _serving(args, _headless_env(), [port, grpc])
    servers = psutil.Process(proc.pid).children(recursive=True)
    proc.kill()  # SIGKILL: no handler runs
    proc.wait(timeout=30)
    _, alive = psutil.wait_procs(servers, timeout=10)
    for q in alive:
        q.kill()
    assert not alive and _freed([port, grpc])


def test_the_web_viewer_says_to_wait_and_how_to_replay(recording):
    port, grpc = free_ports(2)
    args = ["--web", str(recording), "--port", str(port), "--grpc-port", str(grpc)]
    proc = _start_view(args, _headless_env())
    try:
        said = "".join(_read_until(proc, "opens at its last step"))
        assert "the first load can take a minute" in said
        assert "drag the time cursor at the bottom" in said
    finally:
        _stop(proc)


def test_the_recording_opens_at_its_last_step(recording):
    """The blueprint in the file has the time panel follow the data, so the viewer opens
    with the cursor at the last step (the whole map), not at step 0 (an empty one)."""
    import rerun.blueprint as rrb
    from rerun.chunk import RrdReader

    reader = RrdReader(recording)
    (blueprint,) = reader.blueprints()
    states = []
    for chunk in reader.stream(store=blueprint).to_chunks():
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if str(chunk.entity_path) == "/time_panel" and name.endswith(":play_state"):
                states += [v for cell in batch.column(name).to_pylist() for v in cell or []]
    assert states == [rrb.components.PlayState.Following.value]
