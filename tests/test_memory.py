"""Episodes under a cluster's memory limit (``ulimit -v``, RLIMIT_AS).

An HPC scheduler limits a job's address space, not only its resident memory: every library
mapped in and every store reserved counts, touched or not. ``darepro episode`` without
``--record`` must not load Rerun and pyarrow (about 1.5 GB of address space), an episode of
the paper's maps must run under 1 GB, and under less than it needs the command must end
with one ``darepro: error:`` line that says memory ran out and which limit applies.
"""

from __future__ import annotations

import csv
import errno
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

from darepro import errors
from darepro.cli.episode import RECORD_DEFAULTS

ROOT = Path(__file__).resolve().parent.parent
EXPECTED = ROOT / "tests" / "expected" / "smoke_episodes.csv"
GB_KB = 1_000_000  # ulimit -v 1000000: the "1 GB"


def _limited(kb: int):
    def preexec() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (kb * 1024, kb * 1024))

    return preexec


def darepro_under(kb: int, *argv: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``darepro ARGV`` in a fresh interpreter whose address space is ``kb`` KB."""
    return subprocess.run(
        [sys.executable, "-m", "darepro.cli", *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=_limited(kb),
        cwd=ROOT,
        check=False,
    )


def expected_row(truth: str, planner: str, start: int) -> dict[str, str]:
    with EXPECTED.open() as f:
        for row in csv.DictReader(f):
            if (row["truth"], row["prediction"], row["planner"], row["start"]) == (
                truth,
                "same",
                planner,
                str(start),
            ) and row["c_p"] in ("", "inf"):
                return row
    raise LookupError((truth, planner, start))


def test_record_defaults_repeat_the_recording_config():
    from darepro.recording import RecordingConfig

    rc = RecordingConfig()
    assert {k: getattr(rc, k) for k in RECORD_DEFAULTS} == RECORD_DEFAULTS


def test_an_episode_without_record_loads_no_rerun_or_pyarrow(tmp_path):
    box = tmp_path / "box.csv"
    box.write_text("0,0,4,0\n4,0,4,3\n4,3,0,3\n0,3,0,0\n")
    argv = ["episode", "--map", str(box), "--start-at", "1,1", "--quiet"]
    argv += ["--set", "sensor.max_range_m=1.5", "--out", str(tmp_path / "out")]
    code = (
        "import sys, json\n"
        "from darepro.cli import main\n"
        f"rc = main({argv!r})\n"
        "print(json.dumps([rc, sorted({m.split('.')[0] for m in sys.modules})]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    rc, loaded = json.loads(proc.stdout.splitlines()[-1])
    assert rc == 0
    assert "numba" in loaded  # the episode ran its kernels
    assert not {"rerun", "rerun_bindings", "pyarrow"} & set(loaded)


def test_a_maze_nf_episode_runs_under_1_gb_and_gives_the_committed_result(tmp_path):
    proc = darepro_under(
        GB_KB, "episode", "--map", "maps/maze.csv", "--planner", "nf", "--start", "0",
        "--quiet", "--out", str(tmp_path / "out"),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    doc = json.loads((tmp_path / "out" / "result.json").read_text())
    want = expected_row("maze", "nf", 0)
    assert repr(doc["d_T_m"]) == want["d_T_m"] and str(doc["steps"]) == want["steps"]


@pytest.mark.parametrize("kb", [200_000, 390_000])
def test_under_400_mb_an_episode_fails_at_once_naming_the_limit(tmp_path, kb):
    t0 = time.perf_counter()
    proc = darepro_under(
        kb, "episode", "--map", "maps/maze.csv", "--planner", "nf", "--start", "0",
        "--quiet", "--out", str(tmp_path / "out"), timeout=60,
    )  # fmt: skip
    assert time.perf_counter() - t0 < 30
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("darepro: error: "), proc.stderr[-2000:]
    assert "memory" in lines[0] and f"ulimit -v {kb}" in lines[0] and "RLIMIT_AS" in lines[0]
    assert not (tmp_path / "out").exists()


def test_running_out_of_memory_during_an_episode_is_one_error_line(tmp_path):
    """Imports fit, the map's stores do not: a grid of 14 million cells (within the cell
    budget) needs several GB, and the allocation that fails is reported, not a traceback."""
    big = tmp_path / "big.csv"
    big.write_text("0,0,900,0\n900,0,900,900\n900,900,0,900\n0,900,0,0\n")
    proc = darepro_under(
        GB_KB, "episode", "--map", str(big), "--planner", "nf", "--start-at", "1,1",
        "--quiet", "--max-steps", "5", "--out", str(tmp_path / "out"), timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr[-2000:]
    assert lines[0].startswith("darepro: error: out of memory under the limit ulimit -v 1000000")
    assert not (tmp_path / "out").exists()


def test_memory_failures_are_recognised_only_as_such(monkeypatch):
    assert errors.memory_failure(ValueError("could not allocate")) is None
    assert errors.memory_failure(MemoryError()) is not None
    assert errors.memory_failure(OSError(errno.ENOMEM, "Cannot allocate memory")) is not None
    lib = ImportError("x.so: failed to map segment from shared object")
    monkeypatch.setattr(errors, "memory_limits", lambda: [])
    assert errors.memory_failure(lib) is None  # a broken install, not memory
    assert errors.too_little_memory() is None
    monkeypatch.setattr(errors, "memory_limits", lambda: [("ulimit -v 500", 500 * 1024)])
    oom = errors.memory_failure(lib)
    assert oom is not None and "ulimit -v 500" in str(oom) and "failed to map" in str(oom)
    assert errors.memory_failure(ImportError("No module named 'x'")) is None
    short = errors.too_little_memory()
    assert short is not None and "ulimit -v 500" in str(short)


@pytest.mark.memory
@pytest.mark.parametrize("planner", ["nf", "da", "ig"])
@pytest.mark.parametrize("truth", ["maze", "office", "cave"])
def test_every_paper_map_and_planner_runs_under_1_gb(tmp_path, truth, planner):
    proc = darepro_under(
        GB_KB, "episode", "--map", f"maps/{truth}.csv", "--planner", planner, "--start",
        "0", "--quiet", "--out", str(tmp_path / "out"), timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    doc = json.loads((tmp_path / "out" / "result.json").read_text())
    assert doc["explored"]
    if truth == "maze":
        assert repr(doc["d_T_m"]) == expected_row("maze", planner, 0)["d_T_m"]


@pytest.mark.memory
@pytest.mark.parametrize("planner", ["nf", "da", "ig"])
@pytest.mark.parametrize("truth", ["maze", "office", "cave"])
def test_every_paper_map_and_planner_records_under_1_gb(tmp_path, truth, planner):
    """With --record too (docs/workflow.md, Memory limits: darepro.address_space)."""
    out = tmp_path / "out"
    proc = darepro_under(
        GB_KB, "episode", "--map", f"maps/{truth}.csv", "--planner", planner, "--start",
        "0", "--quiet", "--out", str(out), "--record", str(out / "r.rrd"), timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert json.loads((out / "result.json").read_text())["explored"]
    assert (out / "r.rrd").stat().st_size > 0
