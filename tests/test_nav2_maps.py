"""Map_server maps as a Nav2 user brings them open without flags and get explored (issue 29).

The maps are drawn by ``tests/nav2_like.py`` the way SLAM draws a building: SLAM-noise gaps
in the outer wall, free space outside them out to the image's edge, unknown-filled
obstacles, a floor that runs out of the image. The interior is judged on the simulator's
0.25 m grid, and the image's edge bounds the world, as in map_server.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import ndimage

from darepro.cli import main
from darepro.world import load_world
from darepro.world.maps import import_raster
from darepro.world.raster import RasterOptions, write_map_server
from nav2_like import FREE, OCC, UNKNOWN, depot, warehouse

MAPS = {"depot": depot, "warehouse": warehouse}


@pytest.fixture(scope="module")
def nav2_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("nav2")
    for name, draw in MAPS.items():
        img, res = draw()
        write_map_server(d / f"{name}.yaml", img, res, (-3.25, 1.5, 0.0))
    return d


@pytest.mark.parametrize("name", sorted(MAPS))
def test_nav2_maps_open_without_flags_and_nf_explores_them(nav2_dir, name, capsys):
    out = nav2_dir / f"out-{name}"
    argv = ["episode", "--map", str(nav2_dir / f"{name}.yaml"), "--planner", "nf"]
    assert main([*argv, "--start", "0", "--quiet", "--out", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err
    doc = json.loads((out / "result.json").read_text())
    assert doc["termination"] == "no_reachable_frontier"
    assert doc["known_start_component_fraction"] >= 0.99
    assert doc["known_whole_interior_fraction"] >= 0.99 and doc["explored"]


def test_the_depot_s_sub_cell_gaps_are_no_leaks(nav2_dir):
    """Ten SLAM-noise gaps (a few diagonal) and a window in the outer wall, free fans beyond:
    none holds a free cell of the grid, so none is a leak, and the fans are left out."""
    imp = import_raster(nav2_dir / "depot.yaml")
    assert imp.leaks == [] and imp.gaps_closed == [] and imp.edge_m == 0 and imp.notes() == []
    img = np.asarray(imp.raster.values)
    outside = np.zeros(img.shape, bool)
    outside[:12] = outside[-12:] = True
    outside[:, :12] = outside[:, -12:] = True
    assert (outside & (img == 0)).sum() > 100  # free pixels beyond the outer wall ...
    assert not (outside & imp.interior).any()  # ... none of them in the interior
    world = load_world(nav2_dir / "depot.yaml")
    assert ndimage.label(world.interior, structure=np.ones((3, 3), bool))[1] == 1


def test_the_warehouse_floor_runs_to_the_image_edge_which_bounds_it(nav2_dir):
    imp = import_raster(nav2_dir / "warehouse.yaml")
    assert imp.leaks == []
    assert imp.edge_m == pytest.approx((200 + 267) * 0.03)  # the dock door and the opening
    edge, meaning = imp.notes()
    assert "the interior reaches the image's edge along 14.01 m" in edge
    assert "a floor that runs out of the image" in edge and "the image's edge is a wall" in meaning
    world = load_world(nav2_dir / "warehouse.yaml")
    assert ndimage.label(world.interior, structure=np.ones((3, 3), bool))[1] == 1
    assert world.interior_area_m2 == pytest.approx(imp.free_area_m2, rel=0.1)


def test_a_door_to_a_yard_is_a_genuine_leak_named_once(tmp_path):
    """A 0.9 m door in the depot's outer wall onto a free yard that reaches the image's
    edge: the robot could drive out, so the map opens and the door is named once, with its
    place, its width and the flag that closes it; that flag keeps the robot inside."""
    img, res = depot()
    img = np.pad(img, ((0, 0), (40, 0)), constant_values=UNKNOWN)  # the wall at columns 52-54
    img[90:140, 0:52] = FREE  # a 2.6 x 2.5 m yard, out to the left edge
    img[106:124, 52:55] = FREE  # an 18-pixel (0.9 m) door through the left wall
    write_map_server(tmp_path / "yard.yaml", img, res)
    imp = import_raster(tmp_path / "yard.yaml")
    assert imp.interior[100, 0] and imp.interior[100, 300]  # yard and depot, one region
    [gap] = imp.leaks
    assert gap.width_m == pytest.approx(0.9, abs=2 * res)  # the jambs are ragged
    assert 50 <= gap.cols[0] <= 56 and 104 <= gap.rows[0] <= gap.rows[1] <= 126
    note, _meaning = imp.notes()
    assert imp.closure is not None and imp.closure.share < 0.02  # the yard, 6.5 m²
    assert "through 1 gap in its walls" in note
    assert f"beyond it lie {imp.closure.removal()}: --close-gaps {gap.width_m:g} closes it" in note
    inside = import_raster(tmp_path / "yard.yaml", RasterOptions(close_gaps_m=gap.width_m))
    assert len(inside.gaps_closed) == 1 and inside.edge_m == 0
    assert not inside.interior[:, :52].any() and inside.interior[100, 300]
    # the note said what the closure removes: the yard, as measured here after it
    assert imp.closure.removed_m2 == pytest.approx(imp.interior_m2 - inside.interior_m2)


def test_import_map_prints_the_note_and_opens_the_warehouse(nav2_dir, tmp_path, capsys):
    out = tmp_path / "wh.csv"
    assert main(["import-map", str(nav2_dir / "warehouse.yaml"), "--out", str(out)]) == 0
    io = capsys.readouterr()
    assert "segments" in io.out and out.exists()
    edge, meaning = io.err.strip().splitlines()
    assert edge.startswith("darepro: note: ") and "reaches the image's edge along" in edge
    assert meaning.startswith("darepro: note: ") and "the image's edge is a wall" in meaning


def test_the_start_s_region_is_the_interior(nav2_dir, tmp_path):
    """With a start file beside the map, the interior is its start's region, even when a
    larger one exists: a start in a closed room picks that room, not the depot around it."""
    img, res = depot()
    img[150:175, 100:200] = OCC  # a closed 4.8 x 1.05 m room in the depot's floor
    img[152:173, 102:198] = FREE
    write_map_server(tmp_path / "room.yaml", img, res)
    assert import_raster(tmp_path / "room.yaml").free_area_m2 > 300  # the depot
    h = img.shape[0]
    x, y = 150 * res, (h - 162) * res  # in the room (origin 0, 0)
    (tmp_path / "room.starts.csv").write_text(f"x_m,y_m\n{x!r},{y!r}\n")
    imp = import_raster(tmp_path / "room.yaml")
    assert imp.free_area_m2 == pytest.approx(21 * 96 * res * res)
