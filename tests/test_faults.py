"""Nothing lost, nothing misread: outputs, recordings and images under faults.

One test (or a few) per case of a reliability probe run as a hostile user would: a second
run into a live run's outputs, a full disk (``ulimit -f``), output paths that cannot be
written (read-only as root without the file-permission capabilities, under a file, onto a
folder, too long, two outputs on one path), palette, CMYK and unusual PGM images, recording
under an address-space limit (``ulimit -v``), inputs beyond the memory and time budgets,
emptied or mismatched conformance traces, deep nesting and ``os._exit`` in a plugin.

The fast cases run in-process. Those that need a limit on a child process (address
space, file size, dropped capabilities) carry the ``limits`` marker; CI runs them with the
rest (``-m 'not limits'`` leaves them out locally).
"""

from __future__ import annotations

import ctypes
import errno
import gzip
import json
import os
import resource
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from darepro import address_space, outputs
from darepro.cli import main
from darepro.config import MAX_CONFIG_BYTES, MAX_NESTING, EpisodeConfig
from darepro.errors import MapFileError, OutputError
from darepro.output_paths import Output, check_outputs
from darepro.outputs import Staged, claim, live_and_dead, write_files
from darepro.world.mapfile import MAX_SEGMENTS, read_segments
from darepro.world.maps import import_raster
from darepro.world.raster import RasterOptions, read_raster
from darepro.world.truth import build_world

ROOT = Path(__file__).resolve().parents[1]
MAZE = ROOT / "maps" / "maze.csv"
TRACES = ROOT / "tests" / "reference" / "public-code"
PUBLIC = ROOT / "protocols" / "public_code.yaml"
BOX = "0,0,5,0\n5,0,5,4\n5,4,0,4\n0,4,0,0\n"
FAST = ["--planner", "nf", "--quiet", "--set", "sensor.max_range_m=1.5"]
GB_KB = 1_000_000  # ulimit -v 1000000: the "1 GB"


def write(path: Path, text: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def error_lines(err: str) -> list[str]:
    """The stderr of a refused command: one or more ``darepro: error:`` lines, no traceback."""
    lines = err.strip().splitlines()
    assert lines and all(line.startswith("darepro: error: ") for line in lines), err
    assert "Traceback" not in err
    return lines


def one_error_line(err: str) -> str:
    lines = error_lines(err)
    assert len(lines) == 1, err
    return lines[0]


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


# -- child processes under limits --------------------------------------------------------

CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH, CAP_FOWNER = 1, 2, 3
PR_CAPBSET_DROP = 24


def drop_file_capabilities() -> None:
    """In a child: drop the capabilities that let root ignore file permissions.

    As root, ``chmod 555`` protects nothing while ``CAP_DAC_OVERRIDE`` is effective; the
    probe ran without it (``capsh --drop=cap_dac_override,...``), and so do these tests.
    For a user without them this changes nothing.
    """
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH, CAP_FOWNER):
        libc.prctl(PR_CAPBSET_DROP, cap, 0, 0, 0)  # fails harmlessly without CAP_SETPCAP
    header = (ctypes.c_uint32 * 2)(0x20080522, 0)  # _LINUX_CAPABILITY_VERSION_3, this process
    data = (ctypes.c_uint32 * 6)()
    if libc.capget(header, data) == 0:
        mask = ~((1 << CAP_DAC_OVERRIDE) | (1 << CAP_DAC_READ_SEARCH) | (1 << CAP_FOWNER))
        for k in range(3):  # effective, permitted, inheritable of capabilities 0..31
            data[k] &= mask & 0xFFFFFFFF
        libc.capset(header, data)


def child(
    *argv: str,
    as_kb: int | None = None,
    fsize: int | None = None,
    caps: bool = True,
    timeout: float = 300,
    env: dict[str, str] | None = None,
) -> subprocess.CompletedProcess:
    """Run ``python ARGV`` in a child with the given limits (and, unless ``caps``, no
    file-permission capabilities)."""

    def preexec() -> None:
        if as_kb is not None:
            resource.setrlimit(resource.RLIMIT_AS, (as_kb * 1024, as_kb * 1024))
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
        if not caps:
            drop_file_capabilities()

    return subprocess.run(
        [sys.executable, *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=preexec,
        cwd=ROOT,
        env=env,
        check=False,
    )


def darepro(*argv: str, **limits) -> subprocess.CompletedProcess:
    return child("-m", "darepro.cli", *[str(a) for a in argv], **limits)


# 1. every output written beside its target and renamed; a command's outputs together ----


def test_a_picture_that_fails_to_write_leaves_the_old_one(tmp_path, capsys, monkeypatch):
    old = write(tmp_path / "x.png", b"old picture")

    def full(self, data):
        raise self.error("cannot write", OSError(errno.ENOSPC, "No space left on device"))

    monkeypatch.setattr(Staged, "write_bytes", full)
    for argv in (["show-map", MAZE, "--out", old], ["map-info", MAZE, "--picture", old]):
        rc, _, err = run_cli(capsys, *argv)
        assert rc == 2
        line = one_error_line(err)
        assert "cannot write" in line and "no space left" in line and "is unchanged" in line
        assert old.read_bytes() == b"old picture"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]


