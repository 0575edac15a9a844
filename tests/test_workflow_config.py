"""Workflow configs that could never run stop the workflow when it loads (issue 29).

The checks of :mod:`darepro.workflow_config` run in ``common.smk`` before Snakemake's own
``validate`` and in ``user.smk`` after it. Most probes here call them as the workflow does
(the merged config, the files it came from, the schemas), which takes milliseconds; a few
run ``snakemake -n`` of the default target end to end, and one runs a user-experiment
import whose map path holds a space and a ``;``.
"""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml

from darepro.errors import ConfigError
from darepro.workflow_config import check_workflow_config
from fuzz_cases import workflow_load

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
USER_SCHEMA = ROOT / "workflow" / "schemas" / "user.schema.yaml"
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]

USER = """\
user_experiment:
  name: demo
  maps:
    maze: {path: maze.csv}
    plan: {path: plan.png, resolution: 0.05, origin: [0, 0, 0], close_gaps_m: 0.05}
  planners:
    nf: {name: nf}
    da: {name: da}
    ig2: {name: ig, params: {lambda_m: 2.0}}
  baseline: nf
  starts: 2
  seed: 0
  settings: {max_steps: 200000}
stats: {bootstrap_samples: 1000, bootstrap_seed: 0}
"""

BOMB = (
    "[&a [x, x, x, x, x, x, x, x, x], "
    + ", ".join(f"&{chr(97 + k)} [" + ", ".join([f"*{chr(96 + k)}"] * 9) + "]" for k in range(1, 9))
    + "]"
)
"""A YAML value of nine levels of nine aliases (9**9 strings once expanded)."""


def merged(text: str) -> dict:
    """The config Snakemake builds: workflow/config.yaml with the file's keys merged on top."""
    config = yaml.safe_load((ROOT / "workflow" / "config.yaml").read_text())
    for key, value in (yaml.safe_load(text) or {}).items():
        if isinstance(value, dict) and isinstance(config.get(key), dict):
            config[key] = {**config[key], **value}
        else:
            config[key] = value
    return config


def load_as_the_workflow_does(tmp_path: Path, text: str) -> None:
    """Run the workflow's load-time checks on a config file; raise on the first failure."""
    workflow_load(tmp_path, text)


def test_the_example_user_experiment_passes(tmp_path):
    load_as_the_workflow_does(tmp_path, USER)


