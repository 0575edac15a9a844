"""What ``darepro`` imports before it does anything: ``python -X importtime`` per command.

Usage::

    .venv/bin/python benchmarks/bench_cli_imports.py [--repeat 5] [--src DIR]

For each command it runs ``python -X importtime -m darepro.cli ARGS`` ``--repeat`` times in
fresh processes and prints the import time (the sum of the cumulative times of the
top-level imports, as ``-X importtime`` reports them: the interpreter's own start-up is not
included), the process's wall time, and which heavy packages were imported (at any depth;
``darepro.sim`` is the simulator, ``darepro.sim.planners`` the planner registry).
``--src DIR`` measures another source tree (say, an older commit exported with
``git archive``) with the same interpreter and packages: ``PYTHONPATH=DIR`` is put in front.
``--only WORD`` measures only the commands whose arguments start with WORD (repeatable,
say ``--only map-info``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COMMANDS = [
    ["--version"],
    ["--help"],
    ["planners"],
    ["map-info", "--help"],
    ["map-info", str(ROOT / "maps" / "maze.csv")],
    ["map-info", str(ROOT / "maps" / "maze.csv"), "--json"],
    ["episode", "--help"],
]
HEAVY = ["numpy", "numba", "scipy", "skimage", "shapely", "matplotlib", "pandas", "rerun"]
HEAVY += ["snakemake", "darepro.sim", "darepro.sim.planners"]


def measure(args: list[str], env: dict[str, str]) -> tuple[float, float, set[str]]:
    """Return (import seconds, wall seconds, heavy top-level packages imported) of one run."""
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "darepro.cli", *args],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"darepro {' '.join(args)} exited {proc.returncode}:\n{proc.stderr}")
    total_us, heavy = 0, set()
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = (p.strip() for p in line.removeprefix("import time:").split("|"))
        if not cumulative.isdigit():
            continue  # the header line
        raw = line.rsplit("|", 1)[1]
        if raw.startswith(" ") and not raw.startswith("  "):  # a top-level import
            total_us += int(cumulative)
        heavy |= {h for h in HEAVY if name == h}
    return total_us / 1e6, wall, heavy


def main() -> None:
    """Measure every command and print a Markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per command (default 5)")
    ap.add_argument("--src", type=Path, help="source tree to measure instead of the installed one")
    ap.add_argument(
        "--only", action="append", metavar="WORD", help="only the commands starting with WORD"
    )
    args = ap.parse_args()
    env = dict(os.environ)
    if args.src is not None:
        env["PYTHONPATH"] = str(args.src.resolve()) + os.pathsep + env.get("PYTHONPATH", "")
    print("| command | imports (s), median | min | wall (s), median | heavy packages imported |")
    print("|---|---:|---:|---:|---|")
    for cmd in COMMANDS:
        if args.only and cmd[0] not in args.only:
            continue
        runs = [measure(cmd, env) for _ in range(args.repeat)]
        imports = [r[0] for r in runs]
        walls = [r[1] for r in runs]
        heavy = ", ".join(h for h in HEAVY if h in runs[0][2]) or "none"
        shown = " ".join(Path(a).name if "/" in a else a for a in cmd)
        print(
            f"| `darepro {shown}` | {statistics.median(imports):.3f} | {min(imports):.3f} | "
            f"{statistics.median(walls):.3f} | {heavy} |"
        )


if __name__ == "__main__":
    main()
