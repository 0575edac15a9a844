import json
import subprocess
import sys

import pytest

from catalogue import CATALOGUE
from darepro.cli import main
from darepro.world.mapfile import write_segments


@pytest.fixture
def room_map(tmp_path):
    walls, _ = CATALOGUE["l_room_with_door"]()
    p = tmp_path / "room.csv"
    write_segments(p, walls)
    return p


def test_episode_writes_result_json(room_map, tmp_path, capsys):
    out = tmp_path / "ep"
    assert (
        main(
            [
                "episode",
                "--map",
                str(room_map),
                "--planner",
                "nf",
                "--start",
                "1",
                "--seed",
                "2",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    doc = json.loads((out / "result.json").read_text())
    assert doc["termination"] == "no_reachable_frontier"
    assert doc["d_T_m"] > 0 and doc["steps"] > 0 and doc["plans"] > 0
    assert doc["config"]["seed"] == 2 and doc["config"]["planner"]["name"] == "nf"
    assert doc["start"]["index"] == 1
    assert len(doc["curves"]["distance_m"]) == doc["steps"] + 1
    assert set(doc["timings_s"]) >= {"sensing", "mapping", "planning", "total"}
    assert "d_T =" in capsys.readouterr().out


def test_start_at_uses_the_cell_containing_the_point(room_map, tmp_path):
    out = tmp_path / "ep"
    assert (
        main(
            [
                "episode",
                "--map",
                str(room_map),
                "--start-at",
                "2.3,5.9",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    doc = json.loads((out / "result.json").read_text())
    assert doc["start"]["xy_m"] == [2.375, 5.875]


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--planner", "nearest"], "unknown planner 'nearest'"),
        (["--start-at", "0,0"], "touches a wall"),
        (["--start-at=-0.6,-0.6"], "outside the walls"),
        (["--start-at", "1;2"], "expected X,Y in metres"),
        (["--start", "99"], "--start: 99 is out of range"),
        (["--max-steps", "0"], "max_steps: 0 is out of range"),
    ],
)
def test_bad_input_exits_nonzero_and_writes_nothing(room_map, tmp_path, capsys, args, match):
    out = tmp_path / "ep"
    assert main(["episode", "--map", str(room_map), "--out", str(out), "--quiet", *args]) == 2
    assert match in capsys.readouterr().err
    assert not out.exists()


def test_malformed_map_file_exits_nonzero(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0,1,1\n0,0,x,1\n")
    assert main(["episode", "--map", str(bad), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "bad.csv:2: field 3 is not a number" in capsys.readouterr().err


def test_console_script_runs(room_map, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "darepro.cli", "planners"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert {line.split()[0] for line in proc.stdout.splitlines()} >= {"nf", "da"}


def test_prediction_map_is_recorded(room_map, tmp_path):
    out = tmp_path / "ep"
    args = ["episode", "--map", str(room_map), "--prediction-map", str(room_map), "--out", str(out)]
    assert main([*args, "--quiet"]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["map"]["prediction_map"] == str(room_map)


def test_set_and_tag_options(room_map, tmp_path):
    out = tmp_path / "ep"
    args = ["episode", "--map", str(room_map), "--planner", "ig", "--out", str(out), "--quiet"]
    args += ["--set", "planner.params.lambda_m=-2", "--set", "prediction.c_p_cells=inf"]
    args += ["--set", "planner.params.gain=true", "--tag", "truth=room", "--tag", "note=x=y"]
    assert main(args) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["config"]["planner"]["params"]["lambda_m"] == -2.0
    assert doc["config"]["planner"]["params"]["gain"] == "true"
    assert doc["tags"] == {"truth": "room", "note": "x=y"}


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--set", "planner.params.lambda=2"], "unknown key 'lambda'"),
        (["--set", "sensor.n_rays=3"], "sensor.n_rays: 3 is out of range"),
        (["--set", "seed"], "expected KEY=VALUE"),
        (["--set", "seed.x=1"], "'seed' is not a section"),
        (["--tag", "novalue"], "--tag: expected KEY=VALUE"),
    ],
)
def test_bad_set_and_tag(room_map, tmp_path, capsys, args, match):
    out = tmp_path / "ep"
    base = ["episode", "--map", str(room_map), "--planner", "ig", "--out", str(out), "--quiet"]
    assert main([*base, *args]) == 2
    assert match in capsys.readouterr().err
    assert not out.exists()


def _comparable(doc):
    """A result document without what legitimately differs between two runs (timings)."""
    return {k: v for k, v in doc.items() if k not in ("timings_s", "curves")} | {
        "curves": {k: v for k, v in doc["curves"].items() if "time" not in k}
    }


def test_several_starts_in_one_process_equal_separate_runs(room_map, tmp_path):
    """``--start 0,2,3`` runs three episodes, each exactly as its own ``--start K`` would."""
    common = ["episode", "--map", str(room_map), "--planner", "da", "--quiet"]
    batch = tmp_path / "batch" / "s{start}"
    args = ["--start", "0,2,3", "--out", str(batch), "--tag", "start={start}"]
    assert main([*common, *args, "--record", str(batch / "recording.rrd")]) == 0
    for k in (0, 2, 3):
        alone = tmp_path / f"alone{k}"
        assert main([*common, "--start", str(k), "--out", str(alone), "--tag", f"start={k}"]) == 0
        got = json.loads((tmp_path / "batch" / f"s{k}" / "result.json").read_text())
        want = json.loads((alone / "result.json").read_text())
        assert got["start"]["index"] == k and got["tags"] == {"start": str(k)}
        assert _comparable(got) == _comparable(want)
        assert (tmp_path / "batch" / f"s{k}" / "recording.rrd").stat().st_size > 0
    assert sorted(p.name for p in (tmp_path / "batch").iterdir()) == ["s0", "s2", "s3"]


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--start", "0,1", "--out", "{o}"], "--out: '{o}' must contain {start}"),
        (
            ["--start", "0,1", "--out", "{o}/s{start}", "--record", "{o}/r.rrd"],
            "--record: '{o}/r.rrd' must contain {start}",
        ),
        (["--start", "0,99", "--out", "{o}/s{start}"], "--start: 99 is out of range"),
        (["--start", "0,0", "--out", "{o}/s{start}"], "distinct non-negative start indices"),
        (["--start", "0,x", "--out", "{o}/s{start}"], "comma-separated list"),
    ],
)
def test_bad_start_lists_exit_nonzero_and_run_nothing(room_map, tmp_path, capsys, args, match):
    out = tmp_path / "ep"
    args = [a.replace("{o}", str(out)) for a in args]
    try:
        code = main(["episode", "--map", str(room_map), "--quiet", *args])
    except SystemExit as exc:  # argparse rejects a malformed --start itself
        code = exc.code
    assert code == 2
    assert match.replace("{o}", str(out)) in capsys.readouterr().err
    assert not out.exists()
