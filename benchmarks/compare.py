"""Run one benchmark on two checkouts, alternating, and print the time ratio per row.

Usage::

    .venv/bin/python benchmarks/compare.py --a ../main --b . --pairs 3 -- \\
        bench_episodes.py --map maps/office.csv --planners nf,da,ig --starts 2
    .venv/bin/python benchmarks/compare.py --a ../main --b . --pairs 2 -- \\
        bench_conformance.py tests/reference/public-code/maze-*

Each checkout runs its own copy of the script (``CHECKOUT/benchmarks/SCRIPT``), from its
own root and with its own ``src`` first on ``PYTHONPATH``, with this interpreter (one
virtual environment serves both). The pairs alternate A B, B A, A B, ... so that a change
in the machine's load falls on both sides. Rows are read from the scripts' own output
(``bench_episodes.py``'s table rows, ``bench_conformance.py``'s per-trace lines); a row's
result (d_T, or "identical") must be the same on both sides. Prints per row the median CPU
time of each side and ``A / B``: above 1, B is faster; and names the rows under 0.2 s of
CPU, whose ratios the scripts' 0.01 s resolution makes coarse.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path

COARSE_S = 0.2
"""Rows below this many CPU seconds: the 0.01 s the scripts print is 5% or more of them."""

EPISODE_ROW = re.compile(r"^\| (\S+) \| (\d+) \| ([\d.]+) \| \d+ \| \d+ \| ([\d.]+) \| ([\d.]+) \|")
TRACE_ROW = re.compile(r"^(\S+-\S+-\d+)\s+(\S+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s")


def rows(output: str) -> dict[str, tuple[str, float, float]]:
    """Return ``row -> (result, wall s, CPU s)`` from a benchmark's output."""
    out: dict[str, tuple[str, float, float]] = {}
    for line in output.splitlines():
        m = EPISODE_ROW.match(line)
        if m:
            planner, start, d_t, wall, cpu = m.groups()
            out[f"{planner} start {start}"] = (d_t, float(wall), float(cpu))
            continue
        m = TRACE_ROW.match(line)
        if m:
            trace, _, _, wall, cpu = m.groups()
            out[trace] = ("identical", float(wall), float(cpu))
    return out


def run(checkout: Path, script: str, args: list[str]) -> dict[str, tuple[str, float, float]]:
    """Run ``CHECKOUT/benchmarks/SCRIPT ARGS`` from the checkout's root; return its rows."""
    env = {**os.environ, "PYTHONPATH": str(checkout / "src")}
    proc = subprocess.run(
        [sys.executable, str(checkout / "benchmarks" / script), *args],
        cwd=checkout,
        env=env,
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        raise SystemExit(f"{checkout}: {script} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    got = rows(proc.stdout)
    if not got:
        raise SystemExit(f"{checkout}: {script} printed no row this script can read")
    return got


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", type=Path, required=True, help="the reference checkout (its root)")
    ap.add_argument("--b", type=Path, required=True, help="the checkout compared with it")
    ap.add_argument("--pairs", type=int, default=3, help="runs of each, alternating")
    ap.add_argument("script", help="a script of benchmarks/ (bench_episodes.py, ...)")
    ap.add_argument("args", nargs=argparse.REMAINDER, help="its arguments")
    ns = ap.parse_args()
    sides = {"A": ns.a.resolve(), "B": ns.b.resolve()}
    runs: dict[str, list[dict[str, tuple[str, float, float]]]] = {"A": [], "B": []}
    for i in range(ns.pairs):
        for side in ("A", "B") if i % 2 == 0 else ("B", "A"):
            runs[side].append(run(sides[side], ns.script, ns.args))
            print(f"pair {i + 1}: {side} done", file=sys.stderr, flush=True)
    keys = list(runs["A"][0])
    print(f"A = {sides['A']}\nB = {sides['B']}")
    print(f"{ns.script} {' '.join(ns.args)}, {ns.pairs} pairs")
    head = f"{'row':<16} {'result':>12} {'A CPU s':>9} {'B CPU s':>9} {'A / B':>7}"
    print(f"{head}   (each run's A / B)")
    worst = float("inf")
    coarse = []
    for key in keys:
        results = {r[key][0] for side in runs.values() for r in side if key in r}
        if len(results) != 1:
            raise SystemExit(f"{key}: the two checkouts disagree ({sorted(results)})")
        a = [r[key][2] for r in runs["A"]]
        b = [r[key][2] for r in runs["B"]]
        ratio = statistics.median(a) / statistics.median(b)
        worst = min(worst, ratio)
        if min(statistics.median(a), statistics.median(b)) < COARSE_S:
            coarse.append(key)
        each = " ".join(f"{x / y:.3f}" for x, y in zip(a, b, strict=True))
        print(
            f"{key:<16} {results.pop():>12} {statistics.median(a):>9.2f} "
            f"{statistics.median(b):>9.2f} {ratio:>7.3f}   ({each})"
        )
    print(f"smallest A / B: {worst:.3f}")
    if coarse:
        print(
            f"under {COARSE_S} s of CPU, where the scripts' 0.01 s steps are 5% or more of a "
            f"ratio: {', '.join(coarse)}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
