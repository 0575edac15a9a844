"""The command line imports only what the command being run needs (see darepro.cli).

Import *times* are measured by benchmarks/bench_cli_imports.py; these tests check which
modules get imported, which does not depend on how busy the machine is.
"""

import argparse
import importlib
import json
import os
import subprocess
import sys

import pytest

from catalogue import CATALOGUE
from darepro.cli import COMMANDS, build_parser, command_of, main
from darepro.world.mapfile import write_segments

HEAVY = ["numpy", "numba", "scipy", "skimage", "shapely", "matplotlib", "pandas", "rerun"]


def _modules_after(argv, what=()):
    """Run ``darepro ARGV`` in a fresh interpreter; return the top-level modules it imported."""
    code = (
        "import sys, json\n"
        "from darepro.cli import main\n"
        "try:\n"
        f"    main({list(argv)!r})\n"
        "except SystemExit:\n"
        "    pass\n"
        f"for m in {list(what)!r}: __import__(m)\n"
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules} "
        "| {m for m in sys.modules if m.startswith('darepro')})))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(json.loads(proc.stdout.splitlines()[-1]))


@pytest.mark.parametrize(("name", "module", "help_text"), COMMANDS, ids=[c[0] for c in COMMANDS])
def test_every_entry_matches_its_module(name, module, help_text):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    importlib.import_module(module).register(sub)
    assert list(sub.choices) == [name]
    [action] = sub._choices_actions
    assert action.help == help_text
    assert sub.choices[name].get_default("func") is not None


def test_names_are_unique_and_all_listed_in_help(capsys):
    names = [c[0] for c in COMMANDS]
    assert len(set(names)) == len(names)
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name, _, help_text in COMMANDS:
        assert name in out
        assert help_text[:30] in " ".join(out.split())


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["map-info", "--help"]])
def test_quick_commands_import_no_heavy_package(argv):
    loaded = _modules_after(argv)
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
    assert not any(m.startswith("darepro.sim") or m.startswith("darepro.world") for m in loaded)


def test_a_command_imports_only_its_own_module():
    loaded = _modules_after(["map-info", "--help"])
    commands = {module for _, module, _ in COMMANDS}
    cli = {m for m in loaded if m in commands}
    assert cli == {"darepro.cli.map_info"}  # shared option helpers (map_options) may load


def test_full_parser_knows_every_command_in_full():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    # a placeholder has no func; every fully registered command has one
    assert all(p.get_default("func") is not None for p in sub.choices.values())


def test_command_of_finds_the_subcommand():
    assert command_of(["--version"]) is None
    assert command_of(["view", "--web", "x.rrd"]) == "view"
    assert command_of(["no-such-command"]) is None


def test_unknown_command_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["plannerz"])
    assert exc.value.code == 2
    assert "invalid choice: 'plannerz'" in capsys.readouterr().err


def test_episode_and_simulator_do_not_import_snakemake(tmp_path):
    walls, _ = CATALOGUE["l_room_with_door"]()
    room = tmp_path / "room.csv"
    write_segments(room, walls)
    argv = ["episode", "--map", str(room), "--out", str(tmp_path / "ep"), "--quiet"]
    argv += ["--record", str(tmp_path / "ep.rrd")]
    loaded = _modules_after(argv, what=["darepro.sim.episode", "darepro.recording"])
    assert (tmp_path / "ep" / "result.json").is_file()
    assert (tmp_path / "ep.rrd").is_file()
    assert "darepro.sim.episode" in loaded
    assert "snakemake" not in loaded


def test_map_options_default_min_obstacle_is_the_raster_modules():
    from darepro.cli.map_options import MIN_OBSTACLE_M2 as cli_default
    from darepro.world.raster import MIN_OBSTACLE_M2

    assert cli_default == MIN_OBSTACLE_M2


@pytest.mark.parametrize("extra", [[], ["--json"]])
def test_map_info_of_a_file_imports_no_simulator_numba_or_rerun(tmp_path, extra):
    walls, _ = CATALOGUE["l_room_with_door"]()
    path = tmp_path / "room.csv"
    write_segments(path, walls)
    loaded = _modules_after(["map-info", str(path), *extra])
    assert "darepro.world.mapinfo" in loaded  # it did describe the map
    assert not loaded & {"numba", "rerun", "matplotlib", "snakemake"}, sorted(loaded)
    assert not any(m.startswith("darepro.sim") for m in loaded)  # nor the planner registry


def test_a_closed_pipe_ends_the_command_quietly(tmp_path):
    walls, _ = CATALOGUE["l_room_with_door"]()
    path = tmp_path / "room.csv"
    write_segments(path, walls)
    read, write = os.pipe()
    os.close(read)  # `darepro map-info FILE | head -0`: nobody reads what it prints
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "darepro.cli", "map-info", str(path)],
            stdout=write,
            stderr=subprocess.PIPE,
            text=True,
            check=False,
        )
    finally:
        os.close(write)
    assert proc.returncode == 141
    assert proc.stderr == ""  # no traceback


@pytest.mark.parametrize(
    ("argv", "line"),
    [
        (["episode", "--map", "m.csv", "--seed", "nan", "--out", "o"],
         "darepro: error: episode: argument --seed: invalid int value: 'nan' (darepro episode "
         "--help lists the options)"),
        (["map-info"], "darepro: error: map-info: the following arguments are required: FILE "
         "(darepro map-info --help lists the options)"),
        ([], "darepro: error: the following arguments are required: COMMAND (darepro --help "
         "lists the commands)"),
    ],
)  # fmt: skip
def test_a_command_line_argparse_refuses_is_one_line_without_the_usage(capsys, argv, line):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert capsys.readouterr().err.splitlines() == [line]
