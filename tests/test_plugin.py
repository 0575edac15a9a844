"""A planner from outside the package, found through its entry point, end to end.

``tests/plugin`` is a distribution of one module (``darepro_farthest.py``) whose
``pyproject.toml`` declares the entry point ``farthest`` in the group ``darepro.planners``.
It is installed into a temporary site directory the way pip lays out an installed
distribution (the module beside a ``.dist-info`` with its ``entry_points.txt``), then,
with no edit under ``src/`` or ``workflow/``, it runs from the CLI, from a workflow config
that lists it, and appears in the baselines table and in Fig. 4.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "tests" / "plugin"


def install(site: Path) -> dict[str, str]:
    """Install the plugin into ``site``; return the environment that sees it."""
    meta = tomllib.loads((PLUGIN / "pyproject.toml").read_text())["project"]
    site.mkdir(parents=True, exist_ok=True)
    shutil.copy(PLUGIN / "darepro_farthest.py", site)
    info = site / f"{meta['name'].replace('-', '_')}-{meta['version']}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {meta['name']}\nVersion: {meta['version']}\n"
    )
    lines = []
    for group, eps in meta["entry-points"].items():
        lines.append(f"[{group}]")
        lines += [f"{k} = {v}" for k, v in eps.items()]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(site), env.get("PYTHONPATH")]))
    return env


def test_the_entry_point_planner_runs_from_the_cli_and_checks(tmp_path):
    env = install(tmp_path / "site")
    cli = [sys.executable, "-m", "darepro.cli"]
    listed = subprocess.run([*cli, "planners"], env=env, capture_output=True, text=True)
    assert "farthest" in listed.stdout
    ok = subprocess.run(
        [*cli, "check-planner", "farthest"], env=env, capture_output=True, text=True
    )
    assert ok.returncode == 0, ok.stderr
    out = tmp_path / "ep"
    run = subprocess.run(
        [*cli, "episode", "--map", "maps/maze.csv", "--planner", "farthest", "--start", "0"]
        + ["--max-steps", "200", "--out", str(out), "--quiet"],
        env=env,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    assert '"name": "farthest"' in (out / "result.json").read_text()


@pytest.mark.pipeline
def test_the_entry_point_planner_in_a_workflow_table_and_fig4(tmp_path):
    env = install(tmp_path / "site")
    results = tmp_path / "results"
    cfg = tmp_path / "plugin.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "results": str(results),
                "maps": {"maze": "maps/maze.csv"},
                "starts": 1,
                "record": {"enabled": False, "grid_every": 16},
                "table1": {"envs": ["maze"]},
                "fig4": {"env": "maze", "planners": ["nf", "farthest", "tsp"]},
                "baselines": {"envs": ["maze"], "planners": ["nf", "farthest", "tsp"]},
                "fig1": {"env": "maze", "lambdas": [0.0, 2.0]},
                "fig5": {"env": "maze", "c_p": [0, "inf"]},
                "table2": {"env": "maze", "clutter_seed": 0},
                "fig2": {"env": "maze", "start": 0, "step": 30},
                "stats": {"bootstrap_samples": 100, "bootstrap_seed": 0},
            }
        )
    )
    targets = [f"{results}/tables/baselines.md", f"{results}/figures/fig4_coverage.png"]
    run = subprocess.run(
        [sys.executable, "-m", "snakemake", *targets, "--cores", "2", "--configfile", str(cfg)],
        env=env,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    table = (results / "tables" / "baselines.md").read_text()
    assert "| Farthest " in table and "| TSP " in table and "| NF " in table
    csv = (results / "tables" / "baselines.csv").read_text()
    assert "farthest" in csv
    summary = (results / "summary" / "fig4.csv").read_text()
    assert "/farthest/base/s0/result.json" in summary
    assert (results / "figures" / "fig4_coverage.png").stat().st_size > 10_000
