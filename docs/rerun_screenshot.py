"""Make the README's screenshot: an office episode at mid-run in the Rerun viewer, headless.

Usage (needs ``xvfb-run`` and Mesa's Vulkan driver: ``apt-get install xvfb mesa-vulkan-drivers``)::

    .venv/bin/python docs/rerun_screenshot.py                  # docs/rerun_office_midrun.png

It records the episode (``darepro episode ... --record``), starts the viewer from the
rerun-sdk wheel in a virtual X display (bound to 127.0.0.1), opens the recording, moves the
time cursor to the middle step with the viewer's control API and saves a screenshot.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil
from rerun.experimental import ViewerClient

from darepro.cli.view import rerun_executable

ROOT = Path(__file__).resolve().parent.parent


def free_port() -> int:
    """Return a free TCP port on 127.0.0.1."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main() -> None:
    """Record the episode, open it in a headless viewer, move the cursor, screenshot."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, default=ROOT / "maps" / "office.csv")
    ap.add_argument("--planner", default="nf")
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--at", type=float, default=0.5, help="where to put the cursor (0..1)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "rerun_office_midrun.png")
    ap.add_argument("--size", default="1600x900", help="window size, logical pixels")
    ap.add_argument("--max-steps", type=int, help="step budget of the episode")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        rrd = Path(tmp) / "episode.rrd"
        episode = ["episode", "--map", str(args.map), "--planner", args.planner]
        episode += ["--start", str(args.start), "--quiet", "--out", tmp, "--record", str(rrd)]
        if args.max_steps is not None:
            episode += ["--max-steps", str(args.max_steps)]
        subprocess.run([sys.executable, "-m", "darepro.cli", *episode], check=True)
        steps = json.loads((Path(tmp) / "result.json").read_text())["steps"]
        port = free_port()
        viewer = [*rerun_executable(), "--bind", "127.0.0.1", "--port", str(port)]
        viewer += ["--hide-welcome-screen", "--window-size", args.size]
        # a screen far larger than the window keeps the pointer (at its centre) off the window
        xvfb = ["xvfb-run", "-a", "-s", "-screen 0 7000x4000x24"]
        env = {**os.environ, "WGPU_BACKEND": "vulkan"}
        proc = subprocess.Popen(
            [*xvfb, *viewer], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        try:
            client = None
            for _ in range(120):
                try:
                    client = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
                    client.get_state()
                    break
                except Exception:  # the viewer is still starting
                    client = None
                    time.sleep(0.5)
            if client is None:
                raise SystemExit("the viewer did not start")
            client.open(str(rrd))
            time.sleep(5.0)  # let the chunks load
            step = round(args.at * steps)
            client.set_time("step", sequence=step, play_state="paused")
            time.sleep(3.0)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            client.save_screenshot(str(args.out.resolve()))
            print(f"{args.out}: step {step} of {steps}")
        finally:  # xvfb-run starts Xvfb and the viewer as children: stop them all
            for q in [*psutil.Process(proc.pid).children(recursive=True), proc]:
                q.terminate()
            proc.wait(timeout=30)


if __name__ == "__main__":
    main()
