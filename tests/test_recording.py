"""Episode recordings: read back with ``rerun.chunk.RrdReader`` and checked against the result.

Convention checked here: every scan is one logged step, so an episode of ``steps`` moves
logs ``steps + 1`` records on the ``step`` timeline, numbered 0 (the scan at the start) to
``steps``.
"""

import itertools
import math
import os
import subprocess
import sys
import time

import numpy as np
import psutil
import pytest
from rerun.chunk import RrdReader

from catalogue import CATALOGUE, world_of
from darepro.cli import main
from darepro.cli.view import viewer_command, web_url
from darepro.config import EpisodeConfig, PlannerConfig
from darepro.errors import ConfigError
from darepro.grid import FREE, OCCUPIED, UNKNOWN, GridFrame
from darepro.recording import (
    FRONTIER,
    PREDICTED_FREE,
    PREDICTED_OCCUPIED,
    UNOBSERVABLE,
    EpisodeRecorder,
    MapMetres,
    RecordingConfig,
    RecordingError,
    decision_colors,
    record_episode,
    recording_config,
    score_colors,
)
from darepro.sim.episode import Episode
from darepro.sim.planners import planner_names, register_planner
from darepro.world.mapfile import write_segments
from ports import free_ports


class Recording:
    """Every temporal row of a recording, by entity and component, sorted by step."""

    def __init__(self, path):
        self.reader = RrdReader(path)
        self.rows = {}
        self.static = {}
        for chunk in self.reader.stream().to_chunks():
            rb = chunk.to_record_batch()
            for name in rb.schema.names:
                if name in ("step", "distance_mm") or name.startswith("rerun."):
                    continue
                values = rb.column(name).to_pylist()
                if chunk.is_static:
                    self.static[(chunk.entity_path, name)] = values[-1]
                    continue
                steps = rb.column("step").to_pylist()
                dmm = rb.column("distance_mm").to_pylist()
                rows = self.rows.setdefault((chunk.entity_path, name), [])
                rows.extend(zip(steps, dmm, values, strict=True))
        for rows in self.rows.values():
            rows.sort(key=lambda r: r[0])

    def steps(self, entity, component):
        return [r[0] for r in self.rows[(entity, component)]]

    def values(self, entity, component):
        return [r[2] for r in self.rows[(entity, component)]]

    def scalars(self, key):
        return np.array([v[0] for v in self.values(f"/metrics/{key}", "Scalars:scalars")])


def record(tmp_path, name="l_room_with_door", settings=None, planner="nf", **kw):
    w, start = world_of(name)
    cfg = EpisodeConfig(planner=PlannerConfig(planner))
    ep = Episode(w, start, cfg)
    final = {}

    def keep_last_map(rec):
        if rec.termination is not None:
            m = rec.robot_map
            final.update(grid=m.grid.copy(), fr=m.frontier.copy(), un=m.unobservable.copy())

    path = tmp_path / f"{name}-{planner}.rrd"
    res = record_episode(path, ep, settings, observers=[keep_last_map], **kw)
    return path, res, w, final


@pytest.fixture(scope="module")
def nf_room(tmp_path_factory):
    path, res, w, final = record(tmp_path_factory.mktemp("rec"))
    return Recording(path), res, w, final, path


def test_last_distance_travelled_equals_d_T(nf_room):
    rec, res, *_ = nf_room
    dist = rec.scalars("distance_m")
    assert dist[-1] == res.d_T_m
    assert np.array_equal(dist, res.distance_m)


def test_coverage_never_decreases_and_matches_the_result(nf_room):
    rec, res, *_ = nf_room
    cov = rec.scalars("coverage_m2")
    assert np.all(np.diff(cov) >= 0)
    assert np.array_equal(cov, res.coverage_m2)
    assert np.array_equal(rec.scalars("frontier_cells"), res.frontier_cells)