def test_files_written_together_all_change_or_none(tmp_path, monkeypatch):
    a, b = write(tmp_path / "a.csv", "old a"), write(tmp_path / "b.csv", "old b")
    real = os.replace
    calls = []

    def second_fails(src, dst):
        calls.append(dst)
        if len(calls) == 2:
            raise OSError(errno.EIO, "Input/output error")
        real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", second_fails)
    with pytest.raises(OutputError, match=r"b\.csv: Input/output error"):
        write_files([(a, b"new a"), (b, b"new b")])
    monkeypatch.setattr(outputs.os, "replace", real)
    assert (a.read_text(), b.read_text()) == ("old a", "old b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv"]
    write_files([(a, b"new a"), (b, b"new b")])
    assert (a.read_text(), b.read_text()) == ("new a", "new b")


def image_map(path: Path, rows: int = 60, cols: int = 80) -> Path:
    """A room drawn as a grey image (walls 0, free 254), 0.1 m a pixel."""
    g = np.full((rows, cols), 254, np.uint8)
    g[:3], g[-3:], g[:, :3], g[:, -3:] = 0, 0, 0, 0
    g[20:40, 30:33] = 0
    Image.fromarray(g, "L").save(path)
    return path


def test_import_map_new_starts_writes_map_and_starts_or_neither(tmp_path, capsys):
    img = image_map(tmp_path / "room.png")
    out = tmp_path / "out" / "room.csv"
    (tmp_path / "out" / "room.starts.csv").mkdir(parents=True)  # the starts' place is taken
    rc, _, err = run_cli(
        capsys, "import-map", img, "--resolution", "0.1", "--out", out, "--new-starts"
    )
    assert rc == 2 and "room.starts.csv' is a directory" in one_error_line(err)
    assert not out.exists()
    (tmp_path / "out" / "room.starts.csv").rmdir()
    rc, _, err = run_cli(
        capsys, "import-map", img, "--resolution", "0.1", "--out", out, "--new-starts"
    )
    assert rc == 0, err
    assert out.is_file() and (tmp_path / "out" / "room.starts.csv").is_file()


def test_make_map_and_make_clutter_write_map_and_starts_together(tmp_path, capsys):
    out = tmp_path / "maze.csv"
    (tmp_path / "maze.starts.csv").mkdir()
    rc, _, err = run_cli(capsys, "make-map", "maze", "--out", out)
    assert rc == 2 and "maze.starts.csv' is a directory" in one_error_line(err)
    assert not out.exists()
    (tmp_path / "maze.starts.csv").rmdir()
    assert run_cli(capsys, "make-map", "maze", "--out", out)[0] == 0
    assert out.read_text() == MAZE.read_text()  # the same bytes as the committed maze
    clutter = tmp_path / "c.csv"
    rc, _, err = run_cli(
        capsys, "make-clutter", "--map", out, "--start", "0", "--role", "truth", "--out", clutter
    )
    assert rc == 0, err
    assert (tmp_path / "c.starts.csv").read_text() == (tmp_path / "maze.starts.csv").read_text()


# 2. a run never removes another live run's files; two runs into one --out ----------------

HOLDER = textwrap.dedent(
    """
    import sys, time
    from darepro.outputs import claim
    staged, _ = claim(sys.argv[1], "--out")
    print(staged.path, flush=True)
    time.sleep(60)
    """
)


@pytest.fixture
def live_run(tmp_path):
    """A live process holding ``OUT/result.json`` staged, as a running episode does."""
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(out / "result.json")],
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    assert proc.stdout is not None
    part = Path(proc.stdout.readline().strip())
    assert part.is_file()
    yield out, part, proc
    proc.kill()
    proc.wait()


def test_a_second_run_into_a_live_runs_out_is_refused_and_removes_nothing(
    tmp_path, capsys, live_run
):
    out, part, proc = live_run
    m = write(tmp_path / "box.csv", BOX)
    rc, _, err = run_cli(capsys, "episode", "--map", m, "--start-at", "1,1", "--out", out, *FAST)
    assert rc == 2
    line = one_error_line(err)
    assert f"another darepro run (process {proc.pid}" in line and "--out" in line
    assert part.is_file() and not (out / "result.json").exists()
    assert live_and_dead(out / "result.json") == ([part], [])


def test_a_killed_runs_leftovers_are_swept_and_a_live_ones_are_not(tmp_path, live_run):
    out, part, proc = live_run
    proc.kill()
    proc.wait()  # now a killed run's leftover: its lock is free, its process gone
    assert live_and_dead(out / "result.json") == ([], [part])
    mine, removed = claim(out / "result.json", "--out")
    assert removed == [part] and not part.exists()
    assert live_and_dead(out / "result.json") == ([mine.path], [])
    mine.discard()


def test_a_temporary_file_of_a_running_process_counts_as_live_without_its_lock(tmp_path):
    # the moment between creating a file and locking it: the owner's process decides
    target = tmp_path / "r.json"
    name = f"{outputs.temp_prefix(target)}{outputs.owner_tag()}.0123abcd.tmp"
    write(tmp_path / name, "")
    assert live_and_dead(target) == ([tmp_path / name], [])