PROBES = {
    # repeated labels and keys: YAML and Snakemake keep the last silently
    "duplicate planner label": (
        ("    da: {name: da}\n", "    da: {name: da}\n    da: {name: ig}\n"),
        r"my\.yaml:\d+: key 'da' appears twice \(lines 8 and 9\)",
    ),
    "duplicate map label": (
        ("    maze: {path: maze.csv}\n", "    maze: {path: maze.csv}\n    maze: {path: x.csv}\n"),
        r"key 'maze' appears twice",
    ),
    "duplicate top-level key": (
        ("stats:", "seed: 1\nseed: 2\nstats:"),
        r"key 'seed' appears twice",
    ),
    # alias bombs, refused before anything walks them
    "bomb in settings": (
        ("{max_steps: 200000}", f"{{max_steps: {BOMB}}}"),
        r"user_experiment\.settings\.max_steps: expands to \d+ values \(a YAML alias bomb\?\)",
    ),
    "bomb in params": (
        ("{lambda_m: 2.0}", f"{{lambda_m: {BOMB}}}"),
        r"planners\.ig2\.params\.lambda_m: expands to",
    ),
    "bomb in name": (("nf: {name: nf}", f"nf: {{name: {BOMB}}}"), r"planners\.nf\.name: expands"),
    # settings and parameters, checked as darepro episode will use them
    "settings typo": (
        ("{max_steps: 200000}", "{max_stepz: 5}"),
        r"unknown key 'max_stepz' \(did you mean 'max_steps'\?\)",
    ),
    "settings out of range": (("{max_steps: 200000}", "{max_steps: -5}"), r"max_steps: -5"),
    "settings section typo": (
        ("{max_steps: 200000}", "{sensor.n_ray: 5}"),
        r"unknown key 'n_ray' \(did you mean 'n_rays'\?\)",
    ),
    "parameter value": (("{lambda_m: 2.0}", "{lambda_m: abc}"), r"lambda_m: expected a number"),
    "parameter typo": (
        ("{lambda_m: 2.0}", "{lambda_mm: 2}"),
        r"unknown key 'lambda_mm' \(did you mean 'lambda_m'\?\)",
    ),
    "parameters of a planner without": (
        ("da: {name: da}", "da: {name: da, params: {k: 1}}"),
        r"planner 'da' takes no parameters",
    ),
    "unknown planner": (("da: {name: da}", "da: {name: dq}"), r"unknown planner 'dq'"),
    # map entries
    "interior_at nan": (
        ("close_gaps_m: 0.05}", "close_gaps_m: 0.05, interior_at: [.nan, .nan]}"),
        r"user_experiment\.maps\.plan\.interior_at\[0\]: NaN; expected a number",
    ),
    "close_gaps_m huge": (
        ("close_gaps_m: 0.05", "close_gaps_m: 1.0e+6"),
        r"user_experiment\.maps\.plan: --close-gaps: 1000000\.0; expected a width from 0 to 10 m",
    ),
    "resolution inf": (
        ("resolution: 0.05", "resolution: .inf"),
        r"user_experiment\.maps\.plan\.resolution: inf; expected a finite number",
    ),
    "close_gaps_m YAML 1.1 string": (
        ("close_gaps_m: 0.05", "close_gaps_m: 1e6"),  # YAML 1.1: a string
        r"'1e6' is not of type 'number'",
    ),
    "resolution tiny": (
        ("resolution: 0.05", "resolution: 1.0e-9"),  # YAML 1.1 floats need the exponent's sign
        r"maps\.plan: --resolution: 1e-09; expected metres per pixel",
    ),
    "missing map file": (
        ("{path: maze.csv}", "{path: gone.csv}"),
        r"user_experiment\.maps\.maze\.path: 'gone\.csv' does not exist",
    ),
    # integers that JSON Schema takes for integers
    "seed 2.0": (
        ("  seed: 0\n", "  seed: 2.0\n"),
        r"user_experiment\.seed: 2\.0; expected an integer",
    ),
    "starts 2.0": (
        ("  starts: 2\n", "  starts: 2.0\n"),
        r"user_experiment\.starts: 2\.0; expected an",
    ),
    "paper starts 2.0": (
        ("stats:", "starts: 2.0\nstats:"),
        r"config\.starts: 2\.0; expected an integer",
    ),
    "paper seed nan": (("stats:", "seed: .nan\nstats:"), r"config\.seed: NaN; expected a number"),
    "paper lambda inf": (
        ("stats:", "lambda_default: .inf\nstats:"),
        r"config\.lambda_default: inf; expected a finite number",
    ),
    "paper fig1 lambda nan": (
        ("stats:", "fig1: {env: office, lambdas: [0.0, .nan]}\nstats:"),
        r"config\.fig1\.lambdas\[1\]: NaN",
    ),
    "bootstrap seed 0.5": (
        ("bootstrap_seed: 0}", "bootstrap_seed: 0.5}"),
        r"config\.stats\.bootstrap_seed: 0\.5; expected an integer",
    ),
}


@pytest.mark.parametrize("probe", sorted(PROBES))
def test_a_bad_workflow_config_stops_it_naming_the_key(tmp_path, probe):
    (old, new), words = PROBES[probe]
    assert old in USER, probe
    with pytest.raises((ConfigError, jsonschema.ValidationError), match=words):
        load_as_the_workflow_does(tmp_path, USER.replace(old, new, 1))