def test_one_logged_step_per_scan(nf_room):
    rec, res, *_ = nf_room
    for key in ("distance_m", "coverage_m2", "frontier_cells", "planning_ms"):
        assert rec.steps(f"/metrics/{key}", "Scalars:scalars") == list(range(res.steps + 1))
    assert rec.steps("/world/robot", "Points2D:positions") == list(range(res.steps + 1))
    assert max(rec.steps("/world/scan/hits", "Points2D:positions")) == res.steps


def test_distance_is_a_second_timeline_in_millimetres(nf_room):
    rec, res, *_ = nf_room
    dmm = [r[1] for r in rec.rows[("/metrics/distance_m", "Scalars:scalars")]]
    assert dmm == [round(d * 1000) for d in res.distance_m]
    assert all(b > a for a, b in itertools.pairwise(dmm))


def test_robot_and_trajectory_follow_the_episode_in_metres(nf_room):
    rec, res, w, *_ = nf_room
    robot = np.array([p[0] for p in rec.values("/world/robot", "Points2D:positions")])
    assert np.allclose(robot, w.frame.center_of(res.trajectory))  # the map's own (x, y)
    start = rec.static[("/world/start", "Points2D:positions")]
    assert np.allclose(start, [robot[0]])
    segs = rec.values("/world/trajectory", "LineStrips2D:strips")
    ends = np.array([s[0][-1] for s in segs[1:]])
    assert np.allclose(ends, robot[1:])


def test_plans_and_termination_are_logged(nf_room):
    rec, res, *_ = nf_room
    assert len(rec.steps("/world/plan/path", "LineStrips2D:strips")) == res.plans
    texts = [t[0] for t in rec.values("/events", "TextLog:text")]
    assert sum(t.startswith("goal (") for t in texts) == res.plans
    assert texts[-1] == f"step {res.steps}: episode ends: {res.termination}"
    assert max(len(t) for t in texts[:-1]) <= 50  # short lines; the rest is in /details
    details = [t[0] for t in rec.values("/details", "TextLog:text")]
    assert len(details) == res.plans and all("goal cell (" in t for t in details)


def test_last_grid_is_the_final_map_placed_on_its_cells(nf_room):
    rec, res, w, final, _ = nf_room
    h, wd = w.frame.shape
    last = np.array(rec.values("/world/grid", "SegmentationImage:buffer")[-1][0], np.uint8)
    img = last.reshape(h, wd)  # row 0 first, as the grid: the transform places it
    expect = final["grid"].copy()
    expect[final["fr"]] = FRONTIER
    expect[final["un"] & (final["grid"] == UNKNOWN)] = UNOBSERVABLE
    assert np.array_equal(img, expect)
    assert rec.steps("/world/grid", "SegmentationImage:buffer")[-1] == res.steps


def _image_placement(rec, entity):
    """The static translation and scale of an image entity: pixel (u, v) -> metres."""
    (t,) = rec.static[(entity, "Transform3D:translation")]
    (k,) = rec.static[(entity, "Transform3D:scale")]
    assert k[2] == 1.0
    return np.array(t[:2]), np.array(k[:2])


def test_images_are_placed_on_their_cells_in_metres(nf_room):
    rec, _, w, *_ = nf_room
    frame = w.frame
    for entity in ("/world/grid", "/world/truth"):
        t, k = _image_placement(rec, entity)
        assert np.allclose(k, frame.cell_size)
        # the centre of pixel (col, row) lands on the centre of cell (row, col)
        cells = np.array([(0, 0), (frame.shape[0] - 1, frame.shape[1] - 1), (3, 5)])
        pixel_centres = cells[:, ::-1] + 0.5
        assert np.allclose(t + pixel_centres * k, frame.center_of(cells))
    # /world mirrors y (Rerun's 2D y axis points down), so north is drawn up
    assert rec.static[("/world", "Transform3D:scale")] == [[1.0, -1.0, 1.0]]


