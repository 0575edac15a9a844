"""Bad input never costs memory or a traceback; wrong results never reach a table.

One test (or a few) per defect of issue 15, each built from its reproduction. The numbered
sections follow the issue; the fuzz test over many such inputs is ``tests/test_fuzz.py``.
"""

from __future__ import annotations

import copy
import json
import math
import re
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from darepro.cli import main
from darepro.config import GridConfig, load_episode_config
from darepro.errors import ConfigError, MapFileError
from darepro.results import ResultError, read_result, validate_result
from darepro.world import load_world
from darepro.world.mapfile import parse_number, read_segments
from darepro.world.mapinfo import map_info
from darepro.world.starts import read_starts
from darepro.world.truth import build_world

ROOT = Path(__file__).resolve().parents[1]
MAZE = ROOT / "maps" / "maze.csv"
BOX = "0,0,5,0\n5,0,5,4\n5,4,0,4\n0,4,0,0\n"
FAST = ["--planner", "nf", "--quiet", "--set", "sensor.max_range_m=1.5"]


def write(path: Path, text: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("darepro: error: "), err
    return lines[0]


# 1. map extent and cell budget, refused before allocation ------------------------------


def test_a_mistyped_maze_coordinate_names_its_line(tmp_path):
    lines = MAZE.read_text().split("\n")
    assert lines[316] == "49.000,38.489,49.000,34.161"  # the issue's line 317
    lines[316] = "49.000,38.489,499000,34.161"
    typo = write(tmp_path / "typo.csv", "\n".join(lines))
    with pytest.raises(MapFileError, match=r"typo\.csv:317: field 3 = 499000\.0 m is beyond"):
        read_segments(typo)


@pytest.mark.parametrize("value", ["8.e75", "1e300", "-1e300", "1e16"])
def test_far_coordinates_are_refused_at_their_line(tmp_path, value):
    m = write(tmp_path / "m.csv", BOX + f"1,1,{value},2\n")
    with pytest.raises(MapFileError, match=r"m\.csv:5: field 3 .* beyond \+-100000 m"):
        read_segments(m)


def test_a_box_far_from_the_origin_is_refused_before_it_breaks_the_mapping(tmp_path):
    off = 1e16
    box = [(0, 0, 5, 0), (5, 0, 5, 5), (5, 5, 0, 5), (0, 5, 0, 0)]
    text = "\n".join(",".join(repr(v + off) for v in s) for s in box)
    with pytest.raises(MapFileError, match=r"m\.csv:1: field 1"):
        read_segments(write(tmp_path / "m.csv", text))


def test_a_stray_segment_is_refused_before_allocation_naming_it(tmp_path):
    m = write(tmp_path / "stray.csv", BOX + "# a typo below\n10000,10000,10000.5,10000\n")
    tracemalloc.start()
    try:
        with pytest.raises(MapFileError) as info:
            load_world(m)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    msg = str(info.value)
    assert "x 0 to 10000.5, y 0 to 10000 m" in msg and "over the cell budget" in msg
    assert "without segment " + str(m) + ":6 (10000,10000,10000.5,10000) it would fit" in msg
    assert peak < 20e6  # the 1.6e9-cell grid was never allocated


def test_the_cell_budget_is_a_config_value_and_the_grid_settings_count(tmp_path):
    walls = read_segments(MAZE)
    with pytest.raises(MapFileError, match=r"over the cell budget of 1000 cells"):
        build_world(walls, GridConfig(max_cells=1000), 4.5)
    m = write(tmp_path / "box.csv", BOX)
    cfg = load_episode_config(None, grid={"cell_size_m": 0.011, "margin_m": 100})
    with pytest.raises(MapFileError, match=r"expected a larger grid.cell_size_m"):
        load_world(m, cfg.grid)
    assert build_world(walls, GridConfig(), 4.5).frame.shape == (204, 204)


# 2. results are validated; an empty row never passes a claim ------------------------


@pytest.fixture(scope="module")
def real_result(tmp_path_factory):
    d = tmp_path_factory.mktemp("real")
    m = write(d / "box.csv", BOX)
    assert main(["episode", "--map", str(m), "--start-at", "1,1", "--out", str(d), *FAST]) == 0
    return read_result(d / "result.json")


def test_a_real_result_is_valid(real_result):
    validate_result(real_result, "r.json")
    assert real_result["steps"] > 0 and real_result["explored"] is True


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("d_T_m", "half", r"d_T_m = .*expected between"),
        ("d_T_m", "nan", r"d_T_m = 'nan'; expected a finite number"),
        ("d_T_m", -1e9, r"d_T_m = -1000000000\.0; expected a finite number in \[0, inf\]"),
        ("known_interior_fraction", 7, r"known_interior_fraction = 7; expected .* \[0, 1\]"),
        ("steps", 1.5, r"steps = 1\.5; expected an integer"),
        ("termination", "done", r"termination = 'done'; expected one of"),
        ("curves", "short", r"curves.distance_m = .*a last value equal to d_T_m"),
        ("explored", False, r"explored = False; expected True"),
    ],
)
def test_tampered_results_are_refused(real_result, key, value, message):
    doc = copy.deepcopy(real_result)
    if value == "half":
        doc["d_T_m"] /= 2
        doc["curves"]["distance_m"][-1] /= 2
    elif value == "short":
        doc["curves"]["distance_m"][-1] += 0.25
    else:
        doc[key] = value
    with pytest.raises(ResultError, match=r"^bad\.json: " + message):
        validate_result(doc, "bad.json")


