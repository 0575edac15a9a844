"""The committed results check on a fresh clone as they did when the workflow wrote them.

A fresh clone has what git tracks under results/ and none of the run's result files or
summary/: ``darepro check results`` must then print, claim by claim, the verdicts and
numbers of the committed ``results/check.md``, and never a Python exception.
"""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROW = re.compile(r"^\| `(?P<name>\w+)` \|.*\| (?P<verdict>[A-Za-z ]+) \| (?P<numbers>[^|]*) \|$")


def _committed_verdicts():
    out = {}
    for line in (ROOT / "results" / "check.md").read_text(encoding="utf-8").splitlines():
        m = ROW.match(line)
        if m:
            out[m["name"]] = (m["verdict"].strip().upper(), m["numbers"].strip())
    return out


def test_check_on_a_fresh_clone_agrees_with_the_committed_check(fresh_clone):
    results = fresh_clone / "results"
    config = ROOT / "workflow" / "config.yaml"
    proc = subprocess.run(
        [sys.executable, "-m", "darepro.cli", "check", str(results), "--config", str(config)],
        capture_output=True,
        text=True,
        cwd=fresh_clone,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Error(" not in proc.stdout and "Traceback" not in proc.stdout + proc.stderr
    got = {}
    for line in proc.stdout.splitlines():
        parts = line.split(maxsplit=2)
        if len(parts) == 3 and parts[1] in ("PASS", "FAIL", "DIFFERS", "SKIP"):
            got[parts[0]] = (parts[1], parts[2])
        elif len(parts) == 3 and parts[1] in ("yes", "no"):
            got[parts[0]] = (parts[1].upper(), parts[2])
    want = _committed_verdicts()
    assert set(want) == set(got)
    assert got == want
    assert all(verdict != "SKIP" for verdict, _ in got.values())