def test_floats_are_refused_only_where_the_schema_says_integer(tmp_path):
    load_as_the_workflow_does(tmp_path, USER.replace("max_steps: 200000", "max_steps: 2.0e+5"))
    text = USER.replace("lambda_m: 2.0}", "lambda_m: 2}").replace(
        "stats:", "lambda_default: 4\nstats:"
    )
    load_as_the_workflow_does(tmp_path, text)
    c_p = "fig5: {env: office, c_p: [0, 2.5, .inf]}\nstats:"  # an infinite c_p is a c_p
    load_as_the_workflow_does(tmp_path, USER.replace("stats:", c_p))


def test_the_checks_leave_the_config_as_it_was(tmp_path):
    config = merged(USER)
    before = copy.deepcopy(config)
    (tmp_path / "my.yaml").write_text(USER)
    check_workflow_config(config, [tmp_path / "my.yaml"], SCHEMA, USER_SCHEMA)
    assert config == before


def _dry_run(tmp_path: Path, text: str, *targets: str) -> subprocess.CompletedProcess:
    (tmp_path / "maze.csv").write_text("0,0,4,0\n4,0,4,3\n4,3,0,3\n0,3,0,0\n")
    f = tmp_path / "my.yaml"
    f.write_text(text)
    args = [*SNAKEMAKE, *targets, "-n", "--cores", "1", "--configfile", str(f)]
    return subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300)


PLAN_LINE = "    plan: {path: plan.png, resolution: 0.05, origin: [0, 0, 0], close_gaps_m: 0.05}\n"


def test_a_dry_run_of_the_default_target_stops_at_a_duplicate_label(tmp_path):
    text = USER.replace(PLAN_LINE, "")
    proc = _dry_run(tmp_path, text.replace("    da: {name: da}\n", "    da: {name: da}\n" * 2))
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "key 'da' appears twice (lines 7 and 8)" in out
    proc = _dry_run(tmp_path, text.replace("{path: maze.csv}", "{path: gone.csv}"))
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "'gone.csv' does not exist" in out


def test_an_alias_bomb_stops_a_dry_run_at_once(tmp_path):
    import time

    t0 = time.perf_counter()
    proc = _dry_run(tmp_path, USER.replace("{max_steps: 200000}", f"{{max_steps: {BOMB}}}"))
    assert time.perf_counter() - t0 < 60
    assert proc.returncode != 0 and "a YAML alias bomb?" in proc.stdout + proc.stderr


def test_user_experiment_paths_are_quoted_in_the_shell_lines(tmp_path):
    """A map whose path holds a space and a ``;``: the import job reads it, and nothing
    after the ``;`` runs as a command."""
    d = tmp_path / "my maps"
    d.mkdir()
    name = "maze; touch INJECTED.csv"
    (d / f"{name}.csv").write_bytes((ROOT / "maps" / "maze.csv").read_bytes())
    (d / f"{name}.yaml").touch()
    assert subprocess.run(
        [sys.executable, "-m", "darepro.cli", "export-map", str(ROOT / "maps" / "maze.csv"),
         "--resolution", "0.1", "--out", str(d / f"{name}.yaml")],
        capture_output=True, check=False,
    ).returncode == 0  # fmt: skip
    text = USER.replace("{path: maze.csv}", f'{{path: "my maps/{name}.yaml"}}')
    text = text.replace(PLAN_LINE, "")
    (tmp_path / "my.yaml").write_text(text)
    target = "results/user/demo/maps/maze.csv"
    proc = subprocess.run(
        [*SNAKEMAKE, target, "--cores", "1", "--configfile", str(tmp_path / "my.yaml")],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert (tmp_path / target).read_text().count("\n") > 100
    assert not list(tmp_path.rglob("INJECTED*"))


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("  starts: 2\n", "  startz: 2\n", "user_experiment: unknown key 'startz' (did you mean "
         "'starts'?)"),
        ("stats:", "episodes_per_jobb: 5\nstats:", "config: unknown key 'episodes_per_jobb' "
         "(did you mean 'episodes_per_job'?)"),
        ("    da: {name: da}\n", "    da: {name: da, parms: {k: 1}}\n",
         "user_experiment.planners.da: unknown key 'parms' (did you mean 'params'?)"),
        ("  starts: 2\n", "  starts: 0\n", "user_experiment.starts: 0 is less than the minimum"),
    ],
)  # fmt: skip
def test_a_misspelt_key_is_one_line_naming_its_file_line_and_nearest_key(tmp_path, old, new, words):
    text = USER.replace(PLAN_LINE, "").replace(old, new, 1)
    line = 1 + text.splitlines().index(new.splitlines()[0])
    proc = _dry_run(tmp_path, text, "user_all")
    out = (proc.stdout + proc.stderr).splitlines()
    assert proc.returncode != 0
    assert len(out) <= 3, out  # Snakemake's "Config file ... is extended ..." and ours
    error = f"darepro: error: {tmp_path / 'my.yaml'}:{line}: {words}"
    assert [o for o in out if o.startswith(error)], out
    assert not (tmp_path / "results").exists() and not (tmp_path / ".snakemake" / "log").exists()