def test_walls_line_up_with_the_occupied_cells(nf_room):
    rec, _, w, *_ = nf_room
    truth = np.array(rec.static[("/world/truth", "SegmentationImage:buffer")][0], np.uint8)
    truth = truth.reshape(w.frame.shape)
    strips = np.array(rec.static[("/world/walls", "LineStrips2D:strips")])
    assert np.allclose(strips.reshape(-1, 4), w.walls.segments)  # the map file's metres
    t, k = _image_placement(rec, "/world/truth")
    for strip in strips:
        for xy in strip:  # every wall end point lies in a pixel drawn occupied
            u, v = (xy - t) / k
            near = truth[
                max(int(v) - 1, 0) : int(math.ceil(v)) + 1,
                max(int(u) - 1, 0) : int(math.ceil(u)) + 1,
            ]
            assert (near == OCCUPIED).any()


def test_map_metres_agree_with_the_grid_frame():
    frame = GridFrame((-3.0, 2.0), 0.25, (7, 9))
    m = MapMetres(frame)
    cells = np.array([(r, c) for r in range(7) for c in range(9)])
    assert np.allclose(m.of_cells(cells), frame.center_of(cells))
    (cx, cy), (hx, hy) = m.box((1, 4, 2, 8))  # rows 1-3, columns 2-7
    assert (cx - hx, cx + hx, cy - hy, cy + hy) == (-2.5, -1.0, 2.25, 3.0)


def test_cli_recording_starts_at_the_requested_point_in_metres(room_map, tmp_path):
    rrd = tmp_path / "ep.rrd"
    args = ["episode", "--map", str(room_map), "--out", str(tmp_path / "ep"), "--quiet"]
    assert main([*args, "--start-at", "1.3,1.1", "--max-steps", "5", "--record", str(rrd)]) == 0
    rec = Recording(rrd)
    step0, _, robot0 = rec.rows[("/world/robot", "Points2D:positions")][0]
    assert step0 == 0
    x, y = robot0[0]
    # the centre of the 0.25 m cell holding (1.3, 1.1), in the map file's coordinates
    assert abs(x - 1.375) < 1e-6 and abs(y - 1.125) < 1e-6


def test_blueprint_and_metadata_are_stored(nf_room):
    rec, res, *_ = nf_room
    (bp,) = rec.reader.blueprints()
    (rr_,) = rec.reader.recordings()
    assert bp.application_id == rr_.application_id == "darepro"
    result_text = rec.static[("/meta/result", "TextDocument:text")][0]
    assert f"| d_T_m | {res.d_T_m} |" in result_text
    assert '"planner"' in rec.static[("/meta/config", "TextDocument:text")][0]


def test_recording_passes_rerun_verify(nf_room):
    *_, path = nf_room
    cli = [sys.executable, "-m", "rerun_cli", "rrd", "verify", str(path)]
    assert subprocess.run(cli, capture_output=True, timeout=60).returncode == 0


def test_grid_is_logged_only_when_the_map_changed(tmp_path):
    counted = {}

    def count(rec):
        if rec.update.n_new_known or rec.update.new_unobservable:
            counted.setdefault("changes", []).append(rec.step)

    w, start = world_of("corridor")
    for k in (1, 5):
        ep = Episode(w, start, EpisodeConfig())
        path = tmp_path / f"k{k}.rrd"
        res = record_episode(path, ep, RecordingConfig(grid_every=k), observers=[count])
        steps = Recording(path).steps("/world/grid", "SegmentationImage:buffer")
        changes = counted.pop("changes")
        if k == 1:
            assert steps == sorted({0, *changes})
        else:
            assert steps[0] == 0 and steps[-1] == res.steps
            assert len(steps) <= len(changes) // k + 2
        assert set(steps) <= {0, *changes}


# ---------------------------------------------------------------------- planners with windows


