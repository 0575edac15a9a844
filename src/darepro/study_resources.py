"""What a map study job asks a cluster for: runtime and memory from measured peaks.

The ``resources`` section of the study config (``workflow/study.yaml``; docs/workflow.md,
"A cluster") holds, per protocol and planner, the CPU seconds of the slowest episode and the
peak resident memory of a job measured by ``benchmarks/bench_study.py`` (docs/benchmarks.md,
"The map study"), each with a ``default`` for a protocol or planner it does not list, and
two margins. The study's rules (``workflow/rules/study_chunks.smk``) ask for what these
functions return.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any


def per_episode(table: Mapping[str, Any], protocol: str, planner: str) -> float:
    """Return a resources table's figure for ``planner`` under ``protocol``, or its default.

    >>> per_episode({"paper": {"da": 7.5}, "default": {"default": 60}}, "paper", "da")
    7.5
    >>> per_episode({"paper": {"da": 7.5}, "default": {"default": 60}}, "paper", "tsp")
    60.0
    """
    value = table.get(protocol, {}).get(planner, table["default"]["default"])
    return float(value)


def episode_job_runtime(
    resources: Mapping[str, Any], protocol: str, planner: str, episodes: int
) -> int:
    """Return the runtime (minutes) of a job of ``episodes`` episodes: measured CPU, margin.

    ``runtime_margin x (startup_cpu_s + episodes x episode_cpu_s)``, rounded up.

    >>> res = {"episode_cpu_s": {"default": {"default": 10}}, "startup_cpu_s": 10,
    ...        "runtime_margin": 3}
    >>> episode_job_runtime(res, "paper", "nf", 20)  # 3 x 210 s
    11
    """
    per = per_episode(resources["episode_cpu_s"], protocol, planner)
    return minutes(resources["runtime_margin"] * (resources["startup_cpu_s"] + episodes * per))


def episode_job_memory(
    resources: Mapping[str, Any], protocol: str, planner: str, record: bool, episodes: int = 1
) -> int:
    """Return the memory (MB) of an episode job: the measured peak with its margin.

    The peak is the job's address space (which is at least its resident memory, so the
    request fits however the cluster counts memory); with recording on, each episode
    after the first adds ``record_mem_mb_per_episode`` (Rerun's streams of the episodes
    before it).

    >>> res = {"episode_mem_mb": {"default": {"default": 600}},
    ...        "record_mem_mb": {"default": {"default": 900}},
    ...        "record_mem_mb_per_episode": 20, "memory_margin": 1.25}
    >>> episode_job_memory(res, "paper", "da", False, 30)
    750
    >>> [episode_job_memory(res, "paper", "da", True, n) for n in (1, 11)]
    [1125, 1375]
    """
    if record:
        peak = per_episode(resources["record_mem_mb"], protocol, planner)
        peak += resources["record_mem_mb_per_episode"] * (episodes - 1)
    else:
        peak = per_episode(resources["episode_mem_mb"], protocol, planner)
    return math.ceil(resources["memory_margin"] * peak)


def minutes(seconds: float) -> int:
    """Return whole minutes, rounded up, at least one (a SLURM ``runtime``).

    >>> minutes(61.0), minutes(0.0)
    (2, 1)
    """
    return max(1, math.ceil(seconds / 60.0))
