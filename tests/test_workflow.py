"""The Snakemake workflow: it parses, lints, dry-runs locally and through SLURM."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]


def _run(args, cwd):
    return subprocess.run([*SNAKEMAKE, *args], cwd=cwd, capture_output=True, text=True)


def _episode_jobs(out):
    """{rule name: job count} of the episode rules in a ``--quiet rules`` dry-run table."""
    jobs = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0].startswith("episodes_") and parts[1].isdigit():
            jobs[parts[0]] = int(parts[1])
    return jobs


def test_dry_run_of_the_full_reproduction(tmp_path):
    """450 episodes, 5 per job: 45 (truth, prediction, planner, variant) x 2 chunks.

    The paper's experiments' 390 episodes and the baselines table's 60 (TSP and IG-sqrt in
    three environments).
    """
    proc = _run(["-n", "--cores", "2", "--quiet", "rules"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert _episode_jobs(proc.stdout + proc.stderr) == {"episodes_0-4": 45, "episodes_5-9": 45}


def test_one_episode_per_job_when_asked(tmp_path):
    args = ["-n", "--cores", "2", "--quiet", "rules", "--config", "episodes_per_job=1"]
    proc = _run(args, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert _episode_jobs(proc.stdout + proc.stderr) == {f"episodes_{k}": 45 for k in range(10)}


def test_lint_passes(tmp_path):
    proc = _run(["--lint"], tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_slurm_profile_dry_run(tmp_path):
    proc = _run(
        ["-n", "--profile", str(ROOT / "workflow/profiles/slurm"), "--quiet", "rules"], tmp_path
    )
    assert proc.returncode == 0, proc.stderr


def test_a_bad_config_is_rejected_when_the_workflow_loads(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("starts: 0\n")
    proc = _run(["-n", "--cores", "1", "--configfile", str(bad)], tmp_path)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert f"darepro: error: {bad}:1: config.starts: 0 is less than the minimum of 1" in out


def test_committed_results_do_not_stop_a_fresh_clone_from_running(fresh_clone):
    """With what git tracks under results/ in place, as in a fresh clone, every episode runs.

    Snakemake would otherwise take the committed tables and figures as up to date.
    """
    proc = _run(["-n", "--cores", "2", "--quiet", "rules"], fresh_clone)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout + proc.stderr
    assert _episode_jobs(out) == {"episodes_0-4": 45, "episodes_5-9": 45}
    for rule in ["aggregate_all", "table", "figure_fig5", "fig2", "report_md", "check"]:
        assert any(line.split()[:1] == [rule] for line in out.splitlines()), rule


def test_ablation_is_its_own_target(fresh_clone):
    """59 (planner, protocol) jobs of 10 starts each on the office; not part of `all`.

    Run with the committed results/ in place, as in a fresh clone: the committed ablation
    tables must not make Snakemake take the target as done.
    """
    from darepro.analysis.ablation import jobs

    proc = _run(["ablation", "-n", "--cores", "2", "--quiet", "rules"], fresh_clone)
    assert proc.returncode == 0, proc.stderr

    def counts(out):
        rows = (line.split() for line in out.splitlines())
        return {p[0]: int(p[1]) for p in rows if len(p) == 2 and p[1].isdigit()}

    abl = counts(proc.stdout + proc.stderr)
    assert abl.get("ablation_episodes") == len(jobs(["office"])) == 59
    assert abl.get("ablation_tables") == 1
    assert abl.get("ablation") == 1
    full = _run(["-n", "--cores", "2", "--quiet", "rules"], fresh_clone)
    assert "ablation_episodes" not in counts(full.stdout + full.stderr)
