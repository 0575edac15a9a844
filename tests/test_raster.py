"""Occupancy-image maps: map_server semantics, raster to walls, bad files (issue 12)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
import yaml
from scipy import ndimage

from darepro.cli import main
from darepro.config import EpisodeConfig
from darepro.errors import ConfigError, MapFileError
from darepro.sim.lidar import scan
from darepro.world import load_map, load_world
from darepro.world.mapfile import read_segments
from darepro.world.maps import import_raster
from darepro.world.raster import RasterOptions, occupancy_values, read_raster, write_map_server

RES = 0.05
BLACK, UNKNOWN_GREY, WHITE = 0, 205, 254


def floor_plan(h: int = 400, w: int = 600, t: int = 2) -> np.ndarray:
    """A drawn floor plan: unknown margin, outer walls, a dividing wall with a door, a pillar."""
    img = np.full((h, w), UNKNOWN_GREY, np.uint8)
    img[20 : h - 20, 20 : w - 20] = BLACK
    img[20 + t : h - 20 - t, 20 + t : w - 20 - t] = WHITE
    mid = w // 2
    img[20 : h - 20, mid : mid + t] = BLACK
    img[h // 2 - 10 : h // 2 + 10, mid : mid + t] = WHITE  # a 1 m door
    img[100:140, 100:140] = BLACK  # a 2 x 2 m pillar
    return img


def drawn_free_m2(img: np.ndarray) -> float:
    return float((img == WHITE).sum()) * RES * RES


def occupancy_reference(
    pixel: tuple[float, ...], mode: str, negate: bool, occ_t: float, free_t: float
) -> int:
    """map_server's color_to_occupancy for one pixel of 8-bit channels (RGB or RGBA)."""
    channels = list(pixel[:3])
    alpha = pixel[3] if len(pixel) == 4 else 255
    if mode == "trinary" and len(pixel) == 4:
        channels.append(alpha)
    shade = sum(channels) / len(channels) / 255.0
    occ = shade if negate else 1.0 - shade
    if mode == "trinary":
        return 100 if occ_t < occ else 0 if occ < free_t else -1
    if mode == "scale":
        if alpha != 255:
            return -1
        if occ_t < occ:
            return 100
        if occ < free_t:
            return 0
        return int(np.rint((occ - free_t) / (occ_t - free_t) * 100.0))
    pct = round(shade * 255)
    return pct if 0 <= pct <= 100 else -1


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
@pytest.mark.parametrize("negate", [0, 1])
def test_values_follow_map_server_pixel_by_pixel(tmp_path: Path, mode: str, negate: int) -> None:
    rng = np.random.default_rng(7)
    rgba = rng.integers(0, 256, size=(6, 40, 4), dtype=np.uint8)
    rgba[:3, :, 3] = 255  # half opaque, half with random alpha
    rgba[0, :5, :3] = [[205, 205, 205], [0, 0, 0], [254, 254, 254], [100, 100, 100], [50, 50, 50]]
    write_map_server(
        tmp_path / "m.yaml",
        rgba,
        RES,
        negate=negate,
        mode=mode,
        image_name="m.png",
        occupied_thresh=0.65,
        free_thresh=0.196,
    )
    values = read_raster(tmp_path / "m.yaml").values
    expected = [
        [
            occupancy_reference(tuple(int(v) for v in rgba[r, c]), mode, bool(negate), 0.65, 0.196)
            for c in range(rgba.shape[1])
        ]
        for r in range(rgba.shape[0])
    ]
    assert values.tolist() == expected
    if mode == "trinary" and not negate:
        # map_server averages an opaque alpha (255) in: grey 205 in an RGBA image is free.
        assert values[0, :3].tolist() == [0, 100, 0]


def test_trinary_grey_205_is_unknown_and_scale_between_thresholds() -> None:
    grey = np.array([[205, 0, 254, 128]]) / 255.0
    assert occupancy_values(grey).tolist() == [[-1, 100, 0, -1]]
    scale = occupancy_values(grey, mode="scale").tolist()[0]
    # in scale mode 205 lies between the thresholds and rounds to 0, which is free
    assert scale[:3] == [0, 100, 0] and 0 < scale[3] < 100


