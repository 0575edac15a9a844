"""Fuzz: hostile map files, start files, configs and arguments through ``darepro episode``.

Every case (``tests/fuzz_cases.py``) must end in a darepro error (exit 2, one line, no
traceback, naming the line when one line is at fault) or a correct result (valid
``result.json``; the very result of the unmutated room where the mutation changes nothing),
in one subprocess capped at :data:`MEMORY_CAP` bytes of address space
(``resource.setrlimit``) with :data:`TIME_CAP_S` seconds per case. CI runs
:data:`CI_CASES` cases; ``pytest -m fuzz`` runs :data:`MANY_CASES` more from other seeds.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

WORKER = Path(__file__).parent / "fuzz_cases.py"
MEMORY_CAP = 2 * 1024**3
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
