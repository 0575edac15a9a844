import numpy as np
import pytest
from shapely.geometry import LineString, MultiPolygon, Polygon, box

from darepro.errors import MapFileError
from darepro.world.mapfile import read_segments, segments_from_geometry, write_segments


def test_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(1)
    seg = rng.uniform(-50, 50, (100, 4))
    write_segments(tmp_path / "m.csv", seg)
    back = read_segments(tmp_path / "m.csv")
    assert np.array_equal(back.segments, seg)
    assert (tmp_path / "m.csv").read_text().splitlines()[0].count(",") == 3  # no header


def test_rounded_writing_is_deterministic(tmp_path):
    seg = np.array([[0.1234567, 1, 2, 3]])
    write_segments(tmp_path / "a.csv", seg, decimals=3)
    assert (tmp_path / "a.csv").read_text() == "0.123,1.000,2.000,3.000\n"


def test_comments_blank_lines_and_zero_length_segments_are_skipped(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("# walls\n0,0,1,0\n\n2,2,2,2\n 1 , 0 , 1 , 1 \n")
    assert read_segments(p).segments.tolist() == [[0, 0, 1, 0], [1, 0, 1, 1]]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("0,0,1,0\n0,0,abc,1\n", r"m\.csv:2: field 3 is not a number: 'abc'"),
        ("0,0,1,0\n0,0,1\n", r"m\.csv:2: expected 4 comma-separated numbers"),
        ("0,0,1,0,5\n", r"m\.csv:1: expected 4 comma-separated numbers x0,y0,x1,y1, got 5"),
        ("0,nan,1,0\n", r"m\.csv:1: field 2 is not finite: 'nan'"),
        ("0,0,inf,0\n", r"m\.csv:1: field 3 is not finite"),
        ("1,1,1,1\n2,2,2,2\n", r"m\.csv: map file has only zero-length segments \(2\)"),
        ("", r"m\.csv: map file has no segments"),
        ("\n# nothing\n", r"m\.csv: map file has no segments"),
    ],
)
def test_bad_files_name_file_and_line(tmp_path, text, match):
    p = tmp_path / "m.csv"
    p.write_text(text)
    with pytest.raises(MapFileError, match=match):
        read_segments(p)


def test_missing_file(tmp_path):
    with pytest.raises(MapFileError, match="no such map file"):
        read_segments(tmp_path / "nope.csv")


def test_failed_write_leaves_nothing(tmp_path, monkeypatch):
    import errno

    import darepro.outputs as outputs
    from darepro.errors import OutputError

    def boom(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(outputs.os, "replace", boom)
    with pytest.raises(OutputError, match=r"m\.csv: no space left on the device; nothing was"):
        write_segments(tmp_path / "m.csv", np.zeros((1, 4)) + [0, 0, 1, 1])
    assert list(tmp_path.iterdir()) == []


def test_segments_from_shapely():
    holed = Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], holes=[[(1, 1), (2, 1), (2, 2), (1, 2)]])
    assert segments_from_geometry(holed).shape == (8, 4)
    assert segments_from_geometry(MultiPolygon([box(0, 0, 1, 1), box(2, 2, 3, 3)])).shape == (8, 4)
    assert segments_from_geometry([LineString([(0, 0), (1, 0), (1, 1)])]).tolist() == [
        [0, 0, 1, 0],
        [1, 0, 1, 1],
    ]


def test_atomic_writes_get_ordinary_permissions(tmp_path):
    import os

    write_segments(tmp_path / "m.csv", np.array([[0.0, 0.0, 1.0, 1.0]]))
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "m.csv").stat().st_mode & 0o777 == 0o666 & ~mask
