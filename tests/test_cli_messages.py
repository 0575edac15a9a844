"""What a first run prints: the episode's last lines, the compile notice, plain listings."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from catalogue import CATALOGUE
from darepro.cli import compile_notice, main
from darepro.cli.planners import plain_text
from darepro.cli.view import relay, viewer_line
from darepro.world.mapfile import write_segments


@pytest.fixture
def room_map(tmp_path):
    walls, _ = CATALOGUE["l_room_with_door"]()
    p = tmp_path / "room.csv"
    write_segments(p, walls)
    return p


def test_an_episode_ends_naming_its_files_and_how_to_open_the_recording(room_map, tmp_path, capsys):
    out, rrd = tmp_path / "ep", tmp_path / "my runs" / "ep.rrd"
    args = ["episode", "--map", str(room_map), "--out", str(out), "--quiet"]
    assert main([*args, "--record", str(rrd)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-2] == f"wrote {out / 'result.json'}"
    assert lines[-1] == f"recording: {rrd} (open it with: darepro view '{rrd}')"
    assert (out / "result.json").is_file() and rrd.is_file()
    assert main([*args]) == 0  # without --record, the result file is the last line
    assert capsys.readouterr().out.splitlines()[-1] == f"wrote {out / 'result.json'}"


def test_the_compile_notice_is_printed_once_before_the_first_episode(
    room_map, tmp_path, capsys, monkeypatch
):
    monkeypatch.setattr(compile_notice, "first_compile", lambda: True)
    assert main(["episode", "--map", str(room_map), "--out", str(tmp_path / "a"), "--quiet"]) == 0
    assert capsys.readouterr().err.count(compile_notice.NOTICE) == 1
    monkeypatch.setattr(compile_notice, "first_compile", lambda: False)
    assert main(["episode", "--map", str(room_map), "--out", str(tmp_path / "b"), "--quiet"]) == 0
    assert compile_notice.NOTICE not in capsys.readouterr().err


def test_the_progress_bar_starts_after_the_step_that_compiles(
    room_map, tmp_path, capsys, monkeypatch
):
    """The kernels compile in the first step: the bar opens after it, so its time and rate
    are the episode's own, and a line between the notice and the bar says how long it took."""
    import time

    from darepro.cli.episode import Progress
    from darepro.world import load_world

    world = load_world(room_map)
    first = Progress(world, disable=True, compiling=time.perf_counter())
    assert first._bar is None  # nothing runs the bar's clock while the first step compiles
    assert Progress(world, disable=True)._bar is not None  # later episodes: at once
    monkeypatch.setattr(compile_notice, "first_compile", lambda: True)
    assert main(["episode", "--map", str(room_map), "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    notice, compiled = err.index(compile_notice.NOTICE), err.index("darepro: compiled in ")
    assert notice < compiled < err.index("exploring:")


def test_an_empty_kernel_cache_counts_as_a_first_compile(tmp_path):
    """numba keeps its cache in NUMBA_CACHE_DIR when set: an empty one has no kernel yet."""
    code = "from darepro.cli.compile_notice import first_compile; print(first_compile())"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.stdout.strip() == "True", proc.stderr


def test_planners_lists_plain_text():
    proc = subprocess.run(
        [sys.executable, "-m", "darepro.cli", "planners"], capture_output=True, text=True
    )
    assert proc.returncode == 0
    assert "nf" in proc.stdout and "(eq. 5)" in proc.stdout
    assert "``" not in proc.stdout and not re.search(r":[a-z]+:`", proc.stdout)


def test_plain_text_keeps_the_words_of_cross_references():
    assert plain_text(":data:`~darepro.sim.episode.PHASES` and ``x``") == "PHASES and x"
    assert plain_text(":func:`darepro.run_episode`") == "darepro.run_episode"


def test_map_info_says_which_number_is_x_and_which_rows(capsys):
    assert main(["map-info", str(Path(__file__).parents[1] / "maps" / "maze.csv")]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^bbox_m +49 x 49 \(x by y\)$", out, re.M)
    assert re.search(r"^cells +204 rows \(y\) x 204 columns \(x\) of 0.25 m$", out, re.M)


def test_the_viewers_own_addresses_and_colours_are_not_passed_on():
    rerun = (
        "\x1b[2m2026-12-21T20:04:30Z\x1b[0m \x1b[32m INFO\x1b[0m re_sdk::web_viewer: Hosting a "
        "web-viewer at http://127.0.0.1:9090 - connect at http://127.0.0.1:9090?url=rerun%2B"
        "http%3A%2F%2Flocalhost%3A9876%2Fproxy\n"
    )
    assert viewer_line(rerun, terminal=False) is None
    assert viewer_line(rerun, terminal=True) is None
    loading = '\x1b[32m INFO\x1b[0m re_importer: Loading "ep.rrd"\n'
    assert viewer_line(loading, terminal=False) == ' INFO re_importer: Loading "ep.rrd"\n'
    assert viewer_line(loading, terminal=True) == loading


def test_the_viewer_output_is_relayed_without_addresses_or_control_codes(capfd):
    script = (
        "import sys; print('\\x1b[32mINFO\\x1b[0m loading'); "
        "print('hosting at http://localhost:9090', file=sys.stderr); sys.exit(3)"
    )
    assert relay([sys.executable, "-c", script], terminal=False) == 3
    err = capfd.readouterr().err
    assert err == "INFO loading\n"
