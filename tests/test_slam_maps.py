"""SLAM maps judged as a robot would: the whole free interior, and no gap closure of doors.

The maps are drawn here (:mod:`slam_maps`), not taken from ``maps/``: an office at 0.05 m
per pixel whose south rooms run to the image's edge behind doors 0.7 to 0.9 m wide (north
doors up to 1.2 m, two rooms never entered, a west door onto a patch of street), and a
building with free space all round it out to the image's edges.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from darepro.cli import main
from darepro.world import load_world
from darepro.world.leaks import MAX_CLOSE_SHARE
from darepro.world.maps import import_raster
from darepro.world.raster import RasterOptions, read_raster
from slam_maps import RES, campus, office, write

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def maps(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("slam")
    return {
        name: write(d, name, *draw()) for name, draw in (("office", office), ("campus", campus))
    }


def _notes(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("darepro: note: ")]


def _interior(path: Path, *flags: str) -> float:
    width = float(flags[0]) if flags else 0.0
    opts = RasterOptions(close_gaps_m=width, force_close_gaps=width > 0)
    return load_world(path, raster=opts).interior_area_m2


def test_the_office_opens_whole_with_its_rooms_behind_their_doors(maps):
    imp = import_raster(maps["office"])
    raster = read_raster(maps["office"])
    _occ, free, _unknown = raster.states()
    south_room = raster.pixel_of(5.0, 2.0)  # behind a 0.8 m door, its floor to the edge
    street = raster.pixel_of(0.5, 9.0)  # through the west door, out to the left edge
    for r, c in (south_room, street, raster.pixel_of(20.0, 14.0)):
        assert imp.interior[r, c]
    assert imp.free_area_m2 > 0.95 * free.sum() * RES * RES  # all but the sub-cell slivers
    world = load_world(maps["office"])
    assert world.interior_area_m2 == pytest.approx(imp.interior_m2, rel=0.01)
    # the doors were found as gaps, but closing them would cut the south rooms off
    assert len(imp.leaks) == 9 and {round(g.width_m, 2) for g in imp.leaks} <= {
        0.7, 0.75, 0.8, 0.85, 0.9,
    }  # fmt: skip
    assert imp.closure is not None and imp.closure.share > 0.4


def test_no_note_ever_suggests_a_closure_that_removes_more_than_a_tenth(maps, tmp_path):
    """Every --close-gaps a note names removes at most 10% of the interior, measured by
    running it; the office's and the campus's notes name none."""
    yard = tmp_path / "yard"  # a door onto a small yard: the one closure worth suggesting
    img, starts = office()
    img[-3:, 25:] = 0  # the south façade mapped as a wall after all
    img[:, :25] = 205  # and the street unknown, but for a 2 x 2 m yard out to the edge
    img[190:230, :31] = 254
    yard_map = write(yard, "yard", img, starts)
    suggested = {}
    for path in (*maps.values(), yard_map):
        text = " ".join(import_raster(path).notes())
        suggested[path.stem] = re.findall(r"--close-gaps ([0-9.]+) closes", text)
    assert suggested["office"] == [] and suggested["campus"] == []
    [width] = suggested["yard"]
    before, after = _interior(yard_map), _interior(yard_map, width)
    assert 0 < before - after <= MAX_CLOSE_SHARE * before


def test_a_closure_of_doors_is_refused_naming_the_area_unless_forced(maps, capsys):
    before = load_world(maps["office"]).interior_area_m2
    assert main(["map-info", str(maps["office"]), "--close-gaps", "0.95"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"darepro: error: {maps['office']}: ")
    area = re.search(r"would remove ([0-9.]+) m² of the ([0-9.]+) m² interior \((.*?)%\)", err[0])
    assert area and float(area.group(2)) == pytest.approx(before, rel=0.01)
    assert float(area.group(3)) > 40 and "add --force-close-gaps" in err[0]
    forced = ["--close-gaps", "0.95", "--force-close-gaps"]
    assert main(["map-info", str(maps["office"]), *forced]) == 0
    out, err = capsys.readouterr()
    after = float(re.search(r"interior_area_m2\s+([0-9.]+)", out).group(1))
    assert after == pytest.approx(before - float(area.group(1)), rel=0.02)
    assert "(--force-close-gaps)" in _notes(err)[0]
    assert main(["map-info", str(maps["office"]), "--force-close-gaps"]) == 2
    assert "--force-close-gaps: only used with --close-gaps W" in capsys.readouterr().err


def test_every_command_prints_the_same_notes_once(maps, tmp_path, capsys):
    path = str(maps["office"])
    runs = {
        "import-map": ["import-map", path, "--out", str(tmp_path / "o.csv")],
        "map-info": ["map-info", path],
        "show-map": ["show-map", path, "--out", str(tmp_path / "o.png")],
        "episode": ["episode", "--map", path, "--start", "0,1", "--max-steps", "5"]
        + ["--out", str(tmp_path / "ep{start}"), "--quiet"],
    }
    said = {}
    for name, args in runs.items():
        assert main(args) == 0, name
        said[name] = _notes(capsys.readouterr().err)
    first = said["import-map"]
    assert len(first) == 2 and len(set(first)) == 2  # the gaps, what they mean
    assert "for the episode, the image's edge is a wall" in first[1]
    assert all(notes == first for notes in said.values()), said


def test_the_campus_keeps_the_free_space_round_the_building_and_says_so(maps, capsys):
    imp = import_raster(maps["campus"])
    raster = read_raster(maps["campus"])
    for x, y in ((2.0, 25.0), (33.0, 47.0), (20.0, 28.0)):  # outside west, outside north, hall
        r, c = raster.pixel_of(x, y)
        assert imp.interior[r, c]
    assert imp.edge_m > 200  # most of the image's border
    assert main(["map-info", str(maps["campus"])]) == 0
    edge, meaning = _notes(capsys.readouterr().err)
    assert re.search(r"reaches the image's edge along [0-9.]+ m \(a floor that runs out", edge)
    assert "--close-gaps" not in edge
    assert "the robot explores all free space up to it" in meaning


def test_a_close_gaps_that_closes_nothing_says_so(maps, tmp_path, capsys):
    """On the campus no opening to the image's edge is a gap (the free space runs out of
    the image); on a closed room the interior never reaches the edge: either way the
    --close-gaps asked for closed nothing, and the first note says why."""
    assert main(["map-info", str(maps["campus"]), "--close-gaps", "0.5"]) == 0
    first = _notes(capsys.readouterr().err)[0]
    assert first.endswith(
        "--close-gaps 0.5 closed no gap: none of the interior's openings to the image's "
        "edge is that narrow"
    )
    room = tmp_path / "room.pgm"
    room.write_bytes(b"P5 40 40 255\n" + bytes([0] * 40 + ([0] + [254] * 38 + [0]) * 38 + [0] * 40))
    assert main(["map-info", str(room), "--resolution", "0.1", "--close-gaps", "0.5"]) == 0
    assert _notes(capsys.readouterr().err) == [
        f"darepro: note: {room}: --close-gaps 0.5 closed no gap: the interior does not reach "
        "the image's edge"
    ]


def test_the_workflow_s_import_prints_the_notes_on_snakemake_s_stderr_once(maps, tmp_path):
    (tmp_path / "office.yaml").write_bytes(maps["office"].read_bytes())
    (tmp_path / "office.pgm").write_bytes(maps["office"].with_suffix(".pgm").read_bytes())
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(
        "user_experiment:\n  name: slam\n  maps: {office: {path: office.yaml}}\n"
        "  planners: {nf: {name: nf}}\n  starts: 1\n"
    )
    target = "results/user/slam/maps/office.csv"
    run = subprocess.run(
        [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), target]
        + ["--cores", "1", "--configfile", str(cfg)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    notes = _notes(run.stdout + run.stderr)
    assert len(notes) == 2 and notes[0].startswith("darepro: note: office.yaml: the interior")
