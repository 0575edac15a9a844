import copy
import math

import pytest
import yaml

from darepro.analysis.experiments import (
    NF,
    Method,
    analysis_config,
    in_config,
    load_analysis_config,
    select,
)
from darepro.analysis.paper import load_paper_values
from darepro.analysis.table_text import table1_latex, table1_markdown, table2_markdown
from darepro.analysis.tables import comparisons, table1, table2
from darepro.cli import main
from darepro.errors import ConfigError
from test_analysis_synthetic import CONFIG, frame_of, synthetic_docs, write_run

INF = math.inf
DA = ("maze", "same", "da", "", math.nan, INF)
IG = ("maze", "same", "ig", "naive", 4.0, INF)


@pytest.fixture
def cfg():
    return analysis_config(copy.deepcopy(CONFIG), "test.yaml")


@pytest.fixture
def frame(tmp_path):
    # DA from start 2 is 30 m longer than the model; IG from start 1 did not finish
    over = {(*DA, 2): {"d_T": 880.0}, (*IG, 1): {"termination": "budget_exhausted"}}
    return frame_of(synthetic_docs(overrides=over), tmp_path)


def _row(t, **kw):
    m = t
    for k, v in kw.items():
        m = m[m[k] == v]
    (r,) = m.to_dict("records")
    return r


def test_table1_by_hand(frame, cfg):
    t = table1(frame, cfg, load_paper_values())
    assert t[["env", "method"]].values.tolist() == [
        ["maze", "nf"],
        ["maze", "da"],
        ["maze", "ig"],
        ["cave", "nf"],
        ["cave", "da"],
        ["cave", "ig"],
    ]
    nf = _row(t, env="maze", method="nf")
    assert (nf["d_T_mean_m"], nf["d_T_std_m"]) == (pytest.approx(1010.0), pytest.approx(10.0))
    da = _row(t, env="maze", method="da")
    # DA: 850, 860, 880 against NF 1000, 1010, 1020 -> per start -150, -150, -140
    assert da["d_T_mean_m"] == pytest.approx((850 + 860 + 880) / 3)
    assert da["delta_nf_mean_m"] == pytest.approx(-440 / 3)
    assert da["delta_nf_std_m"] == pytest.approx(
        math.sqrt(2 * (10 / 3) ** 2 + (20 / 3) ** 2) / math.sqrt(2)
    )
    assert da["ratio_nf"] == pytest.approx(((850 + 860 + 880) / 3) / 1010)
    assert da["n_paired"] == 3
    assert da["delta_ci_low_m"] <= da["delta_nf_mean_m"] <= da["delta_ci_high_m"]
    # the paper's numbers and ratio, from paper_values.yaml
    assert (da["paper_d_T_mean_m"], da["paper_delta_nf_mean_m"]) == (1249.5, -128.3)
    assert da["paper_ratio_nf"] == pytest.approx(1249.5 / 1377.8)
    assert da["flag"] == ""


def test_table1_excludes_unfinished_episodes_and_flags_them(frame, cfg):
    ig = _row(table1(frame, cfg, load_paper_values()), env="maze", method="ig")
    assert (ig["n"], ig["found"], ig["unfinished"]) == (2, 3, 1)
    assert ig["flag"] == "1 unfinished excluded"
    # IG = 1000 * 1.13 + 10 k for k = 0, 2 only; Δ paired over the same two starts
    assert ig["d_T_mean_m"] == pytest.approx(1130.0 + 10.0)
    assert ig["delta_nf_mean_m"] == pytest.approx(130.0) and ig["n_paired"] == 2


def test_table1_markdown_marks_flagged_cells_and_lists_why(frame, cfg):
    t = table1(frame, cfg, load_paper_values())
    md = table1_markdown(t, cfg)
    assert "1140.0 (14.1) †" in md
    assert "† IG (naive, λ=4, c_p=inf), maze: 1 unfinished excluded" in md
    assert "1249.5 (27.5)" in md and "sample std, ddof=1" in md
    tex = table1_latex(t, cfg)
    assert r"\toprule" in tex and r"\bottomrule" in tex and r"\textsuperscript{\dag}" in tex
    assert r"\multicolumn{2}{c}{Maze} & \multicolumn{2}{c}{Cave}" in tex