def test_a_key_given_with_snakemake_config_is_named_so():
    with pytest.raises(ConfigError, match=r"^--config: config\.record: unknown key 'grid_evry' "):
        check_workflow_config(
            {**merged(""), "record": {"enabled": True, "grid_evry": 3}},
            [ROOT / "workflow" / "config.yaml"],
            SCHEMA,
            USER_SCHEMA,
        )


def test_every_property_of_the_workflow_schemas_is_described():
    """Each key of the workflow's configs says what it is (schemas/*.yaml ``description``)."""
    from darepro.config import load_yaml

    root = Path(__file__).resolve().parents[1] / "workflow" / "schemas"
    bare = []

    def walk(node, where):
        if not isinstance(node, dict):
            return
        for key, sub in (node.get("properties") or {}).items():
            if isinstance(sub, dict) and "description" not in sub and "$ref" not in sub:
                bare.append(f"{where}.{key}")
            walk(sub, f"{where}.{key}")
        for key in ("additionalProperties", "items"):
            if isinstance(node.get(key), dict):
                walk(node[key], f"{where}[]")
        for key, sub in (node.get("$defs") or {}).items():
            walk(sub, f"{where}.$defs.{key}")

    files = sorted(root.glob("*.yaml"))
    assert len(files) >= 2
    for f in files:
        walk(load_yaml(f), f.name)
    assert not bare, f"add a description to {bare}"


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("study:\n  maps_per_jbo: 5\n",
         "study: unknown key 'maps_per_jbo' (did you mean 'maps_per_job'?)"),
        ("study:\n  families:\n    office: {generatr: office, maps: 3}\n",
         "study.families.office: unknown key 'generatr' (did you mean 'generator'?)"),
        ("study:\n  families:\n    mylab: {path: plans, resolutoin: 0.05}\n",
         "study.families.mylab: unknown key 'resolutoin' (did you mean 'resolution'?)"),
        ("study:\n  families:\n    mylab: 5\n",
         "study.families.mylab: 5; expected null or a string or a mapping {generator, maps, "
         "first_seed} or a mapping {path, resolution,"),
        ("study:\n  runs:\n    paper:\n      nf: some\n",
         "study.runs.paper.nf: 'some'; expected null or an integer >= 1 or 'all'"),
        ("study:\n  starts: 2.0\n", "study.starts: 2.0; expected an integer"),
    ],
)  # fmt: skip
def test_a_mistake_in_a_study_config_is_one_line_naming_its_file_and_line(tmp_path, text, words):
    """The study's section is checked as the rest of the config is, before any job."""
    f = tmp_path / "my-study.yaml"
    f.write_text(text)
    line = len(text.splitlines())
    args = [*SNAKEMAKE, "study", "-n", "--cores", "1", "--configfile", str(f)]
    proc = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    out = (proc.stdout + proc.stderr).splitlines()
    assert proc.returncode != 0
    assert len(out) <= 3, out  # Snakemake's "Config file ... is extended ..." twice, and ours
    assert [o for o in out if o.startswith(f"darepro: error: {f}:{line}: {words}")], out
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("  settings: {max_steps: 200000}\n", "  settings: {max_stepz: 3}\n",
         "user_experiment.settings: unknown key 'max_stepz' (did you mean 'max_steps'?)"),
        ("  settings: {max_steps: 200000}\n", "  settings: {grid.cell_sizee_m: 0.2}\n",
         "user_experiment.settings.grid: unknown key 'cell_sizee_m' (did you mean "
         "'cell_size_m'?)"),
        ("  settings: {max_steps: 200000}\n", "  settings: {max_steps: -4}\n",
         "user_experiment.settings.max_steps: -4 is out of range"),
        ("{lambda_m: 2.0}", "{lambda_mm: 2.0}",
         "user_experiment.planners.ig2.params: unknown key 'lambda_mm' (did you mean "
         "'lambda_m'?)"),
    ],
)  # fmt: skip
def test_a_bad_setting_or_parameter_is_named_with_its_file_and_line(tmp_path, old, new, words):
    """Settings and parameters are checked as each job builds them; the one at fault is named
    where it was written, not as the planner label it broke."""
    text = USER.replace(PLAN_LINE, "")
    assert old in text
    text = text.replace(old, new, 1)
    line = 1 + next(i for i, t in enumerate(text.splitlines()) if new.strip() in t)
    proc = _dry_run(tmp_path, text, "user_all")
    out = (proc.stdout + proc.stderr).splitlines()
    assert proc.returncode != 0 and len(out) <= 3, out
    assert [
        o for o in out if o.startswith(f"darepro: error: {tmp_path / 'my.yaml'}:{line}: {words}")
    ], out