def test_pixel_centre_and_walls_in_map_server_coordinates(tmp_path: Path) -> None:
    img = floor_plan()
    ox, oy = -3.2, 1.7
    write_map_server(tmp_path / "m.yaml", img, RES, (ox, oy, 0.0))
    raster = read_raster(tmp_path / "m.yaml")
    h = img.shape[0]
    # map_server: cell (mx, my) with my = H - 1 - row has its centre at origin + (m + 0.5) res.
    for row, col in [(0, 0), (h - 1, 0), (37, 411), (h - 1, img.shape[1] - 1)]:
        mx, my = col, h - 1 - row
        assert raster.pixel_center_m(row, col) == pytest.approx(
            (ox + (mx + 0.5) * RES, oy + (my + 0.5) * RES), abs=1e-12
        )
        assert raster.pixel_of(*raster.pixel_center_m(row, col)) == (row, col)
    walls = import_raster(tmp_path / "m.yaml").walls
    # The interior is the white block rows 22..377, cols 22..577: its outer boundary is the
    # bounding box of the walls, at exact pixel edges.
    x0, y0, x1, y1 = walls.bbox
    assert (x0, x1) == pytest.approx((ox + 22 * RES, ox + 578 * RES), abs=1e-9)
    assert (y0, y1) == pytest.approx((oy + (h - 378) * RES, oy + (h - 22) * RES), abs=1e-9)


def test_yaw_rotates_about_the_origin(tmp_path: Path) -> None:
    img = floor_plan()
    write_map_server(tmp_path / "a.yaml", img, RES, (1.0, 2.0, 0.0))
    write_map_server(tmp_path / "b.yaml", img, RES, (1.0, 2.0, math.pi / 2))
    a, b = load_map(tmp_path / "a.yaml"), load_map(tmp_path / "b.yaml")
    # (x, y) -> origin + R(90°) (x - ox, y - oy)
    ax, ay = a.segments[:, 0] - 1.0, a.segments[:, 1] - 2.0
    np.testing.assert_allclose(b.segments[:, 0], 1.0 - ay, atol=1e-9)
    np.testing.assert_allclose(b.segments[:, 1], 2.0 + ax, atol=1e-9)


def test_interior_area_matches_the_drawing_and_negate_inverts(tmp_path: Path) -> None:
    img = floor_plan()
    write_map_server(tmp_path / "m.yaml", img, RES)
    write_map_server(tmp_path / "n.yaml", 255 - img, RES, negate=1)
    imp = import_raster(tmp_path / "m.yaml")
    assert imp.free_area_m2 == pytest.approx(drawn_free_m2(img), rel=1e-12)
    np.testing.assert_array_equal(load_map(tmp_path / "n.yaml").segments, imp.walls.segments)
    # The pillar is an island: outline plus hatch lines, so no free 0.25 m cell is inside it.
    assert imp.n_hatch == 10
    world = load_world(tmp_path / "m.yaml")
    px, py = imp.raster.pixel_center_m(120, 120)
    assert not world.interior[tuple(world.frame.cell_of((px, py)))]


def test_lidar_hits_the_pixel_boundary_exactly(tmp_path: Path) -> None:
    img = np.full((100, 120), BLACK, np.uint8)
    img[10:90, 10:110] = WHITE  # free block: x in [0.5, 5.5], y in [0.5, 4.5] m
    write_map_server(tmp_path / "m.yaml", img, RES)
    world = load_world(tmp_path / "m.yaml")
    cfg = EpisodeConfig().sensor
    s = scan(world.index, np.array([2.0, 2.0]), 0.0, cfg)
    assert s.hit.all()
    ends = s.hit_xy
    on_wall = (
        np.isclose(ends[:, 0], 0.5)
        | np.isclose(ends[:, 0], 5.5)
        | np.isclose(ends[:, 1], 0.5)
        | np.isclose(ends[:, 1], 4.5)
    )
    assert on_wall.all()


def test_unknown_closes_the_map_and_the_image_edge_bounds_it(tmp_path: Path) -> None:
    img = np.full((200, 300), UNKNOWN_GREY, np.uint8)
    img[30:170, 30:270] = WHITE  # no black walls at all: only unknown around
    write_map_server(tmp_path / "u.yaml", img, RES)
    imp = import_raster(tmp_path / "u.yaml")
    assert imp.free_area_m2 == pytest.approx(drawn_free_m2(img))
    assert imp.edge_m == 0 and imp.notes() == []
    # unknown free: everything is free, and the image's edge is the edge of the world
    free = import_raster(tmp_path / "u.yaml", RasterOptions(unknown="free"))
    assert free.interior.all() and free.edge_m == pytest.approx(2 * (200 + 300) * RES)
    edge, meaning = free.notes()
    assert "the interior reaches the image's edge along 50.00 m" in edge
    assert "for the episode, the image's edge is a wall" in meaning
    world = load_world(tmp_path / "u.yaml", raster=RasterOptions(unknown="free"))
    assert world.interior_area_m2 == pytest.approx(200 * 300 * RES * RES, rel=0.1)


