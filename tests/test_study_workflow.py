"""The map study's smoke configuration end to end, locally and on a one-node SLURM cluster.

``workflow/study-smoke.yaml`` (three generated mazes and the folder family
maps/study-example, two starts, both protocols, recording on) runs once with ``--cores 2``
(the module fixture, about a minute); its outputs must be complete and its report written
from its tables. The SLURM test (marker ``slurm``, left out unless ``-m`` names it; .ci/run
does) starts munged, slurmctld and slurmd on this machine (tests/slurm_cluster.py), runs the
same configuration through ``--profile workflow/profiles/slurm`` with only the account and
the partition given, and requires the same outputs: every table, figure and report byte for
byte, every result.json equal but for its timings, every recording holding the same rows but
for the entities that hold wall-clock times.
"""

from __future__ import annotations

import filecmp
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from darepro.analysis import study as st
from darepro.analysis.study_report import study_markdown

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "workflow" / "study-smoke.yaml"
PROFILE = ROOT / "workflow" / "profiles" / "slurm"

pytestmark = pytest.mark.pipeline


def snakemake(work: Path, *args: str, env: dict[str, str] | None = None):
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(work)]
    cmd += ["study", "--configfile", str(SMOKE), "--config", "results=results", *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=work, env=env)


def workdir(path: Path) -> Path:
    """A working directory holding the smoke study's folder family, as a clone has it."""
    shutil.copytree(ROOT / "maps" / "study-example", path / "maps" / "study-example")
    return path


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    work = workdir(tmp_path_factory.mktemp("study_local"))
    t0 = time.monotonic()
    r = snakemake(work, "--cores", "2")
    assert r.returncode == 0, r.stderr[-4000:]
    return work, time.monotonic() - t0


def test_smoke_study_writes_every_output(local_run):
    work, _ = local_run
    d = work / "results" / "study"
    study, samples, seed = st.read_study_config(d / "design.yaml")
    assert [f.name for f in study.families] == ["maze", "lab"]
    assert study.record
    episodes = st.read_table(d / "tables" / "episodes.csv")
    assert list(episodes.columns[:4]) == ["family", "map", "protocol", "planner"]
    assert len(episodes) == study.episodes == 40
    assert episodes["finished"].all()
    # every episode recorded (recording is on in the smoke configuration)
    for k, row in episodes.iterrows():
        rrd = d / "episodes" / row["family"] / row["protocol"] / row["planner"] / row["map"]
        assert (rrd / f"s{row['start']}" / "recording.rrd").stat().st_size > 1000, k
    info = st.read_table(d / "tables" / "map_info.csv")
    assert sorted(info["map"]) == ["hall", "maze_0001", "maze_0002", "maze_0003", "ring"]
    for name in ("ratios", "connectivity"):
        assert (d / "figures" / f"{name}.png").stat().st_size > 10_000
    ratios = st.read_table(d / "tables" / "ratios.csv")
    conn = st.read_table(d / "tables" / "connectivity.csv")
    assert (d / "STUDY.md").read_text() == study_markdown(study, ratios, conn, samples, seed)
    cost = (d / "cost.md").read_text()
    assert "episodes per core-hour" in cost and "full design" in cost


def test_smoke_study_is_up_to_date_after_it_ran(local_run):
    work, _ = local_run
    r = snakemake(work, "-n", "--cores", "2")
    assert r.returncode == 0 and "Nothing to be done" in r.stdout + r.stderr


def test_profile_reads_account_and_partition_from_the_environment(tmp_path):
    work = workdir(tmp_path)
    env = {**os.environ, "SBATCH_ACCOUNT": "lab42", "SBATCH_PARTITION": "short"}
    r = snakemake(work, "-n", "--profile", str(PROFILE), env=env)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-3000:]
    jobs = re.findall(r"wildcards: run=(\S+)\n\s+resources: (.*)", out)
    assert len(jobs) == 14  # every episode job of the smoke study, in its group
    for _, resources in jobs:
        assert "slurm_account=lab42" in resources and "slurm_partition=short" in resources
    # each asks for the memory measured for its planner (recording on), not the default
    res = yaml.safe_load((ROOT / "workflow" / "study.yaml").read_text())["study"]["resources"]
    # 2 mazes x 2 starts in a job: 3 recorded episodes after the first
    peak = res["record_mem_mb"]["paper"]["ig"] + 3 * res["record_mem_mb_per_episode"]
    want = math.ceil(res["memory_margin"] * peak)
    assert f"mem_mb={want}," in dict(jobs)["paper/ig"]


TIMED = ("/metrics/planning_ms", "/meta/result")
"""The entities of a recording that hold wall-clock times (each plan's planning time; the
result document with its timings): left out of the comparison, as result.json's timings."""