@pytest.mark.limits
def test_two_recorded_episodes_into_one_out_the_second_is_refused(tmp_path):
    """The probe's case 1: the first run keeps its recording and result."""
    out, rec = tmp_path / "out", tmp_path / "rec.rrd"
    first = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "darepro.cli",
            "episode",
            "--map",
            str(MAZE),
            "--planner",
            "da",
            "--out",
            str(out),
            "--record",
            str(rec),
            "--quiet",
        ],
        cwd=ROOT,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".rec.rrd.*.part")) and time.monotonic() < deadline:
        time.sleep(0.1)
    second = darepro(
        "episode", "--map", MAZE, "--planner", "nf", "--out", out, "--record", rec, "--quiet"
    )
    assert second.returncode == 2
    assert "another darepro run" in one_error_line(second.stderr)
    _, err = first.communicate(timeout=600)
    assert first.returncode == 0, err
    assert (
        rec.is_file()
        and json.loads((out / "result.json").read_text())["config"]["planner"]["name"] == "da"
    )


# 3. every command checks all its output paths first, one line each ----------------------

LONG = "x" * 300


def writers(tmp: Path, bad: str) -> list[list[str]]:
    """Every command that writes, with ``bad`` as its output (a path or a folder)."""
    img = image_map(tmp / "room.png") if not (tmp / "room.png").exists() else tmp / "room.png"
    return [
        ["import-map", str(img), "--resolution", "0.1", "--out", f"{bad}.csv"],
        ["export-map", str(MAZE), "--resolution", "0.1", "--out", f"{bad}.yaml"],
        ["show-map", str(MAZE), "--out", f"{bad}.png"],
        ["make-map", "maze", "--out", f"{bad}.csv"],
        [
            "make-clutter",
            "--map",
            str(MAZE),
            "--start",
            "0",
            "--role",
            "truth",
            "--out",
            f"{bad}.csv",
        ],
        ["map-info", str(MAZE), "--picture", f"{bad}.png"],
        ["episode", "--map", str(MAZE), "--out", bad, "--quiet"],
        ["episode", "--map", str(MAZE), "--out", str(tmp / "e"), "--record", f"{bad}.rrd"],
        ["write-config", "{}", "--out", f"{bad}.yaml"],
        ["snapshot", "--map", str(MAZE), "--step", "1", "--out", f"{bad}.npz"],
        ["init-experiment", bad, "--map", str(MAZE)],
    ]


@pytest.mark.parametrize("kind", ["under a file", "too long", "a directory"])
def test_every_writer_refuses_a_bad_output_before_any_work(tmp_path, capsys, kind):
    write(tmp_path / "file", "x")
    for argv in writers(tmp_path, "PLACEHOLDER"):
        target = next(a for a in argv if "PLACEHOLDER" in a)
        suffix = target.removeprefix("PLACEHOLDER")
        if kind == "under a file":
            bad = str(tmp_path / "file" / "x") + suffix
        elif kind == "too long":
            bad = str(tmp_path / LONG) + suffix
        else:
            bad = str(tmp_path / f"dir{suffix}")
            Path(bad).mkdir(exist_ok=True)
            held = {"episode": "result.json", "init-experiment": "config.yaml"}.get(argv[0])
            if held and "--record" not in argv:  # a directory is wanted, not one in the
                (Path(bad) / held).mkdir(exist_ok=True)  # place of a file it will hold
        before = sorted(p.name for p in tmp_path.iterdir())
        t0 = time.perf_counter()
        rc, _, err = run_cli(capsys, *[bad if a == target else a for a in argv])
        assert rc == 2, (argv, err)
        line = error_lines(err)[0]
        want = {
            "under a file": "is not a directory",
            "too long": "the file system allows at most",
            "a directory": "exists; expected a folder"
            if argv[0] == "init-experiment"
            else "is a directory",
        }[kind]
        assert want in line, (argv, line)
        assert sorted(p.name for p in tmp_path.iterdir()) == before, argv
        assert time.perf_counter() - t0 < 5, argv


def test_two_outputs_on_one_path_are_refused_before_the_episode(tmp_path, capsys):
    for argv in (
        ["--out", tmp_path / "a.rrd", "--record", tmp_path / "a.rrd"],
        ["--out", tmp_path / "d", "--record", tmp_path / "d" / "result.json"],
    ):
        rc, _, err = run_cli(capsys, "episode", "--map", MAZE, *argv, "--quiet")
        assert rc == 2
        assert "name the same path" in one_error_line(err) or "must end in .rrd" in err
    assert list(tmp_path.iterdir()) == []


def test_check_outputs_reports_every_problem_one_line_each(tmp_path):
    write(tmp_path / "f", "x")
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputError) as exc:
        check_outputs(
            [
                Output("--a", tmp_path / "f" / "x.csv"),
                Output("--b", tmp_path / "d"),
                Output("--c", tmp_path / LONG),
                Output("--d", tmp_path / "same.csv"),
                Output("--e", tmp_path / "same.csv"),
                Output("--f", tmp_path / "in.csv"),
            ],
            inputs=[tmp_path / "in.csv"],
        )
    lines = exc.value.lines()
    assert len(lines) == 5 and all("\n" not in line for line in lines)
    assert [line.split(":")[0] for line in lines[:3]] == ["--a", "--b", "--c"]
    assert "--d and --e name the same path" in lines[3]
    assert "--f" in lines[4] and "is also an input" in lines[4]