def test_aggregate_refuses_a_tampered_result_and_writes_nothing(tmp_path, capsys, real_result):
    good = copy.deepcopy(real_result)
    bad = copy.deepcopy(real_result)
    bad["known_interior_fraction"] = 7
    bad["start"]["index"] = 1
    write(tmp_path / "r" / "a" / "result.json", json.dumps(good))
    write(tmp_path / "r" / "b" / "result.json", json.dumps(bad))
    out = tmp_path / "episodes.csv"
    rc, _, err = run_cli(capsys, "aggregate", str(tmp_path / "r"), "--out", str(out))
    assert rc == 2 and "b/result.json: known_interior_fraction = 7" in one_error_line(err)
    assert not out.exists()


def test_a_claim_with_an_empty_row_fails_and_with_all_rows_empty_skips(tmp_path, capsys):
    from test_analysis_synthetic import CONFIG, synthetic_docs, write_run

    docs = [
        d
        for d in synthetic_docs(CONFIG)
        if not (d["tags"]["truth"] == "cave" and d["config"]["planner"]["name"] == "da")
    ]
    root = write_run(tmp_path / "results", docs, CONFIG)
    csv = root / "summary" / "episodes.csv"
    assert main(["aggregate", str(root / "episodes"), "--out", str(csv)]) == 0
    capsys.readouterr()
    main(["check", str(root), "--config", str(root / "summary" / "config.yaml")])
    line = next(x for x in capsys.readouterr().out.splitlines() if "da_shorter_than_nf" in x)
    assert "FAIL" in line and "cave: no paired episodes" in line


# 3. output paths are checked before the first step -------------------------------------


@pytest.fixture
def no_episode(monkeypatch):
    """Make running an episode an error, so a test proves the check came first."""
    from darepro.sim.setup import Setup

    def refuse(*args, **kwargs):
        raise AssertionError("the episode ran before its output paths were checked")

    monkeypatch.setattr(Setup, "episode", refuse)


@pytest.mark.parametrize(
    ("out", "extra", "message"),
    [
        ("{tmp}/README.md/x", [], r"--out: cannot create '.*README\.md/x': '.*README\.md' is not"),
        ("{tmp}/README.md", [], r"--out: '.*README\.md' is a file; expected a directory"),
        ("", [], r"--out: empty path"),
        ("{tmp}/o", ["--record", "/proc/x.rrd"], r"--record: cannot create '/proc/x\.rrd'"),
        ("{tmp}/o", ["--record", "{tmp}/README.md/x.rrd"], r"--record: cannot create"),
    ],
)
def test_bad_output_paths_fail_before_the_first_step(
    tmp_path, capsys, no_episode, out, extra, message
):
    if "/proc" in extra and not Path("/proc").is_dir():
        extra = ["--record", "{tmp}/README.md/y.rrd"]
    write(tmp_path / "README.md", "x")
    m = write(tmp_path / "box.csv", BOX)
    args = ["episode", "--map", str(m), "--start-at", "1,1", "--out", out, *extra, *FAST]
    rc, _, err = run_cli(capsys, *[a.replace("{tmp}", str(tmp_path)) for a in args])
    assert rc == 2
    assert re.search(message, one_error_line(err))
    assert not (tmp_path / "o").exists()


