"""The map study's throughput, from the cost files its episode jobs write.

Each job of ``darepro study-episodes`` records the CPU time (user + system) of each map's
episodes, the CPU time it spent before the first (imports, loading the compiled kernels)
and the peak resident memory of its process (:mod:`darepro.cli.study_episodes`). Per
family, protocol and planner, :func:`cost_table` gives the episodes, the CPU seconds of an
episode (mean, and the largest map's per-episode mean), the jobs' startup, their peak
resident memory and address space, and the episodes per core-hour, startup included. These
are measurements of one run on one machine, so they are written beside the study's results
(``cost.csv``, ``cost.md``), not into the tables its report is written from.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from darepro.analysis.episodes import ResultFileError
from darepro.analysis.table_text import markdown
from darepro.study import Study, job_cost_path


def cost_table(study_dir: str | Path, study: Study) -> pd.DataFrame:
    """One row per (family, protocol, planner) of the study (module docstring)."""
    acc: dict[tuple[str, str, str], dict[str, list[float]]] = {}
    for j in study.episode_jobs():
        path = Path(study_dir) / job_cost_path(j.family, j.protocol_name, j.planner, j.chunk)
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ResultFileError(f"{path}: cannot read the job's cost ({exc})") from exc
        a = acc.setdefault(
            (j.family, j.protocol_name, j.planner),
            {
                "per_episode": [],
                "episodes": [],
                "job_cpu": [],
                "startup": [],
                "rss": [],
                "vm": [],
                "record": [],
            },
        )
        for m in doc["maps"].values():
            a["per_episode"].append(float(m["cpu_s"]) / int(m["episodes"]))
            a["episodes"].append(int(m["episodes"]))
        a["job_cpu"].append(float(doc["cpu_s"]))
        a["startup"].append(float(doc["startup"]["cpu_s"]))
        a["rss"].append(float(doc["peak_rss_mb"]))
        a["vm"].append(float(doc.get("peak_vm_mb", math.nan)))
        a["record"].append(float(bool(doc["record"])))
    rows = []
    for (family, protocol, planner), a in acc.items():
        n = sum(a["episodes"])
        cpu = sum(a["job_cpu"])
        per = [p * e for p, e in zip(a["per_episode"], a["episodes"], strict=True)]
        rows.append(
            {
                "family": family,
                "protocol": protocol,
                "planner": planner,
                "record": bool(max(a["record"])),
                "jobs": len(a["job_cpu"]),
                "episodes": n,
                "cpu_s_per_episode": sum(per) / n,
                "cpu_s_per_episode_max": max(a["per_episode"]),
                "startup_cpu_s": sum(a["startup"]) / len(a["startup"]),
                "job_cpu_s": cpu,
                "peak_rss_mb": max(a["rss"]),
                "peak_vm_mb": max(a["vm"]) if not any(map(math.isnan, a["vm"])) else math.nan,
                "episodes_per_core_hour": 3600.0 * n / cpu if cpu > 0 else math.nan,
            }
        )
    return pd.DataFrame(rows)


def full_design_core_hours(
    cost: pd.DataFrame, maps: int, starts: int, family: str | None = None
) -> float:
    """Core-hours of every (protocol, planner) of ``cost`` on ``maps`` maps x ``starts``.

    Per family (``family`` None: summed over the families of ``cost``), at each row's
    measured CPU seconds per episode, startup included (``job_cpu_s / episodes``).

    >>> c = pd.DataFrame({"family": ["a"], "episodes": [10], "job_cpu_s": [36.0]})
    >>> full_design_core_hours(c, maps=1000, starts=10)  # 3.6 s an episode, 10,000 episodes
    10.0
    """
    rows = cost if family is None else cost[cost["family"] == family]
    per = rows["job_cpu_s"] / rows["episodes"]
    return float(per.sum() * maps * starts / 3600.0)


def cost_markdown(cost: pd.DataFrame, study: Study) -> str:
    """Return the throughput table and the full design's cost as Markdown."""
    headers = [
        "family",
        "protocol",
        "planner",
        "recording",
        "episodes",
        "CPU s per episode",
        "largest map",
        "job startup CPU s",
        "peak RSS (MB)",
        "peak address space (MB)",
        "episodes per core-hour",
    ]
    body = [
        [
            str(r["family"]),
            str(r["protocol"]),
            str(r["planner"]),
            "on" if r["record"] else "off",
            str(int(r["episodes"])),
            f"{r['cpu_s_per_episode']:.2f}",
            f"{r['cpu_s_per_episode_max']:.2f}",
            f"{r['startup_cpu_s']:.2f}",
            f"{r['peak_rss_mb']:.0f}",
            f"{r['peak_vm_mb']:.0f}" if math.isfinite(r["peak_vm_mb"]) else "—",
            f"{r['episodes_per_core_hour']:.0f}",
        ]
        for r in cost.to_dict("records")
    ]
    total = float(cost["job_cpu_s"].sum()) / 3600.0
    full = full_design_core_hours(cost, 1000, 10)
    return (
        markdown(headers, body, text=4)
        + "\n\n"
        + f"This run: {int(cost['episodes'].sum())} episodes in {total:.2f} core-hours of "
        f"episode jobs. At these rates the full design (1,000 maps a family, 10 starts, "
        f"every planner and protocol above) would take {full:.0f} core-hours.\n"
    )
