"""darepro.check_planner: the planner contract as a public check, and darepro.run_episode."""

import dataclasses
import itertools
import subprocess
import sys

import numpy as np
import pytest

import darepro
from darepro.errors import ConfigError
from darepro.sim.planners import PlannerContractError


def test_a_builtin_planner_passes():
    darepro.check_planner("nf")


def _unreachable_frontier(ctx):
    """Goal: a frontier cell, but one the path does not reach (the path stops short)."""
    res = ctx.search_from_robot()
    goal = int(res.targets_found[-1])
    d = ctx.decision_to(res, goal, 0.0)
    if len(d.path) < 3:
        return d
    return dataclasses.replace(d, goal=tuple(int(v) for v in d.path[-2]))


def _not_a_frontier(ctx):
    """Goal: the robot's own neighbour cell, which is known free, not a frontier."""
    res = ctx.search_from_robot(stop_after=1)
    d = ctx.decision_to(res, int(res.targets_found[0]), 0.0)
    return dataclasses.replace(d, goal=tuple(int(v) for v in d.path[1]), path=d.path[:2])


def _jumps(ctx):
    """A path with a gap: every second cell dropped."""
    res = ctx.search_from_robot(stop_after=1)
    d = ctx.decision_to(res, int(res.targets_found[0]), 0.0)
    if len(d.path) < 4:
        return d
    return dataclasses.replace(d, path=np.concatenate([d.path[:1], d.path[2:]]))


def _through_unknown(ctx):
    """A straight path to a far frontier, ignoring walls and unknown space."""
    res = ctx.search_from_robot()
    goal = int(res.targets_found[-1])
    w = ctx.frame.shape[1]
    g = (goal // w, goal % w)
    r0, c0 = ctx.robot
    n = max(abs(g[0] - r0), abs(g[1] - c0))
    path = np.array(
        [(round(r0 + (g[0] - r0) * i / n), round(c0 + (g[1] - c0) * i / n)) for i in range(n + 1)]
    )
    return dataclasses.replace(ctx.decision_to(res, goal, 0.0), path=path.astype(np.int64))


_COUNTER = itertools.count()


def _random_choice(ctx):
    """Alternates between the nearest and the farthest frontier, call by call."""
    res = ctx.search_from_robot()
    found = res.targets_found
    goal = int(found[0] if next(_COUNTER) % 2 else found[-1])
    return ctx.decision_to(res, goal, 0.0)


def _gives_up(ctx):
    """Returns None at once."""
    return None


@pytest.mark.parametrize(
    ("fn", "match"),
    [
        (
            _not_a_frontier,
            r"_not_a_frontier' on \w+ at step \d+: goal \(\d+, \d+\) is not a frontier",
        ),
        (_unreachable_frontier, r"is not a frontier cell|path ends at"),
        (_jumps, r"path is not 8-connected"),
        (_through_unknown, r"path (leaves the known free cells|is not 8-connected)"),
        (_random_choice, r"not deterministic: the same state gave goals \(\d+, \d+\) and"),
        (_gives_up, r"returned None while frontier \(\d+, \d+\) is reachable"),
    ],
)
def test_contract_violations_are_rejected_with_a_clear_message(fn, match):
    with pytest.raises(PlannerContractError, match=match):
        darepro.check_planner(fn)


def test_check_planner_command(tmp_path):
    mod = tmp_path / "myplan.py"
    mod.write_text(
        "def wander(ctx):\n"
        "    res = ctx.search_from_robot()\n"
        "    if len(res.targets_found) == 0:\n"
        "        return None\n"
        "    import random\n"
        "    goal = int(random.choice(list(res.targets_found)))\n"
        "    return ctx.decision_to(res, goal, 0.0)\n"
    )
    env = {"PYTHONPATH": str(tmp_path)}
    cmd = [sys.executable, "-m", "darepro.cli", "check-planner"]
    ok = subprocess.run([*cmd, "nf"], capture_output=True, text=True)
    assert ok.returncode == 0 and "contract kept" in ok.stdout
    bad = subprocess.run(
        [*cmd, "myplan:wander"], capture_output=True, text=True, env={**_env(), **env}
    )
    assert bad.returncode == 2
    assert bad.stderr.startswith("darepro: error: planner 'myplan:wander' on ")
    assert "not deterministic" in bad.stderr and "Traceback" not in bad.stderr


def _env():
    import os

    return dict(os.environ)


def test_run_episode_api():
    res = darepro.run_episode("maps/maze.csv", "nf", start=0, seed=0)
    assert isinstance(res, darepro.EpisodeResult)
    assert res.termination == "no_reachable_frontier"
    with pytest.raises(ConfigError, match="start: 99 is out of range"):
        darepro.run_episode("maps/maze.csv", "nf", start=99)


def test_import_darepro_stays_light():
    code = "import sys, darepro; print('numba' in sys.modules, 'darepro.sim' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
