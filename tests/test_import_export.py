"""Import and export round-trip (issue 29): origins said, starts checked, shortest floats."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from darepro.cli import main
from darepro.world import load_world
from darepro.world.mapfile import read_segments
from darepro.world.raster import decimal_places
from darepro.world.starts import read_starts

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def exported(tmp_path, capsys):
    """maps/maze.csv exported at 0.05 m: maze.yaml (origin -0.5, -0.5), maze.pgm and starts."""
    assert main(["export-map", str(ROOT / "maps/maze.csv"), "--resolution", "0.05",
                 "--out", str(tmp_path / "maze.yaml")]) == 0  # fmt: skip
    capsys.readouterr()
    return tmp_path


def test_export_writes_the_yaml_with_a_short_origin(exported):
    doc = yaml.safe_load((exported / "maze.yaml").read_text())
    assert doc["origin"] == [-0.5, -0.5, 0.0] and doc["image"] == "maze.pgm"
    assert "-0.5" in (exported / "maze.yaml").read_text()
    assert (exported / "maze.starts.csv").read_bytes() == (
        ROOT / "maps/maze.starts.csv"
    ).read_bytes()


@pytest.mark.parametrize(("out", "image"), [("plan.pgm", "plan.pgm"), ("plan.png", "plan.png")])
def test_export_accepts_the_image_as_out_and_writes_the_yaml_beside_it(tmp_path, out, image):
    assert main(["export-map", str(ROOT / "maps/office.csv"), "--resolution", "0.1",
                 "--out", str(tmp_path / out)]) == 0  # fmt: skip
    doc = yaml.safe_load((tmp_path / "plan.yaml").read_text())
    assert doc["image"] == image and (tmp_path / image).exists()
    assert (tmp_path / "plan.starts.csv").exists()
    world = load_world(tmp_path / "plan.yaml")
    read_starts(tmp_path / "plan.starts.csv", world)  # the starts fit the exported map


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--out", "x.txt"], "expected a .yaml file, or the image (.pgm or .png)"),
        (["--out", "x.pgm", "--png"], "is a PGM image, which contradicts --png"),
        (["--out", "x.yaml", "--resolution", "0.0001"], "expected metres per pixel from 0.001"),
        (["--out", "x.yaml", "--resolution", "nan"], "expected metres per pixel from 0.001"),
    ],
)
def test_export_refuses_bad_outputs_and_resolutions(tmp_path, argv, words, capsys):
    full = ["export-map", str(ROOT / "maps/maze.csv"), "--resolution", "0.05", *argv]
    full = [str(tmp_path / a) if a.startswith("x.") else a for a in full]
    assert main(full) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_a_bare_image_import_says_its_origin_and_checks_the_starts(exported, capsys):
    """maze.pgm without --origin lands 0.5 m off the starts made for it: the import says
    which origin it assumed, names the start that no longer fits and the origin the YAML
    beside it has, and writes nothing; with that origin it succeeds and copies the starts."""
    pgm, out = exported / "maze.pgm", exported / "re.csv"
    assert main(["import-map", str(pgm), "--resolution", "0.05", "--out", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert re.search(r"start \d+ \(.*maze\.starts\.csv:\d+\)", line)
    assert "origin 0,0,0 was assumed" in line and "--origin=-0.5,-0.5,0.0" in line
    assert "--new-starts" in line and not out.exists()
    argv = ["import-map", str(pgm), "--resolution", "0.05", "--out", str(out)]
    assert main([*argv, "--origin=-0.5,-0.5,0.0"]) == 0
    io = capsys.readouterr()
    assert "start locations checked and copied" in io.out and io.err == ""
    via_yaml = exported / "via.csv"
    assert main(["import-map", str(exported / "maze.yaml"), "--out", str(via_yaml)]) == 0
    assert out.read_text() == via_yaml.read_text()
    assert (exported / "re.starts.csv").read_bytes() == (exported / "maze.starts.csv").read_bytes()


def test_a_bare_image_import_notes_the_origin_it_assumed(exported, capsys):
    pgm = exported / "maze.pgm"
    out = exported / "new.csv"
    argv = ["import-map", str(pgm), "--resolution", "0.05", "--out", str(out), "--new-starts"]
    assert main(argv) == 0
    [note] = capsys.readouterr().err.strip().splitlines()
    assert note.startswith(f"darepro: note: {pgm} is a bare image: origin 0,0,0 assumed")
    assert "has origin [-0.5, -0.5, 0.0]" in note
    world = load_world(out)
    assert len(read_starts(exported / "new.starts.csv", world)) == 10


def test_imported_coordinates_print_in_shortest_round_trip_form(exported):
    assert main(["import-map", str(exported / "maze.yaml"), "--out", str(exported / "m.csv")]) == 0
    text = (exported / "m.csv").read_text()
    numbers = re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text)
    assert numbers and all(len(n.split(".")[1]) <= 3 for n in numbers), [
        n for n in numbers if len(n.split(".")[1]) > 3
    ][:5]
    seg = read_segments(exported / "m.csv").segments
    cents = np.round(seg * 40)  # every end point on the 0.025 m half-pixel lattice
    np.testing.assert_array_equal(cents / 40, seg)
    assert decimal_places(0.05, -0.5) == 2 and decimal_places(1 / 3) is None


def test_an_episode_start_error_names_the_start_asked_for(exported, capsys):
    """A start file that does not fit its map: the error names the --start asked for and the
    start (and line) at fault."""
    pgm = exported / "maze.pgm"
    out = exported / "shift.csv"
    argv = ["import-map", str(pgm), "--resolution", "0.05", "--out", str(out), "--new-starts"]
    assert main(argv) == 0
    (exported / "shift.starts.csv").write_bytes((exported / "maze.starts.csv").read_bytes())
    capsys.readouterr()
    run = ["episode", "--map", str(out), "--start", "0", "--quiet", "--out", str(exported / "o")]
    assert main(run) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("darepro: error: --start 0: start ")
    assert re.search(r"start \d+ \(.*shift\.starts\.csv:\d+\)", line)
    assert not (exported / "o").exists()


def test_a_yaml_round_trip_keeps_the_episode(exported, capsys):
    """The maze exported and imported back: NF from start 0 explores it all."""
    assert main(["import-map", str(exported / "maze.yaml"), "--out", str(exported / "m.csv")]) == 0
    run = ["episode", "--map", str(exported / "m.csv"), "--start", "0", "--planner", "nf"]
    assert main([*run, "--quiet", "--out", str(exported / "o")]) == 0
    doc = json.loads((exported / "o" / "result.json").read_text())
    assert doc["explored"] and doc["termination"] == "no_reachable_frontier"