@pytest.mark.limits
def test_read_only_folders_are_refused_as_root_without_file_capabilities(tmp_path):
    """The probe dropped CAP_DAC_OVERRIDE, so that chmod 555 protects as for a user."""
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        probe = child("-c", f"open({str(ro / 'x')!r}, 'w')", caps=False)
        assert probe.returncode != 0 and "PermissionError" in probe.stderr, (
            "dropping the file capabilities did not make the folder read-only"
        )
        script = textwrap.dedent(
            """
            import contextlib, io, json, sys
            from darepro.cli import main
            out = []
            for argv in json.loads(sys.argv[1]):
                err = io.StringIO()
                with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                    rc = main(argv)
                out.append([rc, err.getvalue()])
            print(json.dumps(out))
            """
        )
        cases = writers(tmp_path, str(ro / "x"))
        proc = child("-c", script, json.dumps(cases), caps=False)
        assert proc.returncode == 0, proc.stderr
        for argv, (rc, err) in zip(cases, json.loads(proc.stdout), strict=True):
            assert rc == 2, (argv, err)
            assert "is not writable (Permission denied)" in error_lines(err)[0], (argv, err)
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


FULL_DISK = [
    (["show-map", MAZE, "--out", "OLD.png"], "OLD.png"),
    (["map-info", MAZE, "--picture", "OLD.png"], "OLD.png"),
    (["export-map", MAZE, "--resolution", "0.02", "--out", "OLD.pgm"], "OLD.pgm"),
    (["make-map", "cave", "--out", "OLD.csv"], "OLD.csv"),
    (["episode", "--map", MAZE, "--out", "OUT", "--quiet", "--max-steps", "50"], None),
]


@pytest.mark.limits
@pytest.mark.parametrize(("argv", "old"), FULL_DISK, ids=[a[0][0] for a in FULL_DISK])
def test_a_full_disk_ends_in_one_line_naming_the_file_with_the_old_file_intact(tmp_path, argv, old):
    if old is not None:
        write(tmp_path / old, b"old" * 10_000)  # 30 KB: over the limit below
    argv = [
        str(a).replace("OLD", str(tmp_path / "old")).replace("OUT", str(tmp_path / "o"))
        for a in argv
    ]
    if old is not None:
        (tmp_path / old).rename(tmp_path / ("old" + Path(old).suffix))
    limit = 2_000 if argv[0] == "episode" else 20_480  # ulimit -f 2 and ulimit -f 20
    proc = darepro(*argv, fsize=limit)
    assert proc.returncode == 2, proc.stderr
    line = one_error_line(proc.stderr)
    assert f"file too large for the file-size limit (ulimit -f {limit // 1024}" in line
    if old is not None:
        kept = tmp_path / ("old" + Path(old).suffix)
        assert kept.read_bytes() == b"old" * 10_000 and "is unchanged" in line
    left = [p.name for p in tmp_path.rglob("*") if p.name.startswith(".")]
    assert left == [], left


@pytest.mark.limits
def test_a_disk_that_fills_during_a_recording_keeps_the_old_recording_and_result(tmp_path):
    out, rec = tmp_path / "o", tmp_path / "r.rrd"
    write(rec, b"old recording")
    write(out / "result.json", "{}")
    proc = darepro("episode", "--map", MAZE, "--out", out, "--record", rec, "--quiet",
                   fsize=2 << 20)  # fmt: skip
    assert proc.returncode == 2, proc.stderr[-2000:]
    line = one_error_line(proc.stderr)
    assert "--record: cannot write" in line and "(ulimit -f 2048" in line
    assert rec.read_bytes() == b"old recording" and (out / "result.json").read_text() == "{}"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["o", "r.rrd", "result.json"]


@pytest.mark.limits
def test_import_map_on_a_full_disk_keeps_the_old_map_and_its_starts(tmp_path, capsys):
    assert run_cli(capsys, "export-map", MAZE, "--resolution", "0.05", "--out",
                   tmp_path / "maze.yaml")[0] == 0  # fmt: skip
    old = write(tmp_path / "m.csv", "0,0,1,1\n")
    proc = darepro("import-map", tmp_path / "maze.yaml", "--out", old, fsize=20_480)
    assert proc.returncode == 2
    assert "m.csv: file too large for the file-size limit" in one_error_line(proc.stderr)
    assert old.read_text() == "0,0,1,1\n" and not (tmp_path / "m.starts.csv").exists()


@pytest.mark.limits
def test_a_full_disk_refuses_a_recording_at_start(tmp_path):
    proc = darepro(
        "episode",
        "--map",
        MAZE,
        "--out",
        tmp_path / "o",
        "--record",
        tmp_path / "r.rrd",
        "--quiet",
        fsize=20_480,
    )
    assert proc.returncode == 2
    line = one_error_line(proc.stderr)
    assert "the file-size limit is ulimit -f 20" in line and "a recording needs" in line
    assert list(tmp_path.iterdir()) == []


# 4. images decoded as map_server decodes them -------------------------------------------


def grey_room() -> np.ndarray:
    g = np.full((60, 80), 254, np.uint8)
    g[:3], g[-3:], g[:, :3], g[:, -3:] = 0, 0, 0, 0
    g[20:40, 30:33] = 0  # a wall inside
    return g


def walls_of(path: Path) -> list[list[float]]:
    return import_raster(path, RasterOptions(resolution_m=0.1)).walls.segments.tolist()


