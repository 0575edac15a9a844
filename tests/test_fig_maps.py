"""Fig. 3: the maps side by side, written as PNG and PDF."""

from pathlib import Path

import numpy as np

from catalogue import world_of
from darepro.analysis.fig_maps import truth_image
from darepro.cli import main

MAPS = Path(__file__).resolve().parent.parent / "maps"


def test_truth_image_colours():
    world, start = world_of("small_room")
    img = truth_image(world)
    assert img.shape == (*world.frame.shape, 3)
    assert (img[start] == 1.0).all()
    face = world.occupied & np.roll(world.interior, 1, axis=0)  # wall cell below an interior one
    assert face.any() and (img[face] == 0.0).all()
    assert (img[~world.interior & ~world.occupied] == 0.62).all()


def test_fig_maps_cli(tmp_path, capsys):
    out = tmp_path / "fig3.png"
    maps = [str(MAPS / f"{m}.csv") for m in ("office", "cave", "maze")]
    assert main(["fig-maps", "--maps", *maps, "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-"
    assert main(["fig-maps", "--maps", maps[2], "--example", "10", "--out", str(out)]) == 2
    assert "example: 10 is out of range" in capsys.readouterr().err


def test_truth_image_marks_only_wall_faces_black():
    world, _ = world_of("pillared_hall")
    img = truth_image(world)
    black = (img == 0.0).all(axis=2)
    assert black.sum() <= world.occupied.sum()
    assert np.isin(img, [0.0, 0.62, 1.0]).all()