@pytest.fixture(scope="module")
def windowed_planner():
    """Nearest frontier that also scores every frontier in a local window and predicts it."""
    name = "test-windowed"
    if name in planner_names():
        return name

    @register_planner(name)
    def windowed(ctx):
        """Nearest frontier, scoring all frontiers within 12 cells (falls back outside)."""
        res = ctx.search_from_robot()
        if len(res.targets_found) == 0:
            return None
        h, wd = ctx.frame.shape
        r, c = ctx.robot
        win = (max(r - 12, 0), min(r + 13, h), max(c - 12, 0), min(c + 13, wd))
        cells = ctx.frame.unflat(res.targets_found)
        inside = (
            (cells[:, 0] >= win[0])
            & (cells[:, 0] < win[1])
            & (cells[:, 1] >= win[2])
            & (cells[:, 1] < win[3])
        )
        scores = -res.length(res.targets_found)
        unknown = ctx.robot_map.grid[win[0] : win[1], win[2] : win[3]] == UNKNOWN
        occ = ctx.services.prediction_world.occupied[win[0] : win[1], win[2] : win[3]]
        pred = np.where(unknown, np.where(occ, OCCUPIED, FREE), UNKNOWN).astype(np.uint8)
        pick = int(res.targets_found[0])
        fallback = not inside.any() or ctx.step % 5 == 3  # also some forced fallbacks
        return ctx.decision_to(
            res,
            pick,
            score=float(scores[0]),
            candidates=cells[inside],
            candidate_scores=scores[inside],
            fallback=fallback,
            info={"gain": 1.5},
            window=None if fallback else win,
            prediction=None if fallback else pred,
        )

    return name


def test_window_prediction_and_scores_are_drawn(tmp_path, windowed_planner):
    path, res, w, _ = record(tmp_path, "pillared_hall", planner=windowed_planner)
    rec = Recording(path)
    m = MapMetres(w.frame)
    centres = rec.values("/world/plan/window", "Boxes2D:centers")
    # the window is logged with the predictions made in it (every 8th), so the two agree
    window_steps = rec.steps("/world/plan/window", "Boxes2D:centers")
    pred_steps = rec.steps("/world/plan/prediction", "SegmentationImage:buffer")
    assert set(pred_steps) <= set(window_steps)
    assert set(window_steps) <= set(rec.steps("/world/plan/path", "LineStrips2D:strips"))
    assert 0 < len(centres) < res.plans
    scores = rec.values("/world/plan/candidates", "score")
    colours = rec.values("/world/plan/candidates", "Points2D:colors")
    many = [i for i, s in enumerate(scores) if len(set(s)) > 1]
    assert many, "some decisions score several candidates"
    for i in many:  # the best-scored candidate gets the brightest colour
        best, worst = int(np.argmax(scores[i])), int(np.argmin(scores[i]))
        assert colours[i][best] != colours[i][worst]
    preds = rec.values("/world/plan/prediction", "SegmentationImage:buffer")
    assert len(preds) > 0
    classes = set(np.unique(np.concatenate([np.array(p[0]) for p in preds])))
    assert classes <= {0, PREDICTED_FREE, PREDICTED_OCCUPIED} and PREDICTED_FREE in classes
    # the first window is the planner's, around the start cell, in metres
    r, c = res.trajectory[0]
    h, wd = w.frame.shape
    win = (max(r - 12, 0), min(r + 13, h), max(c - 12, 0), min(c + 13, wd))
    centre, half = m.box(win)
    s = w.frame.cell_size
    assert np.allclose(np.array(centre) - half, w.frame.center_of([(win[0], win[2])])[0] - s / 2)
    # the first prediction patch is placed with its lower-left pixel on the window's corner
    t = rec.values("/world/plan/prediction", "Transform3D:translation")[0][0]
    assert np.allclose(t[:2], np.array(centre) - half)
    assert np.allclose(rec.values("/world/plan/prediction", "Transform3D:scale")[0][0], [s, s, 1])
    assert np.allclose(centres[0][0], centre)
    assert np.allclose(rec.values("/world/plan/window", "Boxes2D:half_sizes")[0][0], half)
    levels = rec.values("/events", "TextLog:level")
    assert res.fallbacks > 0 and levels.count(["WARN"]) == res.fallbacks
    # a plan without predictions after one with them hides them (a 1 x 1 transparent patch)
    sizes = [len(p[0]) for p in preds]
    assert 1 in sizes and len(preds) <= res.plans
    assert "gain=1.5" in rec.values("/details", "TextLog:text")[0][0]