def recording_digest(path: Path) -> dict[str, tuple[str, ...]]:
    """Each entity's rows of a recording, hashed: what it holds, not how it is stored.

    ``rerun rrd compare`` compares chunks, whose boundaries and order in the file follow
    the logging thread's timing, and finds NaN unequal to NaN (DA's candidates that the
    public code's search never scored). Here the chunks of an entity that hold the same
    components are joined in file order (in logging order), without row ids, the log-time
    timeline and the Arrow metadata (chunk ids, key order), and hashed as Arrow IPC bytes;
    an entity's digest is the sorted hashes of its component sets.
    """
    import pyarrow as pa
    from rerun.chunk import RrdReader

    rows: dict[tuple[str, bool, tuple[str, ...]], list[pa.Table]] = {}
    for chunk in RrdReader(str(path)).stream().to_chunks():
        if chunk.entity_path in TIMED:
            continue
        batch = chunk.to_record_batch()
        keep = [n for n in batch.schema.names if n not in ("rerun.controls.RowId", "log_time")]
        table = pa.table({n: batch.column(n) for n in keep})
        rows.setdefault((chunk.entity_path, chunk.is_static, tuple(sorted(keep))), []).append(table)
    digests: dict[str, list[str]] = {}
    for (entity, static, _), tables in rows.items():
        table = pa.concat_tables(tables).combine_chunks()
        sink = pa.BufferOutputStream()
        with pa.ipc.new_stream(sink, table.schema) as writer:
            writer.write_table(table)
        digest = hashlib.sha256(sink.getvalue().to_pybytes()).hexdigest()
        digests.setdefault(f"{entity} {'static' if static else 'temporal'}", []).append(digest)
    return {k: tuple(sorted(v)) for k, v in digests.items()}


def compare_runs(a: Path, b: Path) -> list[str]:
    """Every difference between two study directories, but timings, logs and job costs."""
    diffs = []
    files = sorted(p for p in a.rglob("*") if p.is_file())
    others = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    skip = ("logs", "jobs")
    mine = [p.relative_to(a) for p in files]
    for rel in sorted(set(mine) ^ set(others)):
        if rel.parts[0] not in skip:
            diffs.append(f"{rel}: only in one run")
    rrds = []
    for rel in mine:
        if rel.parts[0] in skip or rel.name.startswith("cost.") or rel not in set(others):
            continue
        pa, pb = a / rel, b / rel
        if rel.suffix == ".rrd":
            rrds.append((pa, pb))
        elif rel.name == "result.json":
            x, y = json.loads(pa.read_text()), json.loads(pb.read_text())
            x.pop("timings_s"), y.pop("timings_s")
            if x != y:
                diffs.append(f"{rel}: results differ")
        elif not filecmp.cmp(pa, pb, shallow=False):
            diffs.append(f"{rel}: bytes differ")
    for pa, pb in rrds:
        if recording_digest(pa) != recording_digest(pb):
            diffs.append(f"{pa.relative_to(a)}: recordings differ")
    return diffs


@pytest.mark.slurm
def test_smoke_study_on_a_one_node_slurm_cluster_equals_the_local_run(local_run, tmp_path):
    from slurm_cluster import one_node_cluster

    work = workdir(tmp_path / "work")
    with one_node_cluster(tmp_path / "cluster") as env:
        t0 = time.monotonic()
        r = snakemake(
            work,
            "--profile",
            str(PROFILE),
            "--default-resources",
            "slurm_account=local",
            "slurm_partition=debug",
            env=env,
        )
        wall = time.monotonic() - t0
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-4000:]
    assert "has been submitted with SLURM jobid" in out
    assert "Group job study" in out  # the study's episodes went out grouped
    diffs = compare_runs(local_run[0] / "results" / "study", work / "results" / "study")
    assert diffs == [], diffs
    print(f"smoke study: {wall:.0f} s on the one-node SLURM cluster, {local_run[1]:.0f} s locally")


def test_recording_digest_tells_two_episodes_apart_and_not_two_runs_of_one(local_run, tmp_path):
    """The comparison of recordings can fail: another start differs, a rerun does not."""
    work, _ = local_run
    d = work / "results" / "study" / "episodes" / "maze" / "public_code" / "da" / "maze_0001"
    out = tmp_path / "again"
    argv = [sys.executable, "-m", "darepro.cli", "study-episodes", "--maps"]
    argv += ["results/study/maps/maze/maze_0001.csv", "--planner", "da", "--protocol"]
    argv += ["public_code", "--config", str(ROOT / "protocols" / "public_code.yaml")]
    argv += ["--family", "maze", "--starts", "1", "--out-dir", str(out), "--record"]
    subprocess.run(argv, check=True, capture_output=True, cwd=work)
    out = out / "maze_0001" / "s0"
    again = recording_digest(out / "recording.rrd")
    assert again == recording_digest(d / "s0" / "recording.rrd")
    assert again != recording_digest(d / "s1" / "recording.rrd")
