"""The environment generators: size, area, connectivity, passages, determinism, errors."""

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from skimage.measure import label

from darepro.cli import main
from darepro.config import GridConfig
from darepro.errors import ConfigError, UnknownNameError
from darepro.world import load_world
from darepro.world.generators import environment_names, get_environment, make_map, maze
from darepro.world.mapfile import format_segments
from darepro.world.mapinfo import count_dead_ends, count_loops, passage_report
from darepro.world.starts import farthest_point_starts, read_starts, starts_path_for
from darepro.world.truth import build_world

MAPS = Path(__file__).resolve().parent.parent / "maps"
SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def worlds():
    """Every environment for a few seeds, generated once."""
    out = {}
    for name in environment_names():
        for seed in SEEDS:
            walls = make_map(name, seed)
            out[name, seed] = (walls, build_world(walls, GridConfig(), 4.5))
    return out


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["office", "cave", "maze"])
def test_bbox_and_interior_area_match_the_paper(worlds, name, seed):
    walls, world = worlds[name, seed]
    env = get_environment(name)
    xmin, ymin, xmax, ymax = walls.bbox
    assert (xmin, ymin) == (0.0, 0.0)
    assert (xmax - xmin, ymax - ymin) == env.paper_bbox_m
    assert abs(world.interior_area_m2 - env.paper_interior_m2) <= 0.1 * env.paper_interior_m2


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["office", "cave", "maze"])
def test_one_interior_component_and_every_passage_two_cells_wide(worlds, name, seed):
    _, world = worlds[name, seed]
    assert label(world.interior, connectivity=2).max() == 1
    report = passage_report(world.interior)
    assert report.ok, report


@pytest.mark.parametrize("name", ["office", "cave", "maze"])
def test_same_seed_same_bytes_other_seed_other_map(worlds, name):
    text = format_segments(make_map(name, 0).segments, 3)
    assert text == format_segments(worlds[name, 0][0].segments, 3)
    for seed in SEEDS[1:]:
        assert text != format_segments(worlds[name, seed][0].segments, 3)


@pytest.mark.parametrize("name", ["office", "cave", "maze"])
def test_committed_maps_and_starts_regenerate_byte_identically(worlds, name, tmp_path):
    committed = MAPS / f"{name}.csv"
    assert committed.read_text() == format_segments(worlds[name, 0][0].segments, 3)
    out = tmp_path / f"{name}.csv"
    assert main(["make-map", name, "--seed", "0", "--out", str(out)]) == 0
    assert out.read_bytes() == committed.read_bytes()
    assert starts_path_for(out).read_bytes() == starts_path_for(committed).read_bytes()


@pytest.mark.parametrize("name", ["office", "cave", "maze"])
def test_committed_starts_are_ten_farthest_point_interior_cells(name):
    world = load_world(MAPS / f"{name}.csv")
    cells = read_starts(starts_path_for(MAPS / f"{name}.csv"), world)
    assert cells.shape == (10, 2)
    assert np.array_equal(cells, farthest_point_starts(world, 10, seed=0))


def test_maze_has_its_loops_and_one_dead_end_per_leaf_of_the_lattice(worlds):
    for seed in SEEDS:
        edges = maze.passages(seed)
        cfg = maze.MazeConfig()
        assert len(edges) == cfg.n_cells**2 - 1 + cfg.n_loops
        degree = Counter(c for e in edges for c in e)
        leaves = sum(1 for d in degree.values() if d == 1)
        interior = worlds["maze", seed][1].interior
        assert count_loops(interior) == cfg.n_loops
        assert count_dead_ends(interior) == leaves


def test_office_and_cave_character(worlds):
    for seed in SEEDS:
        office = worlds["office", seed][1].interior
        cave = worlds["cave", seed][1].interior
        assert count_loops(office) >= 20  # corridor ring, two-door rooms, cubicle pods
        assert count_loops(cave) >= 20  # rock pillars: high global connectivity
        assert count_dead_ends(cave) >= 10  # pockets


def test_unknown_environment_lists_the_valid_ones():
    with pytest.raises(UnknownNameError, match=r"'caves' \(did you mean 'cave'\?\).*cave, maze"):
        make_map("caves", 0)


@pytest.mark.parametrize("seed", [-1, 2**63, 1.5, True, "3"])
def test_bad_seed_is_an_error_naming_it(seed):
    with pytest.raises(ConfigError, match="seed"):
        make_map("maze", seed)


def test_make_map_cli_errors(tmp_path, capsys):
    out = tmp_path / "m.csv"
    assert main(["make-map", "labyrinth", "--out", str(out)]) == 2
    assert "unknown environment 'labyrinth'" in capsys.readouterr().err
    assert main(["make-map", "maze", "--seed", "-5", "--out", str(out)]) == 2
    assert "seed: -5 is out of range" in capsys.readouterr().err
    assert not out.exists()
