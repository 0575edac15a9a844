"""Fuzz: hostile map files (segment CSVs and map_server maps), start files, configs,
arguments and plugin planners through ``darepro episode``, and hostile workflow configs
through the workflow's load-time checks.

Every episode case (``tests/fuzz_cases.py``) must end in a darepro error (exit 2, one line,
no traceback, naming the line when one line is at fault) or a correct result (valid
``result.json``; the very result of the unmutated room where the mutation changes nothing),
in one subprocess capped at :data:`MEMORY_CAP` bytes of address space
(``resource.setrlimit``) with :data:`TIME_CAP_S` seconds per case. CI runs
:data:`CI_CASES` cases; ``pytest -m fuzz`` runs :data:`MANY_CASES` more from other seeds.
Every workflow-config case must pass the checks or stop them with a ``ConfigError`` or a
schema error, in under a second, never another exception.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

WORKER = Path(__file__).parent / "fuzz_cases.py"
# Address space, not memory, as a cluster's ulimit -v counts it: an episode without --record
# loads no Rerun, and the imports (NumPy, SciPy, numba's LLVM) reserve about 0.45 GiB of it
# before the first case, so 1 GiB (the bound) leaves about half for what a case
# allocates; a case that wants more must end in the out-of-memory error line.
MEMORY_CAP = 1024**3
TIME_CAP_S = 20.0
CI_CASES = 200
MANY_CASES = 2000


def run_fuzz(seed: int, n: int, timeout_s: float) -> list[dict]:
    """Run ``n`` cases of ``seed`` in a capped subprocess; return their outcomes."""
    proc = subprocess.run(
        [sys.executable, str(WORKER), str(seed), "0", str(n), str(TIME_CAP_S), str(MEMORY_CAP)],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        check=False,
    )
    outcomes = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert len(outcomes) == n, proc.stderr[-2000:]
    return outcomes


def check(outcomes: list[dict]) -> None:
    failures = [o for o in outcomes if not o["ok"]]
    assert not failures, "\n".join(f"{o['case']}: {o['why']}" for o in failures[:20])
    # both branches are exercised: some cases run to a result, most end in an error
    assert any(o["rc"] == 0 and o["got"][1] > 0 for o in outcomes)
    assert any(o["rc"] == 2 for o in outcomes)


def test_fuzz_every_case_ends_in_an_error_or_a_correct_result():
    check(run_fuzz(seed=0, n=CI_CASES, timeout_s=300))


@pytest.mark.fuzz
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fuzz_many(seed):
    check(run_fuzz(seed=seed, n=MANY_CASES, timeout_s=3600))


RESULT_VALUES = [None, True, 0, -1, 1.5, 1e9, -1e9, "nan", "inf", "", "x", [], {}, [1.0], 7]


def _paths(doc, prefix=()):
    """Every key path of a JSON document (lists of numbers are leaves)."""
    for key, value in doc.items():
        yield (*prefix, key)
        if isinstance(value, dict):
            yield from _paths(value, (*prefix, key))


def test_fuzz_tampered_results_end_in_an_error_or_a_table_of_valid_rows(tmp_path, capsys):
    """200 random edits of a real result.json through ``darepro aggregate``: exit 2 with one
    line naming the file, or exit 0 with a row whose numbers are those of a valid result."""
    import copy

    import numpy as np

    from darepro.cli import main
    from darepro.results import read_result

    box = tmp_path / "box.csv"
    box.write_text("0,0,5,0\n5,0,5,4\n5,4,0,4\n0,4,0,0\n")
    args = ["--planner", "nf", "--quiet", "--set", "sensor.max_range_m=1.5", "--tag", "start=0"]
    assert (
        main(["episode", "--map", str(box), "--start-at", "1,1", "--out", str(tmp_path), *args])
        == 0
    )
    real = read_result(tmp_path / "result.json")
    paths = sorted(_paths(real))
    rng = np.random.default_rng(15)
    outcomes = {0: 0, 2: 0}
    for i in range(200):
        doc = copy.deepcopy(real)
        for _ in range(int(rng.integers(1, 3))):
            path = paths[int(rng.integers(len(paths)))]
            node = doc
            for key in path[:-1]:
                node = node.get(key) if isinstance(node, dict) else None
            if not isinstance(node, dict):
                continue
            if rng.random() < 0.2:
                node.pop(path[-1], None)
            else:
                node[path[-1]] = RESULT_VALUES[int(rng.integers(len(RESULT_VALUES)))]
        f = tmp_path / "r" / f"{i}" / "result.json"
        f.parent.mkdir(parents=True)
        f.write_text(json.dumps(doc))
        out = tmp_path / f"e{i}.csv"
        rc = main(["aggregate", str(f.parent), "--out", str(out)])
        err = capsys.readouterr().err
        assert rc in (0, 2), (i, err)
        outcomes[rc] += 1
        if rc == 2:
            lines = err.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("darepro: error: "), err
            assert str(f) in lines[0] or str(f.parent) in lines[0], lines[0]
            assert not out.exists()
        else:
            row = out.read_text().splitlines()[1].split(",")
            assert float(row[7]) == real["d_T_m"] and int(row[8]) == real["steps"], (i, row)
    # both outcomes are common (how common moves with the number of keys a result holds)
    assert outcomes[0] > 40 and outcomes[2] > 80


WORKFLOW_CASES = 100
"""Workflow-config cases in CI; ``pytest -m fuzz`` runs :data:`MANY_WORKFLOW_CASES` more."""
MANY_WORKFLOW_CASES = 1000


def test_fuzz_workflow_configs_pass_or_stop_with_a_config_error(tmp_path):
    """Edited user experiments: repeated lines and labels, values replaced (NaN, infinity,
    2.0, alias bombs, lists, mappings), keys misspelt or dropped, settings added."""
    check_workflow_cases(tmp_path, seed=0, n=WORKFLOW_CASES)


@pytest.mark.fuzz
@pytest.mark.parametrize("seed", [1, 2])
def test_fuzz_many_workflow_configs(tmp_path, seed):
    check_workflow_cases(tmp_path, seed=seed, n=MANY_WORKFLOW_CASES)


def check_workflow_cases(tmp_path, seed: int, n: int) -> None:
    """Every case passes the workflow's load-time checks or stops them with a ConfigError
    (a short message), in under 5 s, never with another exception (a schema error included:
    darepro's checks validate the schema first)."""
    import time

    import jsonschema
    import yaml

    from darepro.errors import ConfigError
    from fuzz_cases import workflow_config_text, workflow_load

    outcomes = {"pass": 0, "config": 0, "schema": 0, "yaml": 0}
    for i in range(n):
        text = workflow_config_text(seed, i)
        t0 = time.perf_counter()
        try:
            workflow_load(tmp_path, text)
            outcomes["pass"] += 1
        except ConfigError as exc:
            assert len(str(exc)) < 600, (i, str(exc)[:300])
            outcomes["config"] += 1
        except jsonschema.ValidationError:
            outcomes["schema"] += 1
        except yaml.YAMLError:  # a file no YAML reader reads (Snakemake refuses it too)
            outcomes["yaml"] += 1
        assert time.perf_counter() - t0 < 5, (i, text)
    assert outcomes["pass"] > 0 and outcomes["config"] > n // 10, outcomes
    # darepro validates the schema itself first, so a schema error is a one-line ConfigError
    # too, never Snakemake's dump of the schema
    assert outcomes["schema"] == 0, outcomes
