"""A planner from outside the package, found through its entry point, end to end.

``tests/plugin`` is a distribution of two modules, a planner each (``darepro_straight.py``,
and ``darepro_ranked.py`` with a parameter), whose ``pyproject.toml`` declares the entry
points ``straight`` and ``ranked`` in the group ``darepro.planners``.
It is installed into a temporary site directory the way pip lays out an installed
distribution (the module beside a ``.dist-info`` with its ``entry_points.txt``), then,
with no edit under ``src/`` or ``workflow/``, it runs from the CLI, from a workflow config
that lists it (``ranked``, with a parameter), and appears in the baselines table and in
Fig. 4.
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

from darepro.analysis.episodes import read_episodes
from darepro.analysis.experiments import Method, method_of
from darepro.experiments import PlannerEntry

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "tests" / "plugin"


def install(site: Path) -> dict[str, str]:
    """Install the plugin into ``site``; return the environment that sees it."""
    doc = tomllib.loads((PLUGIN / "pyproject.toml").read_text())
    meta = doc["project"]
    site.mkdir(parents=True, exist_ok=True)
    for module in doc["tool"]["setuptools"]["py-modules"]:
        shutil.copy(PLUGIN / f"{module}.py", site)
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
    assert "straight" in listed.stdout
    assert "ranked" in listed.stdout and "parameters: rank=1" in listed.stdout
    ok = subprocess.run(
        [*cli, "check-planner", "straight"], env=env, capture_output=True, text=True
    )
    assert ok.returncode == 0, ok.stderr
    out = tmp_path / "ep"
    run = subprocess.run(
        [*cli, "episode", "--map", "maps/maze.csv", "--planner", "straight", "--start", "0"]
        + ["--max-steps", "200", "--out", str(out), "--quiet"],
        env=env,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    assert '"name": "straight"' in (out / "result.json").read_text()


def test_two_settings_of_a_plugin_planner_are_two_rows_of_the_episode_table(tmp_path):
    # ``ranked`` (tests/plugin/darepro_ranked.py) has one parameter, ``rank``, that neither
    # the ``gain`` nor the ``lambda_m`` column holds: its spec's variant names it (rank1,
    # rank2), and so does the episode table's ``params`` column.
    env = install(tmp_path / "site")
    cli = [sys.executable, "-m", "darepro.cli"]
    for rank in (1, 2):
        run = subprocess.run(
            [*cli, "episode", "--map", "maps/maze.csv", "--planner", "ranked", "--start", "0"]
            + ["--set", f"planner.params.rank={rank}", "--max-steps", "150"]
            + ["--out", str(tmp_path / "eps" / f"r{rank}"), "--quiet"],
            env=env,
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        assert run.returncode == 0, run.stderr
    table = tmp_path / "episodes.csv"
    agg = subprocess.run(
        [*cli, "aggregate", str(tmp_path / "eps"), "--out", str(table)],
        env=env,
        capture_output=True,
        text=True,
    )
    assert agg.returncode == 0, agg.stderr
    frame = read_episodes(table)
    assert frame["planner"].tolist() == ["ranked", "ranked"]
    assert frame["params"].tolist() == ["rank1", "rank2"]
    assert frame["d_T_m"].iloc[0] != frame["d_T_m"].iloc[1]  # two different episodes
    assert "params" in table.read_text().splitlines()[0].split(",")
    for rank in (1, 2):
        m = Method("ranked", params=f"rank{rank}")
        assert frame[m.mask(frame)]["result"].str.contains(f"/r{rank}/").tolist() == [True]

    # the method of a config entry carries the same name, and so does its label
    tsp = method_of(PlannerEntry("tsp", {"solver": "christofides"}))
    assert (tsp.params, tsp.label) == ("christofides", "TSP (christofides)")
    assert method_of(PlannerEntry("tsp")).label == "TSP"  # the defaults go unsaid


def readme_example(section: str, language: str) -> str:
    """Return the first ``language`` code block of the planners page's ``section``."""
    text = (ROOT / "docs" / "planners.md").read_text(encoding="utf-8")
    body = text.split(f"\n## {section}\n", 1)[1]
    return body.split(f"```{language}\n", 1)[1].split("```", 1)[0]