def test_specks_below_the_documented_size_are_removed(tmp_path: Path) -> None:
    img = floor_plan()
    clean = drawn_free_m2(img)
    rng = np.random.default_rng(3)
    free_r, free_c = np.nonzero(img == WHITE)
    pick = rng.choice(len(free_r), size=60, replace=False)
    img[free_r[pick], free_c[pick]] = BLACK  # single-pixel specks (0.0025 m² < 0.01 m²)
    write_map_server(tmp_path / "s.yaml", img, RES)
    imp = import_raster(tmp_path / "s.yaml")
    blobs = ndimage.label(img == BLACK, structure=np.ones((3, 3), bool))[1]
    assert imp.specks_removed == blobs - 2  # every blob but the walls and the pillar
    assert imp.free_area_m2 == pytest.approx(clean, rel=0.02)
    kept = import_raster(tmp_path / "s.yaml", RasterOptions(min_obstacle_m2=0.0))
    assert kept.specks_removed == 0 and len(kept.walls) > len(imp.walls) + 4 * 50


def leaky_plan(gap_px: int = 1) -> tuple[np.ndarray, tuple[int, int]]:
    """A 12.8 x 7.8 m room with 0.1 m walls, free all around to the image's edge, and a gap
    of ``gap_px`` pixels in its left wall at row 90."""
    img = np.full((200, 300), WHITE, np.uint8)
    img[20:180, 20:280] = BLACK
    img[22:178, 22:278] = WHITE
    img[90 : 90 + gap_px, 20:22] = WHITE
    return img, (90, 20)


INSIDE_M2 = 156 * 256 * RES * RES


def one_component(world) -> bool:
    return int(ndimage.label(world.interior, structure=np.ones((3, 3), bool))[1]) == 1


def test_a_gap_the_grid_closes_is_no_leak(tmp_path: Path) -> None:
    """A 0.05 m gap in the wall: on the simulator's 0.25 m cells the room is closed, so the
    map opens without flags, the room alone is the interior and the gap gets a wall."""
    img, _ = leaky_plan(gap_px=1)
    write_map_server(tmp_path / "leak.yaml", img, RES)
    imp = import_raster(tmp_path / "leak.yaml")
    assert imp.leaks == [] and imp.gaps_closed == [] and imp.notes() == []
    assert imp.free_area_m2 == pytest.approx(INSIDE_M2, abs=3 * RES * RES)
    assert not imp.interior[:20].any() and not imp.interior[:, :20].any()
    world = load_world(tmp_path / "leak.yaml")
    assert one_component(world) and world.interior_area_m2 == pytest.approx(INSIDE_M2, rel=0.1)


def test_a_genuine_leak_is_named_once_and_closed_when_asked(tmp_path: Path) -> None:
    """A 0.8 m gap: the grid keeps it open and the free space outside reaches the image's
    edge. The map opens (the image's edge bounds the world, as in map_server) and the gap is
    named once with its place and width. Outside lies a fifth of the interior, so closing it
    is not suggested and --close-gaps 0.8 is refused, naming the area, unless forced; then
    it closes the gap and leaves the room alone."""
    img, (r, c) = leaky_plan(gap_px=16)
    write_map_server(tmp_path / "leak.yaml", img, RES)
    imp = import_raster(tmp_path / "leak.yaml")
    assert imp.free_area_m2 == pytest.approx(drawn_free_m2(img), rel=0.01)
    [gap] = imp.leaks
    assert gap.width_m == pytest.approx(0.8)
    x, y = read_raster(tmp_path / "leak.yaml").pixel_center_m(r + 8, c + 2)
    assert abs(gap.x_m - x) <= 2 * RES and abs(gap.y_m - y) <= 2 * RES
    note, meaning = imp.notes()
    assert note.startswith(str(tmp_path / "leak.yaml"))
    assert "through 1 gap in its walls" in note and "0.80 m wide" in note
    assert imp.closure is not None and 0.15 < imp.closure.share < 0.3  # the ring outside
    assert f"would remove {imp.closure.removal()}, more than 10%" in note
    assert "no --close-gaps is suggested" in note and "--close-gaps 0" not in note
    assert "the robot explores all free space up to it" in meaning
    world = load_world(tmp_path / "leak.yaml")
    assert one_component(world)  # inside and outside, joined through the gap
    with pytest.raises(ConfigError, match=r"--close-gaps 0\.8 would remove .* more than 10%"):
        import_raster(tmp_path / "leak.yaml", RasterOptions(close_gaps_m=0.8))
    forced = RasterOptions(close_gaps_m=0.8, force_close_gaps=True)
    closed = import_raster(tmp_path / "leak.yaml", forced)
    assert len(closed.gaps_closed) == 1 and closed.leaks == [] and closed.edge_m == 0
    assert closed.free_area_m2 == pytest.approx(INSIDE_M2, rel=0.01)
    [applied] = closed.notes()
    assert "--close-gaps 0.8 closed 1 gap" in applied and "(--force-close-gaps)" in applied
    world = load_world(tmp_path / "leak.yaml", raster=forced)
    assert one_component(world) and world.interior_area_m2 < 1.01 * INSIDE_M2
    too_narrow = import_raster(tmp_path / "leak.yaml", RasterOptions(close_gaps_m=0.4))
    assert too_narrow.gaps_closed == [] and too_narrow.edge_m > 0