def palette_image(g: np.ndarray, bits: int = 8, transparent: int | None = None) -> Image.Image:
    """``g`` as a palette image whose index order is not its brightness order."""
    idx = np.where(g == 0, 2, np.where(g == 254, 0, 1)).astype(np.uint8)
    im = Image.fromarray(idx, "P")
    im.putpalette([254, 254, 254, 205, 205, 205, 0, 0, 0])
    if transparent is not None:
        alpha = [255, 255, 255]
        alpha[transparent] = 0
        im.info["transparency"] = bytes(alpha)
    return im


@pytest.mark.parametrize("bits", [8, 4, 2])
def test_a_palette_png_reads_through_its_palette(tmp_path, bits):
    g = grey_room()
    Image.fromarray(g, "L").save(tmp_path / "grey.png")
    palette_image(g).save(tmp_path / "p.png", bits=bits)
    assert Image.open(tmp_path / "p.png").mode == "P"
    assert walls_of(tmp_path / "p.png") == walls_of(tmp_path / "grey.png")
    room = import_raster(tmp_path / "p.png", RasterOptions(resolution_m=0.1))
    assert room.free_area_m2 == pytest.approx(7.4 * 5.4 - 0.3 * 2.0)  # the inner wall
    # read as their indices (0 white, 2 black, as the probe found), there would be no room
    Image.fromarray(np.asarray(Image.open(tmp_path / "p.png")), "L").save(tmp_path / "idx.png")
    with pytest.raises(MapFileError, match="no free pixels"):
        walls_of(tmp_path / "idx.png")


def test_a_palette_pngs_transparency_counts_as_map_server_counts_it(tmp_path):
    # the outside drawn in a transparent white: unknown (so wall) to map_server, whose
    # trinary mode averages the opacity in with the colour; as if drawn in grey 205
    g = grey_room()
    grey = np.full((70, 90), 205, np.uint8)
    grey[5:65, 5:85] = g
    Image.fromarray(grey, "L").save(tmp_path / "unknown.png")
    idx = np.full((70, 90), 1, np.uint8)  # index 1: transparent white
    idx[5:65, 5:85] = np.where(g == 0, 2, 0)
    im = Image.fromarray(idx, "P")
    im.putpalette([254, 254, 254, 254, 254, 254, 0, 0, 0])
    im.save(tmp_path / "trns.png", transparency=bytes([255, 0, 255]))
    values = read_raster(tmp_path / "trns.png", RasterOptions(resolution_m=0.1)).values
    assert (values[0] == -1).all() and values[35, 45] == 0  # unknown outside, free inside
    assert walls_of(tmp_path / "trns.png") == walls_of(tmp_path / "unknown.png")


def test_a_cmyk_image_reads_as_the_colours_it_shows(tmp_path):
    g = grey_room()
    Image.fromarray(g, "L").save(tmp_path / "grey.png")
    Image.fromarray(g, "L").convert("CMYK").save(tmp_path / "cmyk.tif")
    shutil.move(tmp_path / "cmyk.tif", tmp_path / "cmyk.png")  # a CMYK image named .png
    assert Image.open(tmp_path / "cmyk.png").mode == "CMYK"
    assert walls_of(tmp_path / "cmyk.png") == walls_of(tmp_path / "grey.png")


def test_plain_pgm_fields_of_any_width_and_comments_anywhere_in_the_header(tmp_path):
    g = grey_room()
    Image.fromarray(g, "L").save(tmp_path / "grey.png")
    rows = "\n".join(" ".join(f"{v:09d}" for v in row) for row in g)  # 9-digit fields
    write(tmp_path / "wide.pgm", f"P2\n# a comment\n80 # width\n60\n255\n{rows}\n")
    write(tmp_path / "p5.pgm", b"P5#made by hand\n80 60#size\n# maxval next\n255\n" + g.tobytes())
    for name in ("wide.pgm", "p5.pgm"):
        assert walls_of(tmp_path / name) == walls_of(tmp_path / "grey.png"), name


# 5. recording under a memory limit ------------------------------------------------------


@pytest.mark.limits
def test_a_recorded_episode_runs_under_1_gb(tmp_path):
    proc = darepro(
        "episode",
        "--map",
        MAZE,
        "--planner",
        "ig",
        "--out",
        tmp_path / "o",
        "--record",
        tmp_path / "o" / "r.rrd",
        "--quiet",
        as_kb=GB_KB,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / "o" / "result.json").is_file() and (tmp_path / "o" / "r.rrd").is_file()


@pytest.mark.limits
@pytest.mark.parametrize("kb", [600_000, 850_000])
def test_a_recording_that_cannot_fit_is_refused_at_start_saying_what_it_needs(tmp_path, kb):
    # 600 MB: below what darepro and Rerun load; 850 MB: the office's grid does not fit
    t0 = time.monotonic()
    proc = darepro(
        "episode",
        "--map",
        ROOT / "maps" / "office.csv",
        "--planner",
        "ig",
        "--out",
        tmp_path / "o",
        "--record",
        tmp_path / "r.rrd",
        "--quiet",
        as_kb=kb,
    )
    assert proc.returncode == 2, proc.stderr[-2000:]
    line = one_error_line(proc.stderr)
    assert "--record: a recorded episode" in line and "MB of address space" in line
    assert f"ulimit -v {kb}" in line and "leave out --record" in line
    assert list(tmp_path.iterdir()) == [] and time.monotonic() - t0 < 30