def test_table2_uses_the_nf_episodes_whatever_the_prediction_tag(frame, cfg):
    t = table2(frame, cfg, load_paper_values())
    assert len(t) == 9
    nf = t[t["method"] == "nf"]
    # NF ran once on the cluttered truth (prediction "same"): both cluttered rows show it
    assert nf["d_T_mean_m"].tolist() == pytest.approx([1010.0, 1090.0, 1090.0])
    assert (nf["n"] == 3).all()
    da = _row(t, method="da", environment="cluttered", prediction="cluttered")
    assert da["d_T_mean_m"] == pytest.approx(850 * 1.1 + 10)
    assert da["ratio_nf"] == pytest.approx((850 * 1.1 + 10) / 1090.0)
    assert da["ratio_clean_nf"] == pytest.approx((850 * 1.1 + 10) / 1010.0)
    assert da["paper_d_T_mean_m"] == 1812.0
    assert da["paper_ratio_clean_nf"] == pytest.approx(1812.0 / 1892.5)
    md = table2_markdown(t, cfg)
    assert "| DA (c_p=inf) | cluttered | cluttered |" in md


def test_select_does_not_fall_back_for_methods_that_use_predictions(frame):
    assert select(frame, "maze_cluttered", "nonsense", Method("da", c_p=INF)).empty
    assert len(select(frame, "maze_cluttered", "nonsense", NF)) == 3


def test_comparisons_cover_every_experiment_and_agree_with_table1(frame, cfg):
    c = comparisons(frame, cfg)
    assert set(c["experiment"]) == {"table1", "table2", "fig1", "fig5"}
    t1 = table1(frame, cfg, load_paper_values())
    for planner in ("da", "ig"):
        a = _row(c, experiment="table1", env="maze", planner=planner)
        b = _row(t1, env="maze", method=planner)
        assert (a["mean_diff_m"], a["ci_low_m"], a["wilcoxon_p"]) == (
            b["delta_nf_mean_m"],
            b["delta_ci_low_m"],
            b["wilcoxon_p"],
        )
    # clutter against the same method in the clean environment
    cl = c[(c["experiment"] == "table2") & (c["ref_truth"] != c["truth"])]
    assert len(cl) == 6 and (cl["ref_truth"] == "maze").all()
    nf_cl = _row(cl, planner="nf", prediction="cluttered")
    assert nf_cl["mean_diff_m"] == pytest.approx(80.0)  # 1000 * 0.08
    # fig1 leaves lambda = 0 out (it is NF itself); 3 lambdas x 2 estimators remain
    assert len(c[c["experiment"] == "fig1"]) == 6
    assert comparisons(frame, cfg).equals(c)  # seeded: the same intervals every time


def test_in_config_keeps_the_configs_starts(frame):
    small = analysis_config({**copy.deepcopy(CONFIG), "starts": 2})
    assert set(in_config(frame, small)["start"]) == {0, 1}


def test_config_reads_inf_and_leaves_out_absent_sections():
    doc = copy.deepcopy(CONFIG)
    doc["fig5"]["c_p"] = [".inf", 2, 0]
    del doc["table2"], doc["fig1"]
    cfg = analysis_config(doc)
    assert cfg.fig5_c_p == (0.0, 2.0, INF)
    assert cfg.table2_env is None and cfg.fig1_env is None and cfg.fig1_lambdas == ()
    assert cfg.bootstrap_samples == 500 and cfg.starts == 3


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("starts", 0, r"starts = 0; expected an integer >= 1"),
        ("lambda_default", "big", r"lambda_default = 'big'; expected a finite number"),
        ("fig5", {"env": "maze", "c_p": [-1]}, r"fig5.c_p = \[-1\]; expected a non-empty list"),
        ("table1", {"envs": []}, r"table1.envs = \[\]; expected a non-empty list"),
        ("stats", {"bootstrap_samples": 1.5}, r"stats.bootstrap_samples = 1.5"),
    ],
)
def test_bad_config_values_name_the_key(key, value, match):
    doc = {**copy.deepcopy(CONFIG), key: value}
    with pytest.raises(ConfigError, match="c.yaml: " + match):
        analysis_config(doc, "c.yaml")


