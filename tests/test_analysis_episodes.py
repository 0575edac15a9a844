import math
import subprocess
import sys

import pandas as pd
import pytest

from darepro.analysis.episodes import (
    EPISODE_COLUMNS,
    ResultFileError,
    episode_row,
    episodes_frame,
    find_result_files,
    read_episodes,
    write_episodes,
)
from darepro.cli import main
from darepro.results import write_result
from test_analysis_synthetic import doc, synthetic_docs, write_run


def test_fields_come_from_config_and_tags_not_from_directories(tmp_path):
    # a misleading directory name: the row follows the document
    d = doc("office_cluttered", "ig", 4, 10.0, prediction="clean", gain="naive", lam=2.0, c_p=5.0)
    write_result(tmp_path / "maze" / "nf" / "result.json", d)
    (row,) = episodes_frame(find_result_files([tmp_path])).to_dict("records")
    assert row["truth"] == "office_cluttered"
    assert row["prediction"] == "clean"
    assert (row["planner"], row["gain"], row["lambda_m"], row["c_p"], row["start"]) == (
        "ig",
        "naive",
        2.0,
        5.0,
        4,
    )


def test_fields_that_do_not_apply_are_empty():
    nf = episode_row(doc("maze", "nf", 0, 1.0), "a")
    assert nf["gain"] == "" and math.isnan(nf["lambda_m"]) and math.isnan(nf["c_p"])
    true = episode_row(doc("maze", "ig", 0, 1.0, gain="true", lam=2.0, c_p=5.0), "b")
    assert true["gain"] == "true" and true["lambda_m"] == 2.0 and math.isnan(true["c_p"])
    da = episode_row(doc("maze", "da", 0, 1.0), "c")
    assert da["c_p"] == math.inf and da["gain"] == ""


def test_without_tags_the_map_names_truth_and_prediction():
    d = doc("maze", "da", 1, 1.0)
    d["tags"] = {}
    d["map"]["prediction_map"] = "maps/other.csv"
    row = episode_row(d, "x")
    assert (row["truth"], row["prediction"], row["start"]) == ("maze", "other", 1)


def test_a_start_tag_that_disagrees_with_the_index_is_an_error():
    d = doc("maze", "nf", 1, 1.0)
    d["tags"]["start"] = "2"
    with pytest.raises(ResultFileError, match="start index 1 but tag start='2'"):
        episode_row(d, "x.json")


def test_a_document_without_config_is_an_error():
    with pytest.raises(ResultFileError, match=r"x\.json: not a darepro result document"):
        episode_row({"d_T_m": 1.0}, "x.json")


def test_two_files_for_one_episode_are_an_error(tmp_path):
    for name in ("a", "b"):
        write_result(tmp_path / name / "result.json", doc("maze", "nf", 0, 1.0))
    with pytest.raises(ResultFileError, match="2 episodes share truth='maze'"):
        episodes_frame(find_result_files([tmp_path]))


def test_a_missing_path_is_an_error(tmp_path):
    with pytest.raises(ResultFileError, match="no such file"):
        find_result_files([tmp_path / "nope"])
    with pytest.raises(ResultFileError, match=r"no result\.json found"):
        find_result_files([tmp_path])


def test_csv_round_trip_keeps_values_and_order(tmp_path):
    root = write_run(tmp_path / "run", synthetic_docs())
    frame = episodes_frame(find_result_files([root]))
    write_episodes(tmp_path / "e.csv", frame)
    back = read_episodes(tmp_path / "e.csv")
    assert list(back.columns) == list(EPISODE_COLUMNS)
    pd.testing.assert_frame_equal(back, frame, check_dtype=False)
    assert (back["c_p"] == math.inf).any() and back["c_p"].isna().any()
    # sorted by the key, deterministically
    again = episodes_frame(list(reversed(find_result_files([root]))))
    assert again["result"].tolist() == frame["result"].tolist()


def test_read_episodes_names_a_missing_column(tmp_path):
    (tmp_path / "e.csv").write_text("truth,planner\nmaze,nf\n")
    with pytest.raises(ResultFileError, match="missing columns prediction"):
        read_episodes(tmp_path / "e.csv")


def test_aggregate_flags_unfinished_episodes_loudly(tmp_path, capsys):
    write_result(tmp_path / "r" / "a" / "result.json", doc("maze", "nf", 0, 5.0))
    write_result(
        tmp_path / "r" / "b" / "result.json",
        doc("maze", "nf", 1, 3.0, termination="budget_exhausted"),
    )
    out = tmp_path / "summary" / "episodes.csv"
    assert main(["aggregate", str(tmp_path / "r"), "--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert "1 of 2 episodes did not finish" in cap.err
    assert "budget_exhausted" in cap.err and "r/b/result.json" in cap.err
    frame = read_episodes(out)
    assert frame["finished"].tolist() == [True, False]
    assert frame["termination"].tolist() == ["no_reachable_frontier", "budget_exhausted"]


def test_aggregate_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "result.json").write_text("{not json")
    out = tmp_path / "e.csv"
    assert main(["aggregate", str(tmp_path / "r"), "--out", str(out)]) == 2
    assert "cannot read a result document" in capsys.readouterr().err
    assert not out.exists()


def test_aggregate_reads_real_episodes(tmp_path):
    """Two real episodes on the maze, cut short by the step budget: both flagged unfinished."""
    common = ["--map", "maps/maze.csv", "--max-steps", "15", "--quiet", "--tag", "truth=maze"]
    for planner, extra in (("nf", []), ("ig", ["--set", "planner.params.gain=true"])):
        cmd = [sys.executable, "-m", "darepro.cli", "episode", *common, "--planner", planner]
        cmd += [*extra, "--start", "1", "--out", str(tmp_path / planner)]
        subprocess.run(cmd, check=True, capture_output=True)
    frame = episodes_frame(find_result_files([tmp_path]))
    assert frame["planner"].tolist() == ["ig", "nf"]
    assert frame["truth"].tolist() == ["maze", "maze"]
    assert frame["start"].tolist() == [1, 1]
    assert frame["gain"].tolist() == ["true", ""]
    assert frame["c_p"].isna().all()  # true gain and NF ignore predictions
    assert frame["lambda_m"].iloc[0] == 4.0 and math.isnan(frame["lambda_m"].iloc[1])
    assert not frame["finished"].any()
    assert set(frame["termination"]) == {"budget_exhausted"}
    assert (frame["steps"] == 15).all()