def test_decision_colours_are_each_decisions_own_score_colours():
    # one flush colours every decision at once; each keeps its own scale, as score_colors
    rng = np.random.default_rng(3)
    specials = [math.nan, math.inf, -math.inf, 2.0]
    groups = [[], [7.0], [math.nan], [1.0, 1.0], [math.nan, math.nan], [math.inf, 3.0, 1.0]]
    for _ in range(200):
        n = int(rng.integers(0, 9))
        g = rng.normal(size=n) * 10.0 ** rng.integers(-3, 4)
        for i in range(n):
            if rng.random() < 0.15:
                g[i] = specials[int(rng.integers(0, 4))]
        groups.append(g.tolist())
    counts = np.array([len(g) for g in groups])
    scores = np.array([x for g in groups for x in g], dtype=np.float64)
    expected = np.concatenate(
        [
            np.full((len(g), 3), [253, 231, 37], np.uint8)
            if len(g) == 1
            else score_colors(np.array(g, dtype=np.float64)).reshape(-1, 3)
            for g in groups
        ]
    )
    assert np.array_equal(decision_colors(scores, counts), expected)
    assert decision_colors(np.zeros(0), np.array([0, 0])).shape == (0, 3)


# ---------------------------------------------------------------------- files


def test_an_interrupted_recording_leaves_no_file(tmp_path):
    w, start = world_of("l_room_with_door")

    def boom(rec):
        if rec.step == 10:
            raise RuntimeError("killed")

    path = tmp_path / "ep.rrd"
    with pytest.raises(RuntimeError, match="killed"):
        record_episode(path, Episode(w, start, EpisodeConfig()), observers=[boom])
    assert list(tmp_path.iterdir()) == []


def test_a_failed_recording_keeps_the_previous_file(tmp_path):
    w, start = world_of("small_room")
    path = tmp_path / "ep.rrd"
    path.write_bytes(b"older")

    def boom(rec):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        record_episode(path, Episode(w, start, EpisodeConfig()), observers=[boom])
    assert path.read_bytes() == b"older"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ep.rrd"]


def test_rerun_off_in_the_environment_is_an_error(tmp_path, monkeypatch):
    monkeypatch.setenv("RERUN", "off")
    w, start = world_of("small_room")
    with pytest.raises(RecordingError, match="RERUN='off'"):
        record_episode(tmp_path / "ep.rrd", Episode(w, start, EpisodeConfig()))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("name", "match"),
    [("ep.txt", "must end in .rrd"), ("dir.rrd", "is a directory")],
)
def test_bad_record_paths_are_rejected(tmp_path, name, match):
    (tmp_path / "dir.rrd").mkdir()
    w, start = world_of("small_room")
    with pytest.raises(RecordingError, match=match):
        record_episode(tmp_path / name, Episode(w, start, EpisodeConfig()))


def test_disabled_recording_writes_nothing(tmp_path):
    w, start = world_of("small_room")
    res = record_episode(
        tmp_path / "ep.rrd", Episode(w, start, EpisodeConfig()), RecordingConfig(enabled=False)
    )
    assert res.termination == "no_reachable_frontier"
    assert list(tmp_path.iterdir()) == []


