"""Benchmark the map study's jobs: CPU time per episode and peak memory, by family and run.

Usage::

    python benchmarks/bench_study.py                               # 3 maps a family, start 0
    python benchmarks/bench_study.py --maps 4 --record both        # recording off and on
    python benchmarks/bench_study.py --families maze --runs paper:nf,da --maps 2

Generates ``--maps`` maps of each family with ``darepro study-maps`` (seeds from
``--first-seed``, as the study does), then runs one ``darepro study-episodes`` process per
(family, protocol, planner, recording) over those maps, exactly as a study job does, and
reads back its cost file (CPU time of each map's episodes) and the process's own rusage
(CPU time and peak resident memory, from ``os.wait4``). Prints one Markdown row per
(family, protocol, planner, recording): episodes, CPU seconds per episode (mean and max),
the CPU time the process spends before its first episode (imports, kernel cache), peak RSS,
peak address space (``VmPeak``; without a limit, so with recording on it counts the arenas
Rerun's allocator only reserves) and episodes per core-hour. CPU time, not wall time: on a
shared machine other processes inflate it much less. ``--json FILE`` keeps every row.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DAREPRO = [sys.executable, "-m", "darepro.cli"]


def _run(cmd: list[str]) -> tuple[float, float]:
    """Run ``cmd``; return its CPU time (user + system, s) and peak RSS (MB)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode() if proc.stderr else ""
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{err}")
    return usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0


def main() -> None:
    """Make the maps, run the jobs, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", default="office,cave,maze")
    ap.add_argument("--maps", type=int, default=3, help="maps per family")
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--starts", type=int, default=1, help="start locations per map")
    ap.add_argument(
        "--runs",
        nargs="+",
        default=["paper:nf,da,ig", "public_code:nf,da,ig"],
        metavar="PROTOCOL:PLANNERS",
    )
    ap.add_argument("--record", choices=("off", "on", "both"), default="off")
    ap.add_argument("--json", type=Path, help="also write every row to this file")
    args = ap.parse_args()
    records = {"off": [False], "on": [True], "both": [False, True]}[args.record]
    rows = []
    print(
        "| family | protocol | planner | record | episodes | CPU s/episode mean | max "
        "| startup CPU s | peak RSS (MB) | peak address space (MB) | episodes per core-hour |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="bench_study_") as tmp:
        for family in args.families.split(","):
            seeds = ",".join(str(args.first_seed + i) for i in range(args.maps))
            maps_dir = Path(tmp) / "maps" / family
            _run(
                [
                    *DAREPRO,
                    "study-maps",
                    "--family",
                    family,
                    "--generator",
                    family,
                    "--seeds",
                    seeds,
                    "--starts",
                    str(args.starts),
                    "--out-dir",
                    str(maps_dir),
                ]
            )
            maps = sorted(str(p) for p in maps_dir.glob("*.csv") if ".starts" not in p.name)
            for spec in args.runs:
                protocol, planners = spec.split(":")
                config = (
                    []
                    if protocol == "paper"
                    else ["--config", str(ROOT / "protocols" / f"{protocol}.yaml")]
                )
                for planner in planners.split(","):
                    for record in records:
                        out = Path(tmp) / "episodes" / family / protocol / planner / str(record)
                        cost_file = out / "cost.json"
                        cpu, rss = _run(
                            [
                                *DAREPRO,
                                "study-episodes",
                                "--maps",
                                *maps,
                                "--planner",
                                planner,
                                "--protocol",
                                protocol,
                                *config,
                                "--family",
                                family,
                                "--starts",
                                str(args.starts),
                                "--out-dir",
                                str(out),
                                "--cost",
                                str(cost_file),
                                *(["--record"] if record else []),
                            ]
                        )
                        cost = json.loads(cost_file.read_text())
                        per = [m["cpu_s"] / m["episodes"] for m in cost["maps"].values()]
                        n = sum(m["episodes"] for m in cost["maps"].values())
                        row = {
                            "family": family,
                            "protocol": protocol,
                            "planner": planner,
                            "record": record,
                            "episodes": n,
                            "cpu_s_mean": sum(per) / len(per),
                            "cpu_s_max": max(per),
                            "startup_cpu_s": cost["startup"]["cpu_s"],
                            "process_cpu_s": cpu,
                            "peak_rss_mb": rss,
                        }
                        rows.append(row)
                        print(
                            f"| {family} | {protocol} | {planner} | {'on' if record else 'off'}"
                            f" | {n} | {row['cpu_s_mean']:.2f} | {row['cpu_s_max']:.2f}"
                            f" | {row['startup_cpu_s']:.2f} | {rss:.0f} | {cost['peak_vm_mb']:.0f}"
                            f" | {3600.0 / row['cpu_s_mean']:.0f} |",
                            flush=True,
                        )
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
