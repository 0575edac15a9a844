"""A lab's experiment in a folder of its own (``darepro init-experiment``), outside darepro.

The folder holds the lab's config, maps, planner files and results; ``snakemake`` runs in it
with darepro's workflow included, and nothing of the lab is written into the repository.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from darepro.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _snakemake(folder: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_init_experiment_writes_a_folder_that_runs_darepro_s_workflow(tmp_path, capsys):
    lab = tmp_path / "My Lab"  # a space in the path, outside the repository
    assert main(["init-experiment", str(lab), "--starts", "2"]) == 0
    out = capsys.readouterr().out
    assert f"next: cd {lab} && snakemake --cores 2" in out
    doc = yaml.safe_load((lab / "config.yaml").read_text())
    ux = doc["user_experiment"]
    assert ux["name"] == "my_lab" and ux["starts"] == 2
    assert ux["maps"] == {"maze": {"path": "maps/maze.csv"}}
    assert ux["planners"]["straight"] == {"name": "planners/straight.py:straight"}
    assert (lab / "maps" / "maze.starts.csv").is_file()
    assert str(ROOT / "Snakefile") in (lab / "Snakefile").read_text()
    dry = _snakemake(lab, "-n", "--cores", "1")
    assert dry.returncode == 0, dry.stdout[-2000:] + dry.stderr[-2000:]
    for rule in ("user_import_map", "user_episodes", "user_report", "lab"):
        assert rule in dry.stdout
    # nothing is overwritten
    assert main(["init-experiment", str(lab)]) == 2
    assert "Snakefile exists; expected a folder without" in capsys.readouterr().err


def test_init_experiment_refuses_what_could_not_run(tmp_path, capsys):
    assert main(["init-experiment", str(tmp_path / "a"), "--starts", "11"]) == 2
    assert "--starts: 11; expected 1 to 10" in capsys.readouterr().err
    assert main(["init-experiment", str(tmp_path / "b"), "--planner", "nearst"]) == 2
    assert "unknown planner 'nearst'" in capsys.readouterr().err
    assert main(["init-experiment", str(tmp_path / "c"), "--planner", "p/x.py:f"]) == 2
    assert "no file" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "config.yaml").write_text("x: 1\n")
    assert main(["init-experiment", str(tmp_path / "d")]) == 2
    assert "config.yaml exists; expected a folder without" in capsys.readouterr().err
    assert (tmp_path / "d" / "config.yaml").read_text() == "x: 1\n"


def test_maps_named_on_the_command_line_are_referenced_from_the_folder(tmp_path):
    (tmp_path / "maps").mkdir()
    plan = tmp_path / "maps" / "Floor 2.csv"
    plan.write_bytes((ROOT / "maps" / "maze.csv").read_bytes())
    lab = tmp_path / "lab"
    assert main(["init-experiment", str(lab), "--map", str(plan), "--planner", "nf"]) == 0
    ux = yaml.safe_load((lab / "config.yaml").read_text())["user_experiment"]
    assert ux["maps"] == {"floor_2": {"path": "../maps/Floor 2.csv"}}
    assert ux["planners"] == {"nf": {"name": "nf"}}
    assert not (lab / "maps").exists() and not (lab / "planners").exists()


def test_a_planner_file_is_found_from_here_or_from_the_folder(tmp_path, monkeypatch, capsys):
    """``--planner`` paths read as ``--map`` paths do, from the working directory, and are
    written relative to the folder; a file already in the folder is found there too."""
    monkeypatch.chdir(tmp_path)
    Path("mine").mkdir()
    Path("mine/far.py").write_text("def far(ctx):\n    return None\n")
    assert main(["init-experiment", "lab", "--map", "mine/../m.csv", "--planner", "nf"]) == 2
    assert f"--map: 'mine/../m.csv': no such file (relative to {tmp_path})" in (
        capsys.readouterr().err
    )
    assert main(["init-experiment", "lab", "--planner", "mine/far.py:far"]) == 0
    ux = yaml.safe_load(Path("lab/config.yaml").read_text())["user_experiment"]
    assert ux["planners"]["far"] == {"name": "../mine/far.py:far"}
    Path("lab2/planners").mkdir(parents=True)
    Path("lab2/planners/near.py").write_text("def near(ctx):\n    return None\n")
    assert main(["init-experiment", "lab2", "--planner", "planners/near.py:near"]) == 0
    ux = yaml.safe_load(Path("lab2/config.yaml").read_text())["user_experiment"]
    assert ux["planners"]["near"] == {"name": "planners/near.py:near"}


@pytest.mark.pipeline
def test_a_lab_folder_runs_its_own_maps_and_planner_file_into_its_own_results(tmp_path):
    lab = tmp_path / "lab"
    assert main(["init-experiment", str(lab), "--starts", "1", "--name", "demo"]) == 0
    run = _snakemake(lab, "--cores", "2")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    table = (lab / "results" / "user" / "demo" / "table.md").read_text()
    for label in ("nf", "da", "straight"):  # straight: the folder's own planner file
        assert f"| maze | {label} | 1/1 |" in table
    assert "‡ interval from fewer than 5 start locations (n = 1)" in table
    assert not (ROOT / "results" / "user" / "demo").exists()