def test_large_map_interior_within_two_percent(tmp_path: Path) -> None:
    """A 1100 x 1300 pixel map (55 x 65 m): the import and the 0.25 m world."""
    h, w = 1100, 1300
    img = np.full((h, w), UNKNOWN_GREY, np.uint8)
    img[10 : h - 10, 10 : w - 10] = BLACK
    img[12 : h - 12, 12 : w - 12] = WHITE
    for c in (650,):  # two halls side by side, joined by a door
        img[12 : h - 12, c : c + 3] = BLACK
        img[500:540, c : c + 3] = WHITE
    write_map_server(tmp_path / "big.yaml", img, RES)
    imp = import_raster(tmp_path / "big.yaml")
    assert imp.free_area_m2 == pytest.approx(drawn_free_m2(img), rel=1e-12)
    world = load_world(tmp_path / "big.yaml")
    assert world.interior_area_m2 == pytest.approx(drawn_free_m2(img), rel=0.02)


def test_bare_image_needs_resolution_and_takes_origin(tmp_path: Path) -> None:
    img = floor_plan()
    iio.imwrite(tmp_path / "plan.png", img)
    with pytest.raises(MapFileError, match=r"plan\.png: an image map needs its resolution"):
        load_map(tmp_path / "plan.png")
    write_map_server(tmp_path / "plan.yaml", img, RES, (5.0, -2.0, 0.0), image_name="plan.png")
    bare = load_map(tmp_path / "plan.png", RasterOptions(resolution_m=RES, origin=(5.0, -2.0, 0.0)))
    np.testing.assert_array_equal(bare.segments, load_map(tmp_path / "plan.yaml").segments)


def write_yaml(path: Path, **changes: object) -> Path:
    iio.imwrite(path.parent / "img.pgm", floor_plan())
    doc: dict[str, object] = {
        "image": "img.pgm",
        "resolution": RES,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    for k, v in changes.items():
        if v is None:
            doc.pop(k)
        else:
            doc[k] = v
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"image": "nowhere.pgm"}, r"image .*nowhere\.pgm: image file not found"),
        (
            {"ocupied_thresh": 0.6},
            r"unknown key 'ocupied_thresh' \(did you mean 'occupied_thresh'\?\)",
        ),
        ({"origin": None}, r"missing key\(s\) origin"),
        (
            {"free_thresh": 0.7},
            r"thresholds out of order: free_thresh 0.7 must be below occupied_thresh 0.65",
        ),
        ({"occupied_thresh": 1.5}, r"occupied_thresh: 1.5; expected a number from 0 to 1"),
        ({"resolution": -1}, r"resolution: -1; expected metres per pixel from 0\.001 to 1"),
        ({"origin": [0, 0]}, r"origin: \[0, 0\]; expected \[x, y, yaw\]"),
        ({"mode": "trinery"}, r"mode: 'trinery' \(did you mean 'trinary'\?\)"),
        ({"negate": 2}, r"negate: 2; expected 0 or 1"),
    ],
)
def test_bad_yaml_names_the_file(tmp_path: Path, changes: dict[str, object], message: str) -> None:
    p = write_yaml(tmp_path / "bad.yaml", **changes)
    with pytest.raises(MapFileError, match=message) as err:
        load_map(p)
    assert str(err.value).startswith(str(p))


