"""A user's own experiment (workflow/rules/user.smk) and its analysis (issue 12)."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from darepro.analysis.stats import compare
from darepro.analysis.user_experiment import UserExperiment, user_table, user_table_markdown
from darepro.cli import main

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]
EXAMPLE = ROOT / "workflow" / "user-example.yaml"


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*SNAKEMAKE, *args], cwd=cwd, capture_output=True, text=True)


def test_table_pairs_by_start_and_uses_the_baseline() -> None:
    rows = []
    d = {"nf": [100.0, 110.0, 120.0], "da": [90.0, 105.0, 100.0]}
    for label, values in d.items():
        for k, v in enumerate(values):
            rows.append({"map": "m", "label": label, "start": k, "d_T_m": v, "finished": True})
    rows[-1]["finished"] = False  # da from start 2 did not finish: left out, and flagged
    exp = UserExperiment("x", ("m",), ("nf", "da"), "nf", 3, 500, 0)
    t = user_table(pd.DataFrame(rows), exp).set_index("planner")
    c = compare(np.array([-10.0, -5.0]), 500, 0)
    assert t.loc["da", "n"] == 2 and t.loc["da", "d_T_mean_m"] == pytest.approx(97.5)
    assert t.loc["da", "ratio_to_baseline"] == pytest.approx(97.5 / 110.0)
    assert t.loc["da", "delta_mean_m"] == pytest.approx(-7.5)
    assert (t.loc["da", "delta_ci_low_m"], t.loc["da", "wilcoxon_p"]) == (c.ci_low, c.p)
    assert "1 unfinished excluded" in t.loc["da", "note"]
    md = user_table_markdown(t.reset_index(), exp)
    assert "ratio to nf" in md
    # an interval from two paired starts is marked, and the note says what it is
    (da_row,) = [line for line in md.splitlines() if line.startswith("| m | da |")]
    assert f"[{c.ci_low:.1f}, {c.ci_high:.1f}] ‡" in da_row
    assert "‡ interval from fewer than 5 start locations (n = 2)" in md


def _user_config(tmp_path: Path, **changes: object) -> Path:
    doc = yaml.safe_load(EXAMPLE.read_text())
    doc["user_experiment"].update(changes)
    p = tmp_path / "my.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def test_a_bad_user_experiment_is_rejected_when_the_workflow_loads(tmp_path: Path) -> None:
    (tmp_path / "user-maps").mkdir()
    (tmp_path / "user-maps" / "maze.yaml").touch()  # the map must exist when it loads
    p = _user_config(tmp_path, planers={"nf": {"name": "nf"}})
    proc = _run(["-n", "user_all", "--configfile", str(p)], tmp_path)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "user_experiment: unknown key 'planers' (did you mean 'planners'?)" in out
    p = _user_config(tmp_path, planners={"x": {"name": "nearest"}})
    proc = _run(["-n", "user_all", "--configfile", str(p)], tmp_path)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "user_experiment.planners.x: unknown planner 'nearest'" in out


def test_the_paper_workflow_ignores_an_absent_user_experiment(tmp_path: Path) -> None:
    proc = _run(["-n", "user_all"], tmp_path)
    assert proc.returncode != 0 and "user_all" in proc.stdout + proc.stderr


@pytest.mark.pipeline
def test_the_readme_example_runs_from_a_fresh_directory(tmp_path: Path) -> None:
    """docs/experiment.md: export the maze, run user_all (6 maze episodes)."""
    assert (
        main(
            [
                "export-map",
                str(ROOT / "maps" / "maze.csv"),
                "--resolution",
                "0.05",
                "--out",
                str(tmp_path / "user-maps" / "maze.yaml"),
            ]
        )
        == 0
    )
    proc = _run(["--cores", "2", "user_all", "--configfile", str(EXAMPLE)], tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = tmp_path / "results" / "user" / "maze_demo"
    with (out / "table.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert [r["planner"] for r in table] == ["nf", "da", "ig2"]
    assert all(r["n"] == "2" for r in table)
    assert table[0]["ratio_to_baseline"] == "1.0" and table[1]["wilcoxon_p"] != ""
    report = (out / "REPORT.md").read_text()
    assert "## User experiment: maze_demo" in report and "curves_maze.png" in report
    assert (out / "curves_maze.png").stat().st_size > 10_000
    assert not (tmp_path / "results" / "episodes").exists()  # the paper's episodes: none ran
