"""Clutter: connectivity kept, starts spared, same frame, independent seeds, errors."""

from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon
from skimage.measure import label

from catalogue import CATALOGUE
from darepro.cli import main
from darepro.config import EpisodeConfig
from darepro.errors import ConfigError, UnknownNameError
from darepro.world import load_world
from darepro.world.clutter import (
    ClutterConfig,
    cluttered_walls,
    sample_clutter,
    triangle_segments,
)
from darepro.world.mapfile import read_segments, write_segments
from darepro.world.mapinfo import passage_report
from darepro.world.starts import start_cells, starts_path_for
from darepro.world.truth import build_world

MAPS = Path(__file__).resolve().parent.parent / "maps"


@pytest.fixture(scope="module")
def office():
    world = load_world(MAPS / "office.csv")
    starts = start_cells(world, MAPS / "office.csv")
    tri = sample_clutter(world, starts, 3, "truth", 7)
    cluttered = build_world(
        cluttered_walls(world.walls, tri, "office+clutter"),
        EpisodeConfig().grid,
        4.5,
    )
    return world, starts, tri, cluttered


def test_count_and_size_of_triangles(office):
    world, _, tri, _ = office
    cfg = ClutterConfig()
    assert len(tri) == round(cfg.density_per_100m2 * world.interior_area_m2 / 100)
    sides = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)
    assert 0.9 < sides.mean() < 1.1 and sides.min() > 0.4 and sides.max() < 1.7


def test_clutter_keeps_the_interior_connected_and_passable(office):
    world, _, _, cluttered = office
    assert cluttered.frame == world.frame  # same bounding box, same raster
    assert label(cluttered.interior, connectivity=2).max() == 1
    assert passage_report(cluttered.interior).ok
    # nothing but the triangles' own cells left the interior
    assert not (cluttered.interior & ~world.interior).any()
    lost = world.interior & ~cluttered.interior
    assert cluttered.occupied[lost].all()


def test_clutter_spares_the_starts_and_the_walls(office):
    world, starts, tri, cluttered = office
    polys = [Polygon(t) for t in tri]
    pts = shapely.points(world.frame.center_of(starts))
    d = np.array([[shapely.distance(p, q) for q in polys] for p in pts])
    assert d.min() >= ClutterConfig().start_clearance_m
    assert cluttered.interior[starts[:, 0], starts[:, 1]].all()
    walls = shapely.linestrings(world.walls.segments.reshape(-1, 2, 2))
    tree = shapely.STRtree(walls)
    assert all(tree.query(p, predicate="intersects").size == 0 for p in polys)


def test_triangles_are_solid():
    tri = np.array([[[0.1, 0.1], [1.6, 0.2], [0.7, 1.5]]])
    walls = CATALOGUE["small_room"]()[0]
    shifted = tri + 1.0
    w = build_world(cluttered_walls(walls, shifted, "room"), EpisodeConfig().grid, 4.5)
    assert label(w.interior, connectivity=2).max() == 1  # no free cell hides inside
    assert len(triangle_segments(tri)) > 3  # edges and hatching


def test_seeds_same_set_for_same_inputs_different_otherwise():
    world = load_world(MAPS / "maze.csv")
    starts = start_cells(world, MAPS / "maze.csv")
    base = sample_clutter(world, starts, 0, "truth", 1)
    assert np.array_equal(base, sample_clutter(world, starts, 0, "truth", 1))
    for k, role, seed in ((1, "truth", 1), (0, "prediction", 1), (0, "truth", 2)):
        other = sample_clutter(world, starts, k, role, seed)
        assert len(other) == len(base)
        assert not np.isin(base.round(3).reshape(-1, 6), other.round(3).reshape(-1, 6)).all(1).any()


def test_make_clutter_cli_writes_a_map_on_the_same_frame(tmp_path, capsys):
    out = tmp_path / "maze.truth.0.csv"
    args = ["make-clutter", "--map", str(MAPS / "maze.csv"), "--start", "0", "--role", "truth"]
    assert main([*args, "--seed", "4", "--out", str(out)]) == 0
    assert "triangles" in capsys.readouterr().out
    clean = read_segments(MAPS / "maze.csv")
    dirty = read_segments(out)
    assert np.array_equal(dirty.segments[: len(clean)], clean.segments)
    assert dirty.bbox == clean.bbox
    # the clean map's starts travel with it, so --start K means the same place
    assert starts_path_for(out).read_text() == starts_path_for(MAPS / "maze.csv").read_text()
    again = tmp_path / "again.csv"
    assert main([*args, "--seed", "4", "--out", str(again)]) == 0
    assert again.read_bytes() == out.read_bytes()


def test_bad_clutter_inputs(tmp_path, capsys):
    world = load_world(MAPS / "maze.csv")
    starts = start_cells(world, MAPS / "maze.csv")
    with pytest.raises(UnknownNameError, match=r"clutter role 'truh' \(did you mean 'truth'"):
        sample_clutter(world, starts, 0, "truh", 0)
    with pytest.raises(ConfigError, match=r"start: 10 is out of range"):
        sample_clutter(world, starts, 10, "truth", 0)
    with pytest.raises(ConfigError, match="clutter seed"):
        sample_clutter(world, starts, 0, "truth", -1)
    corridor = tmp_path / "corridor.csv"
    write_segments(corridor, CATALOGUE["corridor"]()[0])
    out = tmp_path / "c.csv"
    assert (
        main(
            [
                "make-clutter",
                "--map",
                str(corridor),
                "--start",
                "0",
                "--role",
                "truth",
                "--density",
                "50",
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert "try a lower density" in capsys.readouterr().err
    assert (
        main(
            [
                "make-clutter",
                "--map",
                str(corridor),
                "--start",
                "0",
                "--role",
                "truth",
                "--density",
                "-1",
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert "--density" in capsys.readouterr().err
    assert not out.exists()