def test_the_readme_example_planner_runs_as_written(tmp_path):
    # The "Add a planner" file of docs/planners.md, saved as my_planner.py, used as the
    # page says:
    # --planner my_planner:straight_line_frontier, check-planner, darepro.run_episode.
    source = readme_example("Add a planner", "python")
    assert len(source.splitlines()) <= 15
    (tmp_path / "my_planner.py").write_text(source)
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    cli = [sys.executable, "-m", "darepro.cli"]
    ref = "my_planner:straight_line_frontier"
    ok = subprocess.run([*cli, "check-planner", ref], env=env, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    out = tmp_path / "ep"
    run = subprocess.run(
        [*cli, "episode", "--map", "maps/maze.csv", "--planner", ref, "--start", "0"]
        + ["--max-steps", "150", "--out", str(out), "--quiet"],
        env=env,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr
    assert f'"name": "{ref}"' in (out / "result.json").read_text()
    # The page's run_episode line, on the maze and with a step budget (the office episode
    # it names would take minutes); importing the module registers the name "straight".
    call = readme_example("Add a planner", "python\nimport darepro").strip()
    assert call.startswith('res = darepro.run_episode("maps/office.csv", "straight"')
    call = call.replace("maps/office.csv", "maps/maze.csv").replace(
        "config=None", "config=darepro.EpisodeConfig(max_steps=150)"
    )
    code = f"import my_planner\nimport darepro\n{call}\nprint(res.steps, res.d_T_m > 0)"
    api = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=ROOT
    )
    assert api.returncode == 0, api.stderr
    assert api.stdout.split() == ["150", "True"]


def test_a_planner_file_is_named_by_its_path_from_any_directory(tmp_path):
    # The page's planner file, in a folder of its own; darepro is run from another folder,
    # without PYTHONPATH, naming the file by a relative and by an absolute path, by its
    # function and by the name it registers.
    (tmp_path / "lab" / "planners").mkdir(parents=True)
    planner = tmp_path / "lab" / "planners" / "my_planner.py"
    planner.write_text(readme_example("Add a planner", "python"))
    work = tmp_path / "lab" / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    cli = [sys.executable, "-m", "darepro.cli"]
    for ref in ("../planners/my_planner.py:straight_line_frontier", f"{planner}:straight"):
        ok = subprocess.run(
            [*cli, "check-planner", ref], env=env, capture_output=True, text=True, cwd=work
        )
        assert ok.returncode == 0, ok.stderr
        assert ok.stdout.startswith(f"planner {ref!r}: contract kept")
    ref = "../planners/my_planner.py:straight"
    run = subprocess.run(
        [*cli, "episode", "--map", str(ROOT / "maps/maze.csv"), "--planner", ref]
        + ["--max-steps", "150", "--out", "ep", "--quiet"],
        env=env,
        capture_output=True,
        text=True,
        cwd=work,
    )
    assert run.returncode == 0, run.stderr
    assert f'"name": "{ref}"' in (work / "ep" / "result.json").read_text()
    # a misspelt name is one line naming the file and what it has
    bad = subprocess.run(
        [*cli, "check-planner", "../planners/my_planner.py:straigt"],
        env=env,
        capture_output=True,
        text=True,
        cwd=work,
    )
    assert bad.returncode == 2 and len(bad.stderr.splitlines()) == 1
    assert "has no function straigt and registers no planner 'straigt'" in bad.stderr
    assert "did you mean 'straight'?" in bad.stderr
    missing = subprocess.run(
        [*cli, "check-planner", "nowhere/p.py:f"], env=env, capture_output=True, text=True
    )
    assert missing.returncode == 2 and "no file nowhere/p.py (relative to" in missing.stderr


def test_a_name_registered_in_a_planner_file_is_known_once_the_file_is_named(tmp_path, monkeypatch):
    from darepro.sim import planners
    from darepro.sim.planners import get_planner, planner_names

    # this process's registry, module path and modules are left as they were
    monkeypatch.setattr(planners, "_REGISTRY", dict(planners._REGISTRY))
    monkeypatch.setattr(sys, "path", list(sys.path))
    for module in ("far_lab_planner", "helpers_for_far"):
        monkeypatch.delitem(sys.modules, module, raising=False)
    (tmp_path / "helpers_for_far.py").write_text("STEP = -1\n")
    (tmp_path / "far_lab_planner.py").write_text(
        "from darepro.sim.planners import register_planner\n"
        "from helpers_for_far import STEP  # a module beside the file\n\n\n"
        '@register_planner("far-lab", uses_predictions=False)\n'
        "def farthest(ctx):\n"
        '    """The reachable frontier with the longest path."""\n'
        "    res = ctx.search_from_robot()\n"
        "    if len(res.targets_found) == 0:\n"
        "        return None\n"
        "    goal = int(res.targets_found[STEP])\n"
        "    return ctx.decision_to(res, goal, score=float(res.length(goal)))\n"
    )
    assert "far-lab" not in planner_names(entry_points=False)
    ref = f"{tmp_path}/far_lab_planner.py:far-lab"
    spec = get_planner(ref)
    assert spec.name == ref and spec.fn.__name__ == "farthest"
    assert get_planner("far-lab").fn is spec.fn  # the registered name, now that it is loaded
    assert get_planner(f"{tmp_path}/far_lab_planner.py:farthest").fn is spec.fn


@pytest.mark.pipeline
def test_the_entry_point_planner_in_a_workflow_table_and_fig4(tmp_path):
    env = install(tmp_path / "site")
    results = tmp_path / "results"
    # ``ranked`` with a parameter, the second-nearest frontier: it explores the maze in about
    # 4 s
    ranked = {"name": "ranked", "params": {"rank": 2}}
    cfg = tmp_path / "plugin.yaml"
    cfg.write_text(
        yaml.safe_dump(
            {
                "results": str(results),
                "maps": {"maze": "maps/maze.csv"},
                "starts": 1,
                "record": {"enabled": False, "grid_every": 16},
                "table1": {"envs": ["maze"]},
                "fig4": {"env": "maze", "planners": ["nf", ranked, "tsp"]},
                "baselines": {"envs": ["maze"], "planners": ["nf", ranked, "tsp"]},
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
    assert "| Ranked (rank2) " in table and "| TSP " in table and "| NF " in table
    csv = (results / "tables" / "baselines.csv").read_text()
    assert "ranked" in csv
    summary = (results / "summary" / "fig4.csv").read_text()
    assert "/ranked/rank2/s0/result.json" in summary
    assert (results / "figures" / "fig4_coverage.png").stat().st_size > 10_000
