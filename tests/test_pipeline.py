"""The whole workflow on the smoke problem, end to end (about 3 minutes on 2 cores).

The pipeline is deterministic, so its numbers must equal the committed expected values
exactly (``tests/expected/smoke_episodes.csv``); the paper's claims that a 2-start maze can
show must hold; a run killed part way must finish without redoing finished jobs (each job
runs both smoke starts of one method); a second run must find nothing to do; the Snakemake
report must build.
Regenerate the expected file with ``python tests/test_pipeline.py --update`` after a change
that is meant to change results, and say why in the commit.
"""

from __future__ import annotations

import base64
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from darepro.analysis.episodes import EPISODE_COLUMNS

ROOT = Path(__file__).resolve().parents[1]
EXPECTED = ROOT / "tests" / "expected" / "smoke_episodes.csv"
# Every column of the episode table but the result path (it names the working directory)
# and "finished" (it follows from the termination).
COMPARED = [c for c in EPISODE_COLUMNS if c not in ("result", "finished")]
# Claims of the paper that the smoke problem (maze, 2 starts) shows. Not among them:
# da_improves_with_c_p (in the maze DA at c_p = 0 and 5 is longer than NF on these 2 starts).
SMOKE_CLAIMS = [
    "da_shorter_than_nf",
    "ig_longer_than_nf",
    "d_T_rises_with_lambda",
    "true_gain_worse_at_largest_lambda",
    "clutter_lengthens_every_method",
    "nf_frontier_exceeds_da",
]


def snakemake_cmd(workdir: Path, *args: str) -> list[str]:
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(workdir)]
    cmd += ["--configfile", str(ROOT / "workflow" / "smoke.yaml"), "--config", "results=results"]
    return [*cmd, *args]


def snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        snakemake_cmd(workdir, *args), capture_output=True, text=True, cwd=workdir
    )


def finished_results(work: Path) -> int:
    """Count the episodes whose job Snakemake has recorded as finished in ``work``.

    Snakemake keeps one metadata record per output file (``.snakemake/metadata/``, named by
    the path's URL-safe base64), marked ``incomplete`` until the job has finished.
    """
    n = 0
    meta = work / ".snakemake" / "metadata"
    for record in meta.iterdir() if meta.is_dir() else ():
        try:
            path = base64.urlsafe_b64decode(record.name).decode()
            doc = json.loads(record.read_text())
        except (ValueError, OSError):  # a record being written
            continue
        n += path.endswith("/result.json") and doc.get("incomplete") is False
    return n


def rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return [{k: r.get(k, "") for k in COMPARED} for r in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def smoke_run(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[Path, dict[Path, int], dict[Path, int]]:
    """Run the smoke DAG, kill it part way, and run it again to the end.

    Returns the working directory and the modification times of the episodes that had
    finished before the kill, before and after the second run.
    """
    work = tmp_path_factory.mktemp("smoke")
    first = subprocess.Popen(
        snakemake_cmd(work, "--cores", "2", "--quiet", "rules"),
        cwd=work,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 600
    # Kill once two jobs have finished by Snakemake's own record (a result file on disk is
    # not enough: its job may still be writing the recording, and the kill removes the
    # outputs of every job not yet recorded as finished).
    while finished_results(work) < 4:
        assert first.poll() is None, "the first run ended before it could be interrupted"
        assert time.monotonic() < deadline
        time.sleep(0.5)
    os.killpg(first.pid, signal.SIGTERM)
    first.wait(timeout=120)
    before = {p: p.stat().st_mtime_ns for p in work.glob("results/episodes/**/result.json")}
    proc = snakemake(work, "--cores", "2", "--quiet", "rules")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    after = {p: p.stat().st_mtime_ns for p in before}
    return work, before, after


@pytest.mark.pipeline
def test_a_killed_run_resumes_without_redoing_finished_episodes(smoke_run) -> None:
    """Jobs that had finished are kept; the interrupted ones left no partial output."""
    _, before, after = smoke_run
    assert len(before) >= 4
    # The smoke problem runs both of its starts in one job: a finished job left both.
    jobs = {p.parent.parent for p in before}
    assert {p.parent.parent / s / "result.json" for p in before for s in ("s0", "s1")} == set(
        before
    ), "a job interrupted by the kill left part of its episodes behind"
    assert len(jobs) >= 2
    assert after == before


@pytest.mark.pipeline
def test_smoke_numbers_equal_the_expected_values(smoke_run) -> None:
    got = rows(smoke_run[0] / "results" / "summary" / "episodes.csv")
    assert got == rows(EXPECTED)
    assert all(r["termination"] == "no_reachable_frontier" for r in got)


@pytest.mark.pipeline
def test_smoke_outputs_exist(smoke_run) -> None:
    res = smoke_run[0] / "results"
    for name in ["table1", "table2", "comparisons"]:
        for ext in ("csv", "md", "tex"):
            assert (res / "tables" / f"{name}.{ext}").stat().st_size > 0
    for name in ["fig1_lambda", "fig2_da_snapshot", "fig3_maps", "fig4_coverage", "fig5_cp"]:
        for ext in ("png", "pdf"):
            assert (res / "figures" / f"{name}.{ext}").stat().st_size > 1000
    assert rows(res / "tables" / "episodes.csv") == rows(res / "summary" / "episodes.csv")
    report = (res / "REPORT.md").read_text()
    assert "Table I" in report and "fig5_cp.png" in report
    recordings = list((res / "episodes").rglob("recording.rrd"))
    assert len(recordings) == len(rows(EXPECTED))


@pytest.mark.pipeline
def test_smoke_shows_the_claims_it_can(smoke_run) -> None:
    work = smoke_run[0]
    args = [sys.executable, "-m", "darepro.cli", "check", str(work / "results")]
    for name in SMOKE_CLAIMS:
        args += ["--claim", name]
    proc = subprocess.run(args, capture_output=True, text=True, cwd=work)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.count("PASS") == len(SMOKE_CLAIMS)


@pytest.mark.pipeline
def test_a_second_run_has_nothing_to_do(smoke_run) -> None:
    proc = snakemake(smoke_run[0], "-n", "--cores", "2")
    assert "Nothing to be done" in proc.stdout + proc.stderr


@pytest.mark.pipeline
def test_snakemake_report_builds(smoke_run) -> None:
    work = smoke_run[0]
    proc = snakemake(work, "--report", "report.html")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (work / "report.html").stat().st_size > 100_000


if __name__ == "__main__" and sys.argv[1:] == ["--update"]:
    work = Path("/tmp/darepro-smoke-update")
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    proc = snakemake(work, "--cores", "2", "--quiet", "rules")
    if proc.returncode:
        sys.exit(proc.stdout + proc.stderr)
    EXPECTED.parent.mkdir(parents=True, exist_ok=True)
    with open(work / "results" / "summary" / "episodes.csv", newline="") as src:
        data = [{k: r[k] for k in COMPARED} for r in csv.DictReader(src)]
    with open(EXPECTED, "w", newline="") as dst:
        w = csv.DictWriter(dst, COMPARED, lineterminator="\n")
        w.writeheader()
        w.writerows(data)
    print(f"wrote {EXPECTED} ({len(data)} episodes)")
