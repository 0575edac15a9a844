import numpy as np
import pytest

from darepro.cli import main


def test_snapshot_writes_the_distance_advantage_state(tmp_path, capsys):
    out = tmp_path / "state.npz"
    assert (
        main(
            [
                "snapshot",
                "--map",
                "maps/maze.csv",
                "--start",
                "1",
                "--step",
                "30",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    d = np.load(out)
    r0, r1, c0, c1 = d["window"]
    assert d["advantage"].shape == (r1 - r0, c1 - c0)
    assert d["grid"].shape == d["frontier"].shape
    adv = d["advantage"]
    assert np.isfinite(adv).sum() > 50  # reachable unexplored cells and frontiers
    # frontier cells inside the window carry an advantage; the chosen goal has the largest
    fr = d["frontier"][r0:r1, c0:c1]
    assert np.isfinite(adv[fr]).all()
    g = d["goal"] - [r0, c0]
    assert adv[g[0], g[1]] == pytest.approx(np.nanmax(np.where(fr, adv, np.nan)))
    assert int(d["step"]) >= 30


def test_snapshot_beyond_the_episode_is_an_error(tmp_path, capsys):
    out = tmp_path / "state.npz"
    assert (
        main(["snapshot", "--map", "maps/maze.csv", "--step", "10000000", "--out", str(out)]) == 2
    )
    assert "before reaching step 10000000" in capsys.readouterr().err
    assert not out.exists()