def test_the_limit_settings_turn_off_what_reserves_address_space(monkeypatch):
    monkeypatch.setattr(address_space, "memory_limits", lambda: [])
    for key in address_space.ENVIRONMENT:
        monkeypatch.delenv(key, raising=False)
    assert address_space.limit_reservations() is False
    assert not any(k in os.environ for k in address_space.ENVIRONMENT)
    monkeypatch.setattr(address_space, "memory_limits", lambda: [("ulimit -v 9", 9 << 20)])
    monkeypatch.setenv("TOKIO_WORKER_THREADS", "3")  # the user's own choice stays
    assert address_space.limit_reservations() is True
    assert os.environ["MIMALLOC_ARENA_RESERVE"] == "0" and os.environ["TOKIO_WORKER_THREADS"] == "3"


def test_the_workflow_asks_for_the_memory_a_recorded_episode_was_measured_to_need():
    docs = (ROOT / "docs" / "workflow.md").read_text()
    for rule in ("episodes.smk", "user.smk", "ablation.smk"):
        text = (ROOT / "workflow" / "rules" / rule).read_text()
        assert "mem_mb=EPISODE_MEM_MB" in text, rule
    common = (ROOT / "workflow" / "rules" / "common.smk").read_text()
    mem = int(common.split("EPISODE_MEM_MB = ")[1].split()[0])
    table = docs.split("<!-- record-peaks -->")[1].split("\n\n")[0].strip().splitlines()
    peaks = [float(row.split("|")[3]) for row in table[2:]]
    assert len(peaks) == 14 and mem >= 1.2 * max(peaks), (mem, peaks)
    assert f"mem_mb={mem}" in docs


# 6. input sizes bound memory and time ---------------------------------------------------


def test_a_million_segment_map_is_refused_in_under_a_second(tmp_path):
    lines = ["0,0,20,0", "20,0,20,20", "20,20,0,20", "0,20,0,0"]
    x = [f"{1 + k % 18 + (k % 997) / 1000:.6f}" for k in range(10**6)]  # 1 cm dashes
    lines += [f"{v},{5 + k % 9}.250000,{v}1,{5 + k % 9}.250000" for k, v in enumerate(x)]
    big = write(tmp_path / "dust.csv", "\n".join(lines) + "\n")
    assert big.stat().st_size > 30e6  # the probe's was 40 MB
    t0 = time.perf_counter()
    with pytest.raises(
        MapFileError, match=rf"1000004 segment lines; expected at most {MAX_SEGMENTS}"
    ):
        read_segments(big)
    assert time.perf_counter() - t0 < 1.0


def test_a_map_whose_segment_index_does_not_fit_the_limit_is_refused_with_the_numbers(
    monkeypatch,
):
    walls = read_segments(MAZE)
    cfg = EpisodeConfig()
    monkeypatch.setattr(address_space, "room_left_mb", lambda: 3.0)
    monkeypatch.setattr(address_space, "limit_text", lambda: "ulimit -v 500000")
    with pytest.raises(MapFileError, match=r"1013 wall segments need about 0\.1 million entries"):
        build_world(walls, cfg.grid, cfg.sensor.max_range_m)


@pytest.mark.parametrize("kind", ["pgm", "rgba"])
def test_a_4096_pixel_square_image_over_the_limit_is_refused_before_decoding(
    tmp_path, monkeypatch, kind
):
    n = 4096
    if kind == "pgm":
        path = write(tmp_path / "big.pgm", b"P5\n4096 4096\n255\n" + bytes(n * n))
    else:
        path = tmp_path / "big.png"
        Image.new("RGBA", (n, n), (254, 254, 254, 255)).save(path)
    monkeypatch.setattr(address_space, "room_left_mb", lambda: 600.0)
    monkeypatch.setattr(address_space, "limit_text", lambda: "ulimit -v 1000000")
    t0 = time.perf_counter()
    with pytest.raises(
        MapFileError,
        match=r"4096 x 4096 pixels \(16\.8 M\); turning it into "
        r"walls takes about 768 MB .* leaves 600 MB: at most 13\.1 M pixels",
    ):
        read_raster(path, RasterOptions(resolution_m=0.05))
    assert time.perf_counter() - t0 < 1.0


def _special_inputs(tmp_path: Path) -> dict[str, Path]:
    """Input names that point at a FIFO and at devices: no size to check, no end to read."""
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    links = {"zero.csv": "/dev/zero", "random.csv": "/dev/urandom", "zero.yaml": "/dev/zero"}
    out = {"fifo.csv": fifo}
    for name, target in links.items():
        (tmp_path / name).symlink_to(target)
        out[name] = tmp_path / name
    return out


@pytest.mark.parametrize("name", ["fifo.csv", "zero.csv", "random.csv", "zero.yaml"])
def test_a_map_that_is_a_fifo_or_a_device_is_refused_at_once(tmp_path, capsys, name):
    path = _special_inputs(tmp_path)[name]
    t0 = time.perf_counter()
    rc, _, err = run_cli(capsys, "map-info", path)
    assert rc == 2 and time.perf_counter() - t0 < 5.0
    kind = "a FIFO (named pipe)" if name.startswith("fifo") else "a character device"
    assert one_error_line(err).endswith(f"cannot read map file: is {kind}, not a regular file")