def test_load_config_of_a_missing_file_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read the workflow config"):
        load_analysis_config(tmp_path / "none.yaml")


def test_make_table_writes_csv_md_tex(tmp_path, capsys):
    over = {(*IG, 1): {"termination": "budget_exhausted"}}
    root = write_run(tmp_path / "run", synthetic_docs(overrides=over))
    csv = root / "summary" / "episodes.csv"
    assert main(["aggregate", str(root / "episodes"), "--out", str(csv)]) == 0
    cfg = str(root / "summary" / "config.yaml")
    for name in ("table1", "table2", "comparisons"):
        prefix = root / "tables" / name
        args = ["make-table", name, "--episodes", str(csv), "--config", cfg]
        assert main([*args, "--out-prefix", str(prefix)]) == 0
        for suffix in (".csv", ".md", ".tex"):
            assert (root / "tables" / f"{name}{suffix}").stat().st_size > 200
    err = capsys.readouterr().err
    assert "warning: table1 IG (naive, λ=4, c_p=inf): 1 unfinished excluded" in err
    assert (
        "experiment,env,truth,prediction,method"
        in (root / "tables" / "comparisons.csv").read_text()
    )


def test_make_table_without_its_section_exits_2_and_writes_nothing(tmp_path, capsys):
    doc = copy.deepcopy(CONFIG)
    del doc["table2"]
    root = write_run(tmp_path / "run", synthetic_docs(), doc)
    csv = root / "summary" / "episodes.csv"
    main(["aggregate", str(root / "episodes"), "--out", str(csv)])
    prefix = tmp_path / "t" / "table2"
    args = ["make-table", "table2", "--episodes", str(csv)]
    assert (
        main(
            [*args, "--config", str(root / "summary" / "config.yaml"), "--out-prefix", str(prefix)]
        )
        == 2
    )
    assert "no table2 section" in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


def test_make_table_with_no_matching_episodes_exits_2(tmp_path, capsys):
    doc = copy.deepcopy(CONFIG)
    doc["table1"] = {"envs": ["office"]}
    root = write_run(tmp_path / "run", synthetic_docs(), CONFIG)
    (root / "summary" / "other.yaml").write_text(yaml.safe_dump(doc))
    csv = root / "summary" / "episodes.csv"
    main(["aggregate", str(root / "episodes"), "--out", str(csv)])
    args = [
        "make-table",
        "table1",
        "--episodes",
        str(csv),
        "--config",
        str(root / "summary" / "other.yaml"),
    ]
    assert main([*args, "--out-prefix", str(tmp_path / "t" / "table1")]) == 2
    assert "no episode matches table1" in capsys.readouterr().err
    assert not (tmp_path / "t").exists()


@pytest.mark.parametrize("starts", [3, 5])
def test_intervals_from_fewer_than_five_starts_are_marked_in_every_table(tmp_path, starts):
    from darepro.analysis.table_text import comparisons_latex, comparisons_markdown

    config = {**copy.deepcopy(CONFIG), "starts": starts}
    frame = frame_of(synthetic_docs(config), tmp_path)
    cfg = analysis_config(config, "test.yaml")
    t1 = table1(frame, cfg, load_paper_values())
    c = comparisons(frame, cfg)
    texts = {
        "table1": table1_markdown(t1, cfg),
        "table2": table2_markdown(table2(frame, cfg, load_paper_values()), cfg),
        "comparisons": comparisons_markdown(c, cfg),
    }
    latex = comparisons_latex(c, cfg)
    note = "‡ interval from fewer than 5 start locations (n = 3)"
    for name, text in texts.items():
        rows = [line for line in text.splitlines() if line.startswith("| ") and "] " in line]
        if starts < 5:
            assert rows and all("] ‡" in line for line in rows), name
            assert note in text, name
        else:
            assert "‡" not in text, name
    assert (r"\textsuperscript{\ddag}" in latex) == (starts < 5)
