"""One road from a configuration to an episode: the API and the command line agree.

``darepro.run_episode`` and ``darepro episode`` get the world, the start cell and the rules
from the same :class:`darepro.sim.setup.Setup`, so the same map, planner, start and
protocol give the same episode. (``run_episode`` once picked start cells without the
starts rule: under ``protocols/public_code.yaml`` its start 0 was another cell than the
command line's, and another d_T.)
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import darepro
from darepro.cli import main
from darepro.config import load_episode_config
from darepro.errors import ConfigError
from darepro.sim.setup import Setup, prepare

ROOT = Path(__file__).resolve().parents[1]
MAZE = ROOT / "maps" / "maze.csv"
PUBLIC = ROOT / "protocols" / "public_code.yaml"


@pytest.mark.parametrize("protocol", ["paper", "public"])
def test_run_episode_and_the_cli_give_the_same_start_and_d_T(protocol, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    config = None if protocol == "paper" else str(PUBLIC)
    res = darepro.run_episode(str(MAZE), "nf", start=0, config=config)
    args = ["episode", "--map", str(MAZE), "--planner", "nf", "--start", "0", "--quiet"]
    args += ["--out", str(tmp_path / "out")] + (["--config", config] if config else [])
    assert main(args) == 0
    doc = json.loads((tmp_path / "out" / "result.json").read_text())
    assert tuple(doc["start"]["cell"]) == tuple(int(v) for v in res.trajectory[0])
    assert doc["d_T_m"] == res.d_T_m
    assert res.termination == "no_reachable_frontier"
    if protocol == "public":  # the public code's start 1 (trace maze-nf-1)
        trace = json.loads(
            (ROOT / "tests/reference/public-code/maze-nf-1/summary.json").read_text()
        )
        assert tuple(doc["start"]["cell"]) == tuple(reversed(trace["start_cell"]))
        assert res.d_T_m == pytest.approx(trace["d_T_m"], rel=1e-9)


def test_the_starts_rule_picks_the_start_cells():
    paper, public = Setup(load_episode_config(None)), Setup(load_episode_config(PUBLIC))
    a = paper.start(paper.world(MAZE), MAZE, 0)
    b = public.start(public.world(MAZE), MAZE, 0)
    assert a[1] == b[1] == 0 and a[0] != b[0]
    assert prepare(load_episode_config(PUBLIC), MAZE, 0).start == b[0]


def test_a_start_out_of_range_or_outside_the_grid_is_refused():
    setup = Setup(load_episode_config(None))
    world = setup.world(MAZE)
    with pytest.raises(ConfigError, match=r"--start: 10 is out of range; expected 0 <= K < 10"):
        setup.start(world, MAZE, 10, "--start")
    with pytest.raises(ConfigError, match=r"start -99,0: outside the grid"):
        setup.start(world, MAZE, (-99.0, 0.0))


def test_rules_that_cannot_work_together_are_refused_before_any_map_is_read(tmp_path, capsys):
    cfg = load_episode_config(None, protocol={"unobservable": "never"})
    with pytest.raises(ConfigError, match=r"unobservable.*works only with protocol\.mapping"):
        Setup(cfg)
    assert main(["episode", "--map", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "o"),
                 "--set", 'protocol.unobservable="never"']) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert "works only with protocol.mapping" in err and "missing.csv" not in err
