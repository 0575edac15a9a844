"""Map figures: loops, dead ends, passages, free area, and the map-info command."""

import json

import numpy as np
import pytest

from catalogue import CATALOGUE, world_of
from darepro.cli import main
from darepro.world.mapfile import write_segments
from darepro.world.mapinfo import (
    count_dead_ends,
    count_loops,
    free_area_m2,
    map_info,
    passage_report,
)

LOOPS = {
    "small_room": 0,
    "corridor": 0,
    "l_room_with_door": 0,
    "pillared_hall": 6,  # six pillars, one of them cell-adjacent to the diagonal wall
    "two_rooms_loop": 2,  # the wall piece between the doors and the free-standing wall
}


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_loops_of_the_catalogue(name):
    world, _ = world_of(name)
    assert count_loops(world.interior) == LOOPS[name]


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_catalogue_maps_pass_the_passage_rule(name):
    world, _ = world_of(name)
    assert passage_report(world.interior).ok


def test_a_slit_one_cell_wide_fails_the_passage_rule():
    g = np.zeros((12, 30), bool)
    g[1:11, 1:10] = g[1:11, 20:29] = True
    g[5, 10:20] = True  # a one-cell corridor joining two rooms
    report = passage_report(g)
    assert report.core_components == 2 and report.stranded_cells > 0
    g[6, 10:20] = True  # two cells wide: passes
    assert passage_report(g).ok


def test_dead_ends_of_simple_shapes():
    corridor, _ = world_of("corridor")
    assert count_dead_ends(corridor.interior) == 2
    comb = np.zeros((30, 81), bool)
    comb[1:5, 1:80] = True
    for c in (10, 25, 40, 55):
        comb[1:28, c : c + 4] = True  # four long teeth
    assert count_dead_ends(comb) == 6  # four teeth and the two ends of the spine


def test_free_area_is_geometric():
    world, _ = world_of("small_room")
    assert free_area_m2(world) == pytest.approx(12.0)
    assert world.interior_area_m2 < 12.0


def test_map_info_figures():
    world, _ = world_of("two_rooms_loop")
    info = map_info(world)
    assert info.bbox_m == (16.0, 8.0)
    assert info.interior_components == 1 and info.loops == 2
    assert info.interior_area_m2 == world.interior_area_m2
    assert info.passages.ok
    assert json.loads(json.dumps(info.to_mapping()))["cells"] == list(world.frame.shape)


def test_map_info_cli_json_and_picture(tmp_path, capsys):
    walls, _ = CATALOGUE["l_room_with_door"]()
    p = tmp_path / "room.csv"
    write_segments(p, walls)
    pic = tmp_path / "room.png"
    assert main(["map-info", str(p), "--json", "--picture", str(pic)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["bbox_m"] == [16.0, 8.0]
    assert set(doc) >= {"interior_area_m2", "free_area_m2", "cells", "loops", "dead_ends"}
    assert pic.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["map-info", str(p)]) == 0
    assert "interior_area_m2" in capsys.readouterr().out


def test_map_info_cli_missing_file(tmp_path, capsys):
    assert main(["map-info", str(tmp_path / "nope.csv")]) == 2
    assert "no such map file" in capsys.readouterr().err


def _write(tmp_path, name, text, starts=None):
    p = tmp_path / f"{name}.csv"
    p.write_text(text)
    if starts is not None:
        (tmp_path / f"{name}.starts.csv").write_text(f"x_m,y_m\n{starts}\n")
    return p


TWO_ROOMS_SLIT = (
    "0,0,10,0\n10,0,10,4\n10,4,0,4\n0,4,0,0\n"  # a 10 x 4 m box
    "5,0,5,1.9\n5,2.5,5,4\n"  # split by a wall with a 0.6 m gap: one free cell across
)


def test_a_narrow_passage_is_listed_with_where_it_is_and_what_it_means(tmp_path, capsys):
    m = _write(tmp_path, "slit", TWO_ROOMS_SLIT, "1.125,1.125")
    assert main(["map-info", str(m)]) == 0
    out = capsys.readouterr().out.splitlines()
    (head,) = [line for line in out if line.startswith("passages ")]
    assert "narrow in 1 place(s) where a 0.5 m square (2 x 2 cells) cannot pass" in head
    assert "what lies beyond may stay unexplored" in head
    (place,) = [line for line in out if "reached only through a passage narrower" in line]
    x = float(place.split("at x=")[1].split(",")[0])
    y = float(place.split(", y=")[1].split(":")[0])
    assert 5 < x < 5.75 and 1.75 < y < 2.75  # beyond the slit (x 5, y 1.9 to 2.5), at it
    assert "pockets           0 part(s)" in "\n".join(out)  # one component: no pocket


def test_each_place_is_listed_once(tmp_path, capsys):
    """A sealed room (a pocket) that is also open to nothing the walls close: listed under
    pockets only, not again as a grid gap; and the words are map-info's own."""
    text = "0,0,10,0\n10,0,10,10\n10,10,0,10\n0,10,0,0\n6,6,8,6\n8,6,8,8\n8,8,6,8\n6,8,6,6\n"
    m = _write(tmp_path, "pocket", text, "1.125,1.125")
    assert main(["map-info", str(m)]) == 0
    out = capsys.readouterr().out
    assert out.count("at x=6.375, y=6.375") == 1
    assert "interior_area_m2" in out and "what the robot can come to know" in out
    assert "free_area_m2" in out and "the free space the walls enclose" in out
    assert "no episode sees them" in out
    assert main(["map-info", str(m), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["pockets"]) == 1 and doc["grid_gaps"] == [] and doc["narrow"] == []