# 4. episodes that did not explore the map are reported and flagged ----------------------

DOOR = (
    BOX.replace("5,0,5,4", "10,0,10,4")
    .replace("5,4,0,4", "10,4,0,4")
    .replace("0,0,5,0", "0,0,10,0")
)
DOOR += "6,0,6,1.9\n6,2.0,6,4\n"  # a 0.1 m door: the grid closes it


def test_a_door_the_grid_closes_is_warned_reported_and_flagged(tmp_path, capsys):
    m = write(tmp_path / "door.csv", DOOR)
    out = tmp_path / "ep"
    rc, _, err = run_cli(
        capsys,
        "episode",
        "--map",
        str(m),
        "--start-at",
        "1,1",
        "--out",
        str(out),
        "--tag",
        "start=0",
        *FAST,
    )
    assert rc == 0 and "darepro: warning: the episode ended knowing 100.0% of the start's" in err
    doc = read_result(out / "result.json")
    assert doc["termination"] == "no_reachable_frontier" and doc["known_interior_fraction"] == 1.0
    assert doc["known_start_component_fraction"] == 1.0
    assert 0.3 < doc["known_whole_interior_fraction"] < 0.7 and doc["explored"] is False
    validate_result(doc, "r")
    rc, _, err = run_cli(capsys, "aggregate", str(out), "--out", str(tmp_path / "e.csv"))
    assert rc == 0 and "1 of 1 episodes did not finish" in err
    assert "False" in (tmp_path / "e.csv").read_text().splitlines()[1].split(",")

    world = load_world(m)
    starts = np.array([world.frame.cell_of((1.0, 1.0))])
    info = map_info(world, starts)
    assert len(info.pockets) == 1 and info.pockets[0].xy_m[0] > 6
    assert len(info.grid_gaps) == 1 and info.grid_gaps[0].parts == 2


def test_map_info_lists_a_sealed_pocket(tmp_path, capsys):
    pocket = "0,0,10,0\n10,0,10,10\n10,10,0,10\n0,10,0,0\n6,6,8,6\n8,6,8,8\n8,8,6,8\n6,8,6,6\n"
    m = write(tmp_path / "pocket.csv", pocket)
    write(tmp_path / "pocket.starts.csv", "x_m,y_m\n1.125,1.125\n")
    rc, out, _ = run_cli(capsys, "map-info", str(m))
    assert rc == 0 and "pockets           1 part(s) of the interior that no start reaches" in out
    assert "  2.25 m² (36 cells) at x=6.375, y=6.375" in out


def test_the_committed_maps_have_no_pockets_narrow_places_or_grid_gaps():
    world = load_world(MAZE)
    from darepro.world.starts import start_cells

    info = map_info(world, start_cells(world, MAZE))
    assert info.pockets == () and info.grid_gaps == () and info.narrow == ()


# 5. a killed run's temporary files are swept when the same job starts again -------------


def test_orphan_temporary_files_are_swept_at_the_next_start(tmp_path, capsys):
    m = write(tmp_path / "box.csv", BOX)
    out = tmp_path / "ep"
    orphans = [
        write(out / ".result.json.k3j4h5.tmp", "{"),
        write(tmp_path / "rec" / ".ep.rrd.0123456789ab.part", b"\0"),
    ]
    other = write(out / ".notes.txt.k3j4h5.tmp", "kept")
    rec = tmp_path / "rec" / "ep.rrd"
    pytest.importorskip("rerun")
    args = [
        "episode",
        "--map",
        str(m),
        "--start-at",
        "1,1",
        "--out",
        str(out),
        "--record",
        str(rec),
    ]
    rc, _, err = run_cli(capsys, *args, *FAST)
    assert rc == 0, err
    assert not any(p.exists() for p in orphans) and other.exists()
    assert err.count("left by a killed run") == 2
    assert (out / "result.json").is_file() and rec.is_file()