def test_a_config_starts_file_or_image_that_is_a_device_is_refused_at_once(tmp_path, capsys):
    special = _special_inputs(tmp_path)
    rc, _, err = run_cli(
        capsys, "episode", "--map", MAZE, "--config", special["zero.yaml"], "--out", tmp_path / "o"
    )
    assert rc == 2 and "cannot read config file: is a character device" in one_error_line(err)
    m = write(tmp_path / "room.csv", MAZE.read_text())
    (tmp_path / "room.starts.csv").symlink_to("/dev/zero")
    rc, _, err = run_cli(capsys, "episode", "--map", m, "--out", tmp_path / "o")
    assert rc == 2 and "cannot read start locations: is a character device" in one_error_line(err)
    y = write(
        tmp_path / "plan.yaml",
        "image: /dev/zero\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    rc, _, err = run_cli(capsys, "map-info", y)
    assert rc == 2 and "cannot read the image: is a character device" in one_error_line(err)
    assert not (tmp_path / "o").exists()


def test_a_config_file_over_its_bound_is_refused_before_it_is_parsed(tmp_path, capsys):
    big = write(tmp_path / "big.yaml", "seed: 1\n" + ("# " + "x" * 98 + "\n") * 11_000)
    assert big.stat().st_size > MAX_CONFIG_BYTES
    t0 = time.perf_counter()
    rc, _, err = run_cli(capsys, "episode", "--map", MAZE, "--config", big, "--out", tmp_path / "o")
    assert rc == 2 and time.perf_counter() - t0 < 5.0
    assert f"cannot read config file: larger than {MAX_CONFIG_BYTES} bytes" in one_error_line(err)


@pytest.mark.limits
def test_under_1_gb_a_4096_pixel_pgm_is_refused_at_once_by_the_command(tmp_path):
    big = write(tmp_path / "big.pgm", b"P5\n4096 4096\n255\n" + bytes([254]) * (4096 * 4096))
    proc = darepro("map-info", big, "--resolution", "0.05", as_kb=GB_KB)
    assert proc.returncode == 2
    assert "turning it into walls takes about 768 MB" in one_error_line(proc.stderr)


# 7. conformance validates a trace -------------------------------------------------------


def tampered(
    tmp_path: Path, *, plans: str | None = None, renumber: int = 0, shift: float = 0.0, **summary
) -> Path:
    """A copy of a trace with its summary changed, its plans replaced, or every plan's number
    raised by ``renumber``, or plan 0's position moved by ``shift`` metres."""
    t = tmp_path / "maze-nf-1"
    shutil.copytree(TRACES / "maze-nf-1", t)
    if renumber or shift:
        head, *rows = gzip.decompress((t / "plans.csv.gz").read_bytes()).decode().splitlines()
        cells = [r.split(",") for r in rows]
        for c in cells:
            c[0] = str(int(c[0]) + renumber)
        cells[0][1] = repr(float(cells[0][1]) + shift)
        plans = "\n".join([head, *(",".join(c) for c in cells)]) + "\n"
    if summary:
        doc = json.loads((t / "summary.json").read_text())
        doc.update(summary)
        (t / "summary.json").write_text(json.dumps(doc))
    if plans is not None:
        (t / "plans.csv.gz").write_bytes(gzip.compress(plans.encode()))
    return t


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"plans": ""}, r"plans\.csv\.gz: 0 rows; summary\.json says 1901 plans"),
        (
            {"plans": "x_m,y_m,goal_x_m,goal_y_m,distance_m,states\n"},
            r"plans\.csv\.gz: 0 rows; summary\.json says 1901 plans",
        ),
        ({"scale_m": 0}, r"summary\.json: scale_m 0\.0; expected a cell size > 0 m"),
        ({"scale_m": float("nan")}, r"scale_m nan; expected a cell size > 0 m"),
        (
            {"origin_m": [1.0, 2.0]},
            r"maze-nf-1: the trace's grid \(origin \(1\.0, 2\.0\), cells of 0\.25 m\) is not "
            r"the grid of its map",
        ),
        ({"start_m": [1e308, 5.0]}, r"summary\.json's start_m \[1e\+308, 5\.0\] is not the "
         r"centre of its start_cell"),
        ({"start_m": [1.0, 1.0]}, r"start_m \[1\.0, 1\.0\] is not the centre"),
        ({"renumber": 5}, r"plans\.csv\.gz: row 1 is plan 5; expected the plans numbered 0, 1"),
        ({"shift": 1.0}, r"plans\.csv\.gz's plan 0 is at \[.*\], not at the centre of the "
         r"summary's start_cell"),
    ],
)  # fmt: skip
def test_conformance_names_what_is_wrong_with_a_trace(tmp_path, capsys, change, message):
    import re

    t = tampered(tmp_path, **change)
    rc, out, err = run_cli(capsys, "conformance", t, "--config", PUBLIC, "--root", ROOT)
    assert rc == 2 and "identical" not in out
    assert re.search(message, one_error_line(err))


# 8. nesting depth, recursion and os._exit: one line each --------------------------------