def test_recording_settings_are_validated():
    assert recording_config({"grid_every": 3, "ray_stride": None}).grid_every == 3
    with pytest.raises(
        ConfigError, match=r"recording.grid_every: 0 is out of range; expected >= 1"
    ):
        recording_config({"grid_every": 0})
    with pytest.raises(ConfigError, match="unknown key 'grid_evry'"):
        recording_config({"grid_evry": 2})


def test_the_recorder_takes_any_stream(tmp_path):
    import rerun as rr

    w, start = world_of("small_room")
    stream = rr.RecordingStream("darepro-test", send_properties=False)
    sink = stream.memory_recording()
    ep = Episode(w, start, EpisodeConfig())
    recorder = EpisodeRecorder(stream, w, start, ep.config, RecordingConfig(flush_steps=3))
    for rec in ep.run():
        recorder(rec)
    recorder.finish(ep.result)
    stream.flush()
    assert len(sink.drain_as_bytes()) > 0


# ---------------------------------------------------------------------- command line


@pytest.fixture
def room_map(tmp_path):
    walls, _ = CATALOGUE["l_room_with_door"]()
    p = tmp_path / "room.csv"
    write_segments(p, walls)
    return p


def test_cli_records_an_episode(room_map, tmp_path):
    rrd = tmp_path / "rec" / "ep.rrd"
    args = ["episode", "--map", str(room_map), "--out", str(tmp_path / "ep"), "--quiet"]
    assert main([*args, "--record", str(rrd), "--record-grid-every", "3"]) == 0
    assert (tmp_path / "ep" / "result.json").is_file()
    rec = Recording(rrd)
    assert rec.scalars("distance_m")[-1] > 0


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--record", "{tmp}/ep.txt"], "--record: .* must end in .rrd"),
        (["--record", "{tmp}/ep.rrd", "--record-grid-every", "0"], "--record-grid-every: 0 is"),
        (["--record-grid-every", "4"], "--record-grid-every: only used with --record"),
    ],
)
def test_cli_rejects_bad_record_options(room_map, tmp_path, capsys, extra, message):
    out = tmp_path / "ep"
    args = ["episode", "--map", str(room_map), "--out", str(out), "--quiet"]
    assert main(args + [e.format(tmp=tmp_path) for e in extra]) == 2
    assert __import__("re").search(message, capsys.readouterr().err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["room.csv"]


def test_view_commands_bind_localhost_only(tmp_path):
    p = tmp_path / "ep.rrd"
    native = viewer_command(p)
    web = viewer_command(p, web=True, port=9191, grpc_port=9192)
    for cmd in (native, web):
        assert cmd[cmd.index("--bind") + 1] == "127.0.0.1"
    assert web[web.index("--web-viewer-port") + 1] == "9191"
    assert web_url(9191, 9192).startswith(
        "http://127.0.0.1:9191/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1"
    )


def test_view_rejects_a_missing_recording(tmp_path, capsys):
    assert main(["view", str(tmp_path / "none.rrd")]) == 2
    assert "no such recording" in capsys.readouterr().err


def test_web_viewer_listens_on_localhost_only(nf_room):
    *_, path = nf_room
    port, grpc = free_ports(2)
    proc = subprocess.Popen(
        viewer_command(path, web=True, port=port, grpc_port=grpc),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "RUST_LOG": "warn"},
    )
    try:
        deadline = time.monotonic() + 20
        listening = set()
        while time.monotonic() < deadline and not {port, grpc} <= {a.port for a in listening}:
            time.sleep(0.1)
            procs = [psutil.Process(proc.pid), *psutil.Process(proc.pid).children(recursive=True)]
            listening = {
                c.laddr
                for q in procs
                for c in q.net_connections()
                if c.status == psutil.CONN_LISTEN
            }
        assert {port, grpc} <= {a.port for a in listening}
        assert {a.ip for a in listening} == {"127.0.0.1"}
    finally:
        for q in [*psutil.Process(proc.pid).children(recursive=True), proc]:
            q.terminate()
        proc.wait(timeout=10)
