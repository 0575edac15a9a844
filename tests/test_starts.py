import numpy as np
import pytest

from catalogue import world_of
from darepro.errors import MapFileError, StartLocationError
from darepro.world.starts import (
    farthest_point_starts,
    read_starts,
    start_cells,
    starts_path_for,
    write_starts,
)


def test_farthest_point_starts_are_interior_distinct_and_deterministic():
    w, _ = world_of("pillared_hall")
    a = farthest_point_starts(w, 10, seed=0)
    assert a.shape == (10, 2)
    assert len({tuple(c) for c in a.tolist()}) == 10
    assert w.interior[a[:, 0], a[:, 1]].all()
    assert np.array_equal(a, farthest_point_starts(w, 10, seed=0))
    assert not np.array_equal(a, farthest_point_starts(w, 10, seed=1))


def test_starts_spread_out():
    w, _ = world_of("corridor")
    s = farthest_point_starts(w, 2, seed=0)
    xs = np.sort(w.frame.center_of(s)[:, 0])
    assert xs[0] < 3 or xs[1] > 27  # the second start is at the far end of the first


def test_starts_file_round_trip_and_lookup(tmp_path):
    w, _ = world_of("l_room_with_door")
    cells = farthest_point_starts(w, 4)
    mp = tmp_path / "room.csv"
    mp.write_text("0,0,1,1\n")
    write_starts(starts_path_for(mp), w, cells)
    assert starts_path_for(mp).name == "room.starts.csv"
    assert np.array_equal(read_starts(starts_path_for(mp), w), cells)
    assert np.array_equal(start_cells(w, mp), cells)


def test_bad_starts_files(tmp_path):
    w, _ = world_of("small_room")
    p = tmp_path / "s.csv"
    p.write_text("x_m,y_m\n1.125,1.125\n0.0,0.0\n")
    with pytest.raises(StartLocationError, match=r"s\.csv:3.*touches a wall"):
        read_starts(p, w)
    p.write_text("x_m,y_m\n1.125;1.125\n")
    with pytest.raises(MapFileError, match=r"s\.csv:2: expected x_m,y_m"):
        read_starts(p, w)
