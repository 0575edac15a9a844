import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
ROOT = Path(__file__).resolve().parents[1]


OPT_IN = ("fuzz", "memory", "slurm")
"""Markers of runs left out unless ``-m`` names them (slurm: root and Debian's slurm-wlm)."""


def pytest_collection_modifyitems(config, items):
    """Deselect the opt-in runs (:data:`OPT_IN`) unless ``-m`` asks for them."""
    asked = config.getoption("markexpr") or ""
    skip = [m for m in OPT_IN if m not in asked]
    keep = [i for i in items if not any(i.get_closest_marker(m) for m in skip)]
    dropped = [i for i in items if any(i.get_closest_marker(m) for m in skip)]
    if dropped:
        config.hook.pytest_deselected(items=dropped)
        items[:] = keep
    # Files with workflow runs or whole office episodes first (stable otherwise): under
    # ``-n auto --dist loadfile`` the longest files then start first and the others fill the
    # remaining workers, which keeps the suite's wall time near its longest file.
    heavy = {
        i.path for i in items if i.get_closest_marker("pipeline") or i.get_closest_marker("slow")
    }
    items.sort(key=lambda i: i.path not in heavy)


@pytest.fixture
def fresh_clone(tmp_path):
    """``tmp_path`` holding what git tracks under results/, as a fresh clone has it."""
    tracked = subprocess.run(
        ["git", "ls-files", "results"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    assert "results/REPORT.md" in tracked and "results/ABLATION.md" in tracked
    for name in tracked:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / name, tmp_path / name)
    return tmp_path