def test_the_docs_document_recovery_after_a_hard_kill():
    readme = (ROOT / "docs" / "workflow.md").read_text()
    assert "snakemake --cores 2 --unlock" in readme and "--rerun-incomplete" in readme


# 6. numbers are ASCII decimal floats; lines end at \n only ------------------------------


@pytest.mark.parametrize(
    "text", ["5_0", "\uff15", "\u0663", "0x10", "1e", "--1", "\u00a01", "1d0", ""]
)
def test_only_ascii_decimal_numbers_parse(text):
    assert parse_number(text) is None


@pytest.mark.parametrize("text", ["1", "-2.5", "+.5", "3.", "1e-3", "2E+2", " 7\t", "inf", "nan"])
def test_ascii_decimal_numbers_parse_like_float(text):
    value = parse_number(text)
    assert value is not None and (math.isnan(value) or value == float(text))


def test_5_0_is_not_fifty(tmp_path):
    with pytest.raises(MapFileError, match=r"m\.csv:2: field 1 is not a number: '5_0'"):
        read_segments(write(tmp_path / "m.csv", "0,0,5,0\n5_0,0,5,4\n"))


@pytest.mark.parametrize("ch", ["\f", "\v", "\u2028", "\x85", "\x1c"])
def test_control_characters_in_comments_do_not_split_lines(tmp_path, ch):
    text = BOX + f"# note{ch}9,9,9,9\n1,1,x,2\n"
    with pytest.raises(MapFileError, match=r"m\.csv:6: field 3 is not a number: 'x'"):
        read_segments(write(tmp_path / "m.csv", text))
    walls = read_segments(write(tmp_path / "n.csv", BOX + f"# note{ch}9,9,9,9\n"))
    assert len(walls) == 4


def test_crlf_files_read_like_lf_files(tmp_path):
    a = read_segments(write(tmp_path / "a.csv", BOX))
    b = read_segments(write(tmp_path / "b.csv", BOX.replace("\n", "\r\n")))
    assert a.digest() == b.digest()


# 7. memory and crash inputs elsewhere --------------------------------------------------


