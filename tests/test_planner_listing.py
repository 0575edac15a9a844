"""``darepro planners`` lists every planner without importing numba or SciPy.

The built-in planners are described from their source (``darepro.sim.planners._listing``):
these tests hold that description equal to the registered specs, and the listing free of
the kernels' imports.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from darepro.sim import planners
from darepro.sim.planners import _listing, get_planner, planner_infos


def test_darepro_planners_imports_no_numba_and_no_scipy():
    code = (
        "import sys\n"
        "from darepro.cli import main\n"
        "rc = main(['planners'])\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'numba', 'scipy'})\n"
        "print('HEAVY', heavy, rc)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.splitlines()[-1] == "HEAVY [] 0"
    first = {line.split()[0] for line in proc.stdout.splitlines() if not line[0].isspace()}
    assert {"nf", "da", "ig", "igsqrt", "tsp"} <= first
    assert "parameters: lambda_m=4.0, gain='naive', path_stride=1, gain_rays=360" in proc.stdout


@pytest.mark.parametrize(
    "module", _listing.builtin_modules(planners.__path__, planners._SHARED_MODULES)
)
def test_the_source_says_what_the_registered_spec_says(module):
    read = _listing._Module(f"{_listing.PACKAGE}.{module}").planners()
    assert read, f"no register_planner call found in {module}"
    for info in read:
        assert info == _listing.info_of_spec(get_planner(info.name))


def test_an_unreadable_module_is_imported_instead(monkeypatch):
    expected = {i.name: i for i in planner_infos()}

    def unreadable(name):
        raise _listing._Unreadable(name)

    monkeypatch.setattr(_listing._Module, "of", staticmethod(unreadable))
    monkeypatch.setattr(_listing, "sys", type("S", (), {"modules": {}}))  # nothing imported yet
    got = _listing.builtin_infos(planners.__path__, planners._SHARED_MODULES, planners._REGISTRY)
    assert got and all(expected[i.name] == i for i in got)


def test_the_reader_refuses_what_it_cannot_evaluate():
    m = _listing._Module(f"{_listing.PACKAGE}.nearest")
    import ast

    with pytest.raises(_listing._Unreadable):
        m.value(ast.parse("float('inf') + 1", mode="eval").body)
    with pytest.raises(_listing._Unreadable):
        m.value(ast.parse("no_such_name", mode="eval").body)
