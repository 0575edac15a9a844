"""``darepro study-episodes``: run one planner from every start of several maps, in one process.

For each map ``M`` of ``--maps``, runs ``darepro episode --map M --start 0,...,S-1`` in
this process (the numba kernels load once for the whole chunk) and writes
``OUT/NAME/sK/result.json`` (and ``recording.rrd`` with ``--record``), tagged with the
family, the map's name and the protocol. ``--cost FILE`` also writes the CPU time of each
map's episodes and the peak memory of the process, resident (``ru_maxrss``) and address
space (``VmPeak``), as JSON, from which the study's
throughput and its SLURM resources are measured (docs/benchmarks.md). Used by the study's
rules (workflow/rules/study.smk; darepro.study).
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from pathlib import Path

from darepro.errors import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``study-episodes`` subcommand."""
    p = sub.add_parser(
        "study-episodes",
        help="run one planner from every start of several maps, in one process "
        "(workflow/rules/study.smk)",
        description=(
            "Run darepro episode for each map of --maps, every start of --starts, one after "
            "another in this process; write OUT/NAME/sK/result.json."
        ),
    )
    p.add_argument("--maps", nargs="+", required=True, type=Path, metavar="MAP")
    p.add_argument("--planner", required=True, help="planner name (see 'darepro planners')")
    p.add_argument(
        "--protocol",
        dest="protocol_name",
        required=True,
        help="the protocol's name, stored in each result's tags (paper, public_code, ...)",
    )
    p.add_argument(
        "--config", type=Path, help="the protocol's episode config (none: the paper's defaults)"
    )
    p.add_argument("--family", required=True, help="the maps' family, stored in the tags")
    p.add_argument("--starts", required=True, type=int, help="start locations 0 .. N-1")
    p.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    p.add_argument("--out-dir", required=True, type=Path, help="OUT: NAME/sK/result.json")
    p.add_argument("--record", action="store_true", help="also write sK/recording.rrd")
    p.add_argument("--record-grid-every", type=int, default=16, metavar="K")
    p.add_argument("--cost", type=Path, metavar="FILE.json", help="write CPU time and memory")
    p.set_defaults(func=run)


def episode_argv(args: argparse.Namespace, map_file: Path) -> list[str]:
    """Return the ``darepro episode`` arguments of one map's episodes.

    >>> ns = argparse.Namespace(planner="da", protocol_name="paper", config=None, family="maze",
    ...     starts=2, seed=0, out_dir=Path("E"), record=False, record_grid_every=16)
    >>> " ".join(episode_argv(ns, Path("m/maze_0001.csv")))  # doctest: +NORMALIZE_WHITESPACE
    'episode --map m/maze_0001.csv --planner da --start 0,1 --seed 0
     --out E/maze_0001/s{start} --quiet --tag family=maze --tag map=maze_0001
     --tag protocol=paper --tag start={start}'
    """
    name = map_file.stem
    out = f"{args.out_dir}/{name}/s{{start}}"
    argv = ["episode", "--map", str(map_file), "--planner", args.planner]
    argv += ["--start", ",".join(str(k) for k in range(args.starts))]
    argv += ["--seed", str(args.seed), "--out", out, "--quiet"]
    if args.config is not None:
        argv += ["--config", str(args.config)]
    for key, value in (("family", args.family), ("map", name), ("protocol", args.protocol_name)):
        argv += ["--tag", f"{key}={value}"]
    argv += ["--tag", "start={start}"]
    if args.record:
        argv += ["--record", f"{out}/recording.rrd"]
        argv += ["--record-grid-every", str(args.record_grid_every)]
    return argv


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def _peak_vm_mb() -> float:
    """Return the process's peak address space (VmPeak), MB; NaN where /proc does not say."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmPeak:"):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        pass
    return float("nan")


def run(args: argparse.Namespace) -> int:
    """Run every map's episodes; write the cost file last."""
    from darepro.cli import build_parser
    from darepro.output_paths import Output, check_outputs
    from darepro.outputs import write_text_atomic

    if args.starts < 1:
        raise ConfigError(f"--starts: {args.starts}; expected at least 1")
    names = [m.stem for m in args.maps]
    if len(set(names)) != len(names):
        raise ConfigError(f"--maps: two maps share a name in {', '.join(names)}")
    if args.cost is not None:  # each episode checks its own outputs
        check_outputs([Output("--cost", args.cost)], args.maps)
    parser = build_parser("episode")
    startup = {"cpu_s": _cpu_s(), "peak_rss_mb": _peak_rss_mb(), "peak_vm_mb": _peak_vm_mb()}
    maps = {}
    for m in args.maps:
        episode = parser.parse_args(episode_argv(args, m))
        c0, t0 = _cpu_s(), time.perf_counter()
        episode.func(episode)
        maps[m.stem] = {
            "episodes": args.starts,
            "cpu_s": _cpu_s() - c0,
            "wall_s": time.perf_counter() - t0,
            "peak_rss_mb": _peak_rss_mb(),
            "peak_vm_mb": _peak_vm_mb(),
        }
    if args.cost is not None:
        doc = {
            "family": args.family,
            "protocol": args.protocol_name,
            "planner": args.planner,
            "record": bool(args.record),
            "startup": startup,
            "maps": maps,
            "cpu_s": _cpu_s(),
            "peak_rss_mb": _peak_rss_mb(),
            "peak_vm_mb": _peak_vm_mb(),
        }
        write_text_atomic(args.cost, json.dumps(doc, indent=1) + "\n", "--cost")
    return 0