def alias_bomb() -> str:
    """``seed: [...]`` whose last item expands to 9**9 strings (a 1 KB file)."""
    items = ['&a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for k in range(8):
        items.append(f"&{chr(98 + k)} [" + ",".join([f"*{chr(97 + k)}"] * 9) + "]")
    return "seed: [" + ", ".join(items) + "]\n"


def test_a_yaml_alias_bomb_ends_in_a_short_error_at_once(tmp_path):
    bomb = write(tmp_path / "b.yaml", alias_bomb())
    assert bomb.stat().st_size < 1100
    t0 = time.process_time()
    with pytest.raises(ConfigError, match=r"b\.yaml\.seed: expected an integer, got \[") as info:
        load_episode_config(bomb)
    assert time.process_time() - t0 < 5 and len(str(info.value)) < 400


def test_an_error_never_quotes_a_line_of_millions_of_fields(tmp_path):
    m = write(tmp_path / "m.csv", BOX + ",".join(["1"] * 5_000_000) + "\n")
    with pytest.raises(MapFileError) as info:
        read_segments(m)
    assert "m.csv:5: expected 4 comma-separated numbers" in str(info.value)
    assert "got 5000000 field(s)" in str(info.value) and len(str(info.value)) < 400


def test_repeated_yaml_keys_are_refused(tmp_path):
    cfg = write(tmp_path / "c.yaml", "seed: 1\nsensor: {n_rays: 360, n_rays: 720}\n")
    with pytest.raises(
        ConfigError, match=r"c\.yaml:2: .*key 'n_rays' appears twice \(lines 2 and 2\)"
    ):
        load_episode_config(cfg)
    cfg = write(tmp_path / "d.yaml", "seed: 1\nmax_steps: 5\nseed: 2\n")
    with pytest.raises(ConfigError, match=r"key 'seed' appears twice \(lines 1 and 3\)"):
        load_episode_config(cfg)


def test_a_binary_starts_file_is_a_clear_error(tmp_path):
    m = write(tmp_path / "box.csv", BOX)
    s = write(tmp_path / "box.starts.csv", bytes(range(128, 256)))
    with pytest.raises(MapFileError, match=r"box\.starts\.csv: not a text file"):
        read_starts(s, load_world(m))


def test_repeated_segments_are_dropped_and_counted(tmp_path):
    m = write(tmp_path / "rep.csv", BOX * 10_000)
    walls = read_segments(m)
    assert len(walls) == 4 and walls.duplicates_dropped == 39_996
    assert walls.lines.tolist() == [1, 2, 3, 4]
    reversed_box = "".join(
        ",".join(r.split(",")[2:] + r.split(",")[:2]) + "\n" for r in BOX.split()
    )
    assert read_segments(write(tmp_path / "r.csv", BOX + reversed_box)).duplicates_dropped == 4
    info = map_info(load_world(m))
    assert info.n_segments == 4 and info.interior_cells > 0


def test_a_prediction_map_that_misses_the_truth_is_refused(tmp_path, capsys, no_episode):
    m = write(tmp_path / "box.csv", BOX)
    far = write(
        tmp_path / "far.csv",
        "".join(",".join(str(float(v) + 100) for v in r.split(",")) + "\n" for r in BOX.split()),
    )
    args = ["episode", "--map", str(m), "--prediction-map", str(far), "--start-at", "1,1"]
    rc, _, err = run_cli(capsys, *args, "--out", str(tmp_path / "o"), *FAST)
    assert rc == 2 and "far.csv: the walls (x 100 to 105" in one_error_line(err)
    assert "do not overlap the grid of the true map" in err


def test_the_cli_refuses_an_empty_aggregate_out(tmp_path, capsys, real_result):
    write(tmp_path / "r" / "result.json", json.dumps(real_result))
    rc, _, err = run_cli(capsys, "aggregate", str(tmp_path / "r"), "--out", "")
    assert rc == 2 and "--out: empty path" in one_error_line(err)


def test_the_issues_box_far_from_the_origin_is_flagged_as_not_explored(tmp_path, capsys):
    # its wall lies 0.7 mm from a cell edge: the conservative map cannot certify the cells
    ox, oy = -7817.894, -8697.249
    box = [(0, 0, 5, 0), (5, 0, 5, 5), (5, 5, 0, 5), (0, 5, 0, 0)]
    text = "\n".join(",".join(repr(v + (ox, oy)[i % 2]) for i, v in enumerate(s)) for s in box)
    m = write(tmp_path / "far.csv", text + "\n")
    out = tmp_path / "ep"
    args = ["episode", "--map", str(m), "--start-at=-7815.5,-8694.5", "--out", str(out)]
    rc, _, err = run_cli(capsys, *args, "--planner", "nf", "--quiet")
    doc = read_result(out / "result.json")
    assert rc == 0 and doc["termination"] == "no_reachable_frontier"
    assert doc["known_whole_interior_fraction"] < 0.99 and doc["explored"] is False
    assert "did not explore the map" in err


@pytest.mark.parametrize(
    ("picture", "message"),
    [
        ("{tmp}/README.md/x.png", r"--picture: cannot create '.*README\.md/x\.png'"),
        ("{tmp}/x.jpg", r"expected a file name ending in \.png, \.pdf or \.svg"),
        ("", r"expected a file name ending in"),
    ],
)
def test_map_info_checks_its_picture_path_before_reading_the_map(
    tmp_path, capsys, picture, message
):
    write(tmp_path / "README.md", "x")
    missing = tmp_path / "no-such-map.csv"  # the path check comes first
    rc, _, err = run_cli(
        capsys, "map-info", str(missing), "--picture", picture.replace("{tmp}", str(tmp_path))
    )
    assert rc == 2
    assert re.search(message, one_error_line(err))