def test_deep_nesting_is_refused_in_one_line(tmp_path, capsys):
    deep = "[" * 10_000 + "]" * 10_000
    cfg = write(tmp_path / "deep.yaml", f"planner: {deep}\n")
    mapyaml = write(tmp_path / "m.yaml", f"image: x.pgm\nresolution: 0.05\norigin: {deep}\n")
    for argv, where in (
        (["episode", "--map", MAZE, "--config", cfg, "--out", tmp_path / "o"], "deep.yaml:1"),
        (["map-info", mapyaml], "m.yaml:3"),
        (
            [
                "episode",
                "--map",
                MAZE,
                "--out",
                tmp_path / "o",
                "--set",
                "seed=" + "[" * 2000 + "]" * 2000,
            ],
            "--set seed:1",
        ),
        (
            ["write-config", '{"a": ' + "[" * 2000 + "]" * 2000 + "}", "--out", tmp_path / "w"],
            "write-config",
        ),
    ):
        rc, _, err = run_cli(capsys, *argv)
        assert rc == 2
        line = one_error_line(err)
        assert where in line and f"nested more than {MAX_NESTING} levels deep" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep.yaml", "m.yaml"]


PLUGIN = textwrap.dedent(
    """
    import os
    import threading
    from os import _exit


    def plan(ctx):
        os._exit(0)


    def imported_exit(ctx):
        _exit(0)


    def recurse(ctx):
        return recurse(ctx)


    def silent(ctx):
        raise MemoryError()


    def thread_exit(ctx):
        t = threading.Thread(target=os._exit, args=(0,))
        t.start()
        t.join()
    """
)


@pytest.fixture
def exiting_plugin(tmp_path, monkeypatch):
    name = f"exiting_{os.getpid()}_{time.monotonic_ns()}"
    write(tmp_path / f"{name}.py", PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    return name


@pytest.mark.parametrize(
    ("fn", "message"),
    [
        ("plan", r"raised HardExit at step 0: os\._exit\(0\) was called.*\.py:8 in plan"),
        ("imported_exit", r"raised HardExit at step 0: os\._exit\(0\) was called"),
        ("recurse", r"raised RecursionError at step 0: maximum recursion depth exceeded"),
        ("silent", r"raised MemoryError at step 0 \(with no message\) \(at .*\.py:\d+ in silent\)"),
    ],
)
def test_a_plugin_that_exits_or_recurses_is_one_line_in_episode_and_check_planner(
    tmp_path, capsys, exiting_plugin, fn, message
):
    import re

    ref = f"{exiting_plugin}:{fn}"
    m = write(tmp_path / "box.csv", BOX)
    for argv in (
        [
            "episode",
            "--map",
            m,
            "--start-at",
            "1,1",
            "--quiet",
            "--planner",
            ref,
            "--out",
            tmp_path / "o",
        ],
        ["check-planner", ref],
    ):
        rc, _, err = run_cli(capsys, *argv)
        assert rc == 2
        assert re.search(message, one_error_line(err)), err
    assert not (tmp_path / "o").exists()


@pytest.mark.limits
def test_os_exit_in_a_plugin_never_ends_an_episode_with_exit_0_and_no_result(tmp_path):
    write(tmp_path / "leaver.py", PLUGIN)
    write(tmp_path / "box.csv", BOX)
    env = {"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"}
    for fn, want in (("plan", "raised HardExit"), ("thread_exit", "in thread")):
        proc = darepro(
            "episode",
            "--map",
            tmp_path / "box.csv",
            "--start-at",
            "1,1",
            "--quiet",
            "--planner",
            f"leaver:{fn}",
            "--out",
            tmp_path / "o",
            env=env,
        )
        assert proc.returncode == 2, proc.stderr
        assert want in one_error_line(proc.stderr)
        assert not (tmp_path / "o" / "result.json").exists()
    # the thread's exit runs no finally: its staged files are discarded before it ends
    assert not (tmp_path / "o").exists()
    proc = darepro(
        *("episode", "--map", tmp_path / "box.csv", "--start-at", "1,1", "--quiet"),
        *("--planner", "leaver:thread_exit", "--out", tmp_path / "o"),
        *("--record", tmp_path / "r.rrd"),
        env=env,
    )
    assert proc.returncode == 2 and "in thread" in one_error_line(proc.stderr)
    assert not (tmp_path / "o").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no .part


def test_an_atexit_hook_that_calls_os_exit_leaves_the_commands_status_and_one_line(tmp_path):
    """``atexit.register(os._exit, 0)`` in a plugin that then raises: exit status 2 and the
    planner's one line, no "Exception ignored in atexit callback" traceback after it."""
    write(tmp_path / "hooked.py", "import atexit, os\natexit.register(os._exit, 0)\n\n\n"
          "def plan(ctx):\n    raise ValueError('boom')\n")  # fmt: skip
    write(tmp_path / "box.csv", BOX)
    for argv in (
        ("episode", "--map", tmp_path / "box.csv", "--start-at", "1,1", "--quiet",
         "--planner", tmp_path / "hooked.py:plan", "--out", tmp_path / "o"),
        ("check-planner", f"{tmp_path / 'hooked.py'}:plan"),
    ):  # fmt: skip
        proc = darepro(*argv)
        assert proc.returncode == 2, proc.stderr
        assert "raised ValueError at step 0: boom" in one_error_line(proc.stderr)