def _far_planner_file(folder: Path) -> None:
    """``folder/pl/far_planner.py``, which registers the planner name ``farthest``."""
    (folder / "pl").mkdir()
    (folder / "pl" / "far_planner.py").write_text(
        "from darepro.sim.planners import register_planner\n"
        "from darepro.sim.planners.nearest import nearest_frontier\n\n\n"
        "@register_planner('farthest')\n"
        "def farthest(ctx):\n"
        "    return nearest_frontier(ctx)\n"
    )


def test_a_name_a_planner_file_registers_must_be_given_with_the_file(tmp_path):
    """Each job is a process of its own: ``{name: farthest}`` would be unknown there, though
    an earlier entry loaded the file that registers it in the checking process."""
    _far_planner_file(tmp_path)
    entry = "    da: {name: da}\n"
    text = USER.replace(PLAN_LINE, "").replace(
        entry, entry + "    far: {name: pl/far_planner.py:farthest}\n    far2: {name: farthest}\n"
    )
    proc = _dry_run(tmp_path, text, "user_all")
    out = (proc.stdout + proc.stderr).splitlines()
    assert proc.returncode != 0 and len(out) <= 3, out
    start = f"darepro: error: {tmp_path / 'my.yaml'}:9: user_experiment.planners.far2.name"
    end = "expected 'pl/far_planner.py:farthest'"
    assert [o for o in out if o.startswith(start) and o.endswith(end)], out
    proc = _dry_run(
        tmp_path, text.replace("{name: farthest}", "{name: pl/far_planner.py:farthest}"), "user_all"
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]


def test_a_paper_workflow_planner_list_names_a_planner_file_s_name_with_the_file(tmp_path):
    """As for a user experiment: ``farthest`` alone would be unknown in its jobs."""
    _far_planner_file(tmp_path)
    text = "baselines:\n  envs: [maze]\n  planners: [nf, pl/far_planner.py:farthest, farthest]\n"
    proc = _dry_run(tmp_path, text)
    out = (proc.stdout + proc.stderr).splitlines()
    assert proc.returncode != 0 and len(out) <= 3, out
    assert out[-1] == (
        f"darepro: error: planner 'farthest' is registered by the planner file "
        f"{tmp_path / 'pl' / 'far_planner.py'}, which a job loads only when it is named; "
        "expected pl/far_planner.py:farthest in the planner lists"
    )