def test_unreadable_files_name_the_file(tmp_path: Path) -> None:
    p = write_yaml(tmp_path / "m.yaml")
    (tmp_path / "img.pgm").write_bytes(b"P5\n this is not an image")
    with pytest.raises(MapFileError, match=r"m\.yaml: image .*img\.pgm: cannot read the image"):
        load_map(p)
    (tmp_path / "syntax.yaml").write_text("image: [unclosed\n")
    with pytest.raises(MapFileError, match=r"syntax\.yaml:\d+: not valid YAML"):
        load_map(tmp_path / "syntax.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(MapFileError, match=r"list\.yaml: expected a map_server YAML mapping"):
        load_map(tmp_path / "list.yaml")
    with pytest.raises(MapFileError, match=r"missing\.yaml: no such map file"):
        load_map(tmp_path / "missing.yaml")
    (tmp_path / "broken.png").write_bytes(b"\x89PNG garbage")
    with pytest.raises(MapFileError, match=r"broken\.png: cannot read the image"):
        load_map(tmp_path / "broken.png", RasterOptions(resolution_m=0.05))


def test_cli_import_map_info_and_show_map(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_map_server(tmp_path / "plan.yaml", floor_plan(), RES, (-1.0, -1.0, 0.0))
    (tmp_path / "plan.starts.csv").write_text("x_m,y_m\n3.0,8.0\n20.0,8.0\n")
    assert (
        main(["import-map", str(tmp_path / "plan.yaml"), "--out", str(tmp_path / "out.csv")]) == 0
    )
    out = capsys.readouterr().out
    assert "segments" in out and "0 gaps closed" in out
    np.testing.assert_array_equal(
        read_segments(tmp_path / "out.csv").segments, load_map(tmp_path / "plan.yaml").segments
    )
    assert (tmp_path / "out.starts.csv").read_text() == (tmp_path / "plan.starts.csv").read_text()
    assert main(["map-info", str(tmp_path / "plan.yaml"), "--json"]) == 0
    info = yaml.safe_load(capsys.readouterr().out)
    csv_info = (main(["map-info", str(tmp_path / "out.csv"), "--json"]), capsys.readouterr().out)
    assert info["interior_area_m2"] == yaml.safe_load(csv_info[1])["interior_area_m2"]
    assert main(["show-map", str(tmp_path / "plan.yaml"), "--out", str(tmp_path / "p.png")]) == 0
    assert iio.imread(tmp_path / "p.png").shape[0] > 100


def test_cli_bad_map_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = write_yaml(tmp_path / "bad.yaml", free_thresh=0.9)
    out = tmp_path / "o.csv"
    assert main(["import-map", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"darepro: error: {p}: thresholds out of order")
    assert not out.exists()
    iio.imwrite(tmp_path / "plan.pgm", floor_plan())
    assert (
        main(["episode", "--map", str(tmp_path / "plan.pgm"), "--out", str(tmp_path / "ep")]) == 2
    )
    assert "needs its resolution" in capsys.readouterr().err
    assert not (tmp_path / "ep").exists()


def test_episode_on_a_yaml_map_equals_the_episode_on_its_import(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_map_server(tmp_path / "plan.yaml", floor_plan(200, 300), RES, (2.0, -1.0, 0.0))
    assert main(["import-map", str(tmp_path / "plan.yaml"), "--out", str(tmp_path / "p.csv")]) == 0
    for name in ("plan.yaml", "p.csv"):
        args = ["episode", "--map", str(tmp_path / name), "--start-at=5.0,4.0", "--quiet"]
        assert main([*args, "--out", str(tmp_path / name.replace(".", "_"))]) == 0
    a = json.loads((tmp_path / "plan_yaml" / "result.json").read_text())
    b = json.loads((tmp_path / "p_csv" / "result.json").read_text())
    assert a["d_T_m"] == b["d_T_m"] > 0 and a["termination"] == "no_reachable_frontier"
    assert a["map"]["sha256"] == b["map"]["sha256"]
    capsys.readouterr()
    cluttered = tmp_path / "clutter.csv"
    args = ["--start", "0", "--role", "truth", "--out", str(cluttered)]
    write_map_server(tmp_path / "big.yaml", floor_plan(), RES)
    assert main(["make-clutter", "--map", str(tmp_path / "big.yaml"), *args]) == 0
    assert len(read_segments(cluttered)) > len(load_map(tmp_path / "big.yaml"))


def test_scale_and_raw_states_and_in_between_pixels_are_walls(tmp_path: Path) -> None:
    img = np.full((120, 160), BLACK, np.uint8)
    img[10:110, 10:150] = WHITE
    img[10:110, 80:82] = 128  # a grey wall: between the thresholds in scale mode
    write_map_server(tmp_path / "s.yaml", img, RES, mode="scale")
    raster = read_raster(tmp_path / "s.yaml")
    occ, free, unknown = raster.states()
    assert unknown[50, 80] and 0 < raster.values[50, 80] < 100 and free[50, 50] and occ[0, 0]
    imp = import_raster(tmp_path / "s.yaml")  # the grey wall splits the room: largest half
    assert imp.free_area_m2 == pytest.approx(70 * 100 * RES * RES)
    raw = np.full((120, 160), 100, np.uint8)  # raw: the grey value is the occupancy percent
    raw[10:110, 10:150] = 0
    raw[60, 60] = 50  # 0.5: neither above 0.65 nor below 0.196: unknown
    write_map_server(tmp_path / "r.yaml", raw, RES, mode="raw")
    occ, free, unknown = read_raster(tmp_path / "r.yaml").states()
    assert occ[0, 0] and free[50, 50] and unknown[60, 60]


def test_the_interior_is_the_largest_region_on_the_grid_or_the_one_asked_for(
    tmp_path: Path,
) -> None:
    img, _ = leaky_plan(gap_px=1)
    img[185:198, 100:120] = BLACK  # a small closed room outside the building
    img[187:196, 102:118] = WHITE
    write_map_server(tmp_path / "leak.yaml", img, RES)
    imp = import_raster(tmp_path / "leak.yaml")
    assert imp.free_area_m2 == pytest.approx(INSIDE_M2, abs=3 * RES * RES)
    raster = read_raster(tmp_path / "leak.yaml")
    closet = raster.pixel_center_m(191, 110)
    small = import_raster(tmp_path / "leak.yaml", RasterOptions(interior_at=closet))
    assert small.free_area_m2 == pytest.approx(9 * 16 * RES * RES)
    outside = raster.pixel_center_m(5, 5)
    ring = import_raster(tmp_path / "leak.yaml", RasterOptions(interior_at=outside))
    assert ring.interior[0].all() and not ring.interior[100, 100]


def test_episode_start_at_picks_the_interior_of_the_start(tmp_path: Path) -> None:
    img = np.full((200, 300), BLACK, np.uint8)
    img[10:190, 10:200] = WHITE  # the larger room: x 0.5-10, y 0.5-9.5 m
    img[10:190, 210:290] = WHITE  # a smaller room beside it: x 10.5-14.5 m
    write_map_server(tmp_path / "two.yaml", img, RES)
    args = ["episode", "--map", str(tmp_path / "two.yaml"), "--quiet"]
    assert main([*args, "--start-at=12.5,5.0", "--out", str(tmp_path / "small")]) == 0
    doc = json.loads((tmp_path / "small" / "result.json").read_text())
    assert doc["known_interior_fraction"] > 0.99
    assert doc["d_T_m"] < 30  # explored the 4 x 9 m room only


def test_a_free_strip_narrower_than_a_cell_to_the_image_edge_is_no_leak(tmp_path: Path) -> None:
    """The wall 0.2 m from the image's edge, the strip between them free, a 0.3 m gap in the
    wall: the code before refused it ("through 0 gap(s) ... --close-gaps 0.30", which did
    not help); no free cell fits the strip, so the room alone is the interior."""
    img = np.full((200, 300), UNKNOWN_GREY, np.uint8)
    img[20:180, 4:280] = BLACK
    img[22:178, 6:278] = WHITE
    img[0:200, 0:4] = WHITE  # the 0.2 m strip along the left edge, top to bottom
    img[90:96, 4:6] = WHITE  # a 0.3 m gap through the 0.1 m wall
    write_map_server(tmp_path / "strip.yaml", img, RES)
    imp = import_raster(tmp_path / "strip.yaml")
    assert imp.leaks == [] and imp.edge_m == 0 and imp.notes() == []
    assert not imp.interior[:, 0].any()  # the strip at the edge is not the interior
    world = load_world(tmp_path / "strip.yaml")
    img[0:200, 0:4] = UNKNOWN_GREY  # the same room without the strip
    write_map_server(tmp_path / "room.yaml", img, RES)
    room = load_world(tmp_path / "room.yaml")
    assert one_component(world)
    np.testing.assert_array_equal(world.interior, room.interior)  # the same free cells
