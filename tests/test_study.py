"""The map study: its design, its commands, its statistics and its report (darepro.study).

The workflow itself (the smoke study end to end, and through a one-node SLURM cluster) is
tests/test_study_workflow.py; the committed results/study/ is tied to its tables here.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy import stats as sps

from darepro.analysis import study as st
from darepro.analysis.study_report import MIN_TREND_MAPS, majority, study_markdown, trend
from darepro.analysis.table_text import frame_csv
from darepro.cli import main
from darepro.errors import ConfigError
from darepro.study import (
    PAPER,
    folder_maps,
    generated_name,
    map_name,
    result_paths,
    study_design,
)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "maps" / "study-example"


def section(**over):
    """A small study section: two generated families, both protocols."""
    doc = {
        "families": {
            "office": {"generator": "office", "maps": 5, "first_seed": 1},
            "maze": {"generator": "maze", "maps": 3},
        },
        "starts": 2,
        "runs": {"paper": {"nf": "all", "da": "all", "ig": 2}, "public_code": {"nf": 2, "da": 1}},
        "maps_per_job": 2,
    }
    doc.update(over)
    return doc


# --------------------------------------------------------------------------------------
# The design


def test_generated_families_have_one_seed_per_map_and_chunks_cover_them():
    s = study_design(section(), root=ROOT)
    office = s.family("office")
    assert [m.seed for m in office.maps] == [1, 2, 3, 4, 5]
    assert [m.name for m in office.maps] == [generated_name("office", k) for k in range(1, 6)]
    assert [m.seed for m in s.family("maze").maps] == [1, 2, 3]  # first_seed defaults to 1
    # chunks of 2 maps: 3 for the offices, 2 for the mazes
    assert [(j.family, j.chunk, len(j.maps)) for j in s.map_jobs()] == [
        ("office", 0, 2),
        ("office", 1, 2),
        ("office", 2, 1),
        ("maze", 0, 2),
        ("maze", 1, 1),
    ]
    assert s.maps_of("office", PAPER, "ig") == office.maps[:2]
    assert s.maps_of("maze", "public_code", "nf") == s.family("maze").maps[:2]
    # every episode once: (5 + 5 + 2 + 2 + 1) offices + (3 + 3 + 2 + 2 + 1) mazes, 2 starts
    assert s.episodes == (15 + 11) * 2
    paths = result_paths(s)
    assert len(paths) == len(set(paths)) == s.episodes


def test_a_family_set_to_null_is_left_out():
    doc = section()
    doc["families"]["office"] = None
    assert [f.name for f in study_design(doc).families] == ["maze"]
    doc["families"]["maze"] = None
    with pytest.raises(ConfigError, match="every family is left out"):
        study_design(doc)


def test_a_planner_or_protocol_set_to_null_is_left_out():
    doc = section()
    doc["runs"]["paper"]["ig"] = None
    s = study_design(doc)
    assert ("paper", "ig") not in {(r.protocol_name, r.planner) for r in s.runs}
    assert ("public_code", "nf") in {(r.protocol_name, r.planner) for r in s.runs}
    doc["runs"]["public_code"] = None
    assert {r.protocol_name for r in study_design(doc).runs} == {PAPER}
    doc["runs"]["paper"] = {"nf": None, "da": None}
    with pytest.raises(ConfigError, match=r"study\.runs\.paper: every planner is left out"):
        study_design(doc)
    doc["runs"]["paper"] = None
    with pytest.raises(ConfigError, match="every protocol is left out"):
        study_design(doc)


@pytest.mark.parametrize(
    ("runs", "match"),
    [
        ({"paper": {"da": "all"}}, r"no run of the baseline planner 'nf'"),
        ({"paper": {"nf": 5, "da": "all"}}, r"paper\.da: all maps, more than the baseline nf's 5"),
        ({"paper": {"nf": 2, "ig": 3}}, r"paper\.ig: 3 maps, more than the baseline nf's 2"),
        (
            {"paper": {"nf": "all", "dq": 1}},
            r"paper\.dq: unknown planner 'dq'; expected one of: da",
        ),
        ({"nosuch": {"nf": 1}}, r"study\.runs\.nosuch: no protocol file .*nosuch\.yaml"),
    ],
)
def test_bad_runs_are_refused_naming_the_key(runs, match):
    with pytest.raises(ConfigError, match=match):
        study_design(section(runs=runs), root=ROOT)


def test_an_unknown_generator_is_refused():
    with pytest.raises(ConfigError, match=r"families\.office\.generator: unknown environment"):
        study_design(section(families={"office": {"generator": "ofice", "maps": 1}}))


def test_a_folder_family_holds_every_map_file_once(tmp_path):
    folder = tmp_path / "lab"
    shutil.copytree(EXAMPLE, folder)
    (folder / "Floor 2.csv").write_bytes((EXAMPLE / "ring.csv").read_bytes())
    (folder / "notes.txt").write_text("not a map\n")
    (folder / "ring.starts.csv").write_text("x_m,y_m\n1.125,1.125\n")
    maps = folder_maps("lab", tmp_path)
    # the YAML and the image it names are one map; starts files and other files are not maps
    assert [(m.name, Path(m.path).name) for m in maps] == [
        ("floor_2", "Floor 2.csv"),
        ("hall", "hall.yaml"),
        ("ring", "ring.csv"),
    ]
    s = study_design(
        section(families={"lab": {"path": "lab", "resolution": 0.05}}), workdir=tmp_path
    )
    assert s.family("lab").folder == "lab"
    assert s.family("lab").import_options == {"resolution": 0.05}


def test_folder_family_errors(tmp_path):
    with pytest.raises(ConfigError, match="is not a folder"):
        folder_maps("nowhere", tmp_path)
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "a.starts.csv").write_text("x_m,y_m\n")
    with pytest.raises(ConfigError, match="holds no map file"):
        folder_maps("empty", tmp_path)
    (tmp_path / "two").mkdir()
    (tmp_path / "two" / "A.csv").write_text("0,0,1,0\n")
    (tmp_path / "two" / "a.CSV").write_text("0,0,1,0\n")
    with pytest.raises(ConfigError, match=r"are both map 'a'"):
        folder_maps("two", tmp_path)


def test_map_names_are_safe_for_paths():
    assert map_name("Lab 3rd floor (SLAM)") == "lab_3rd_floor__slam_"
    assert map_name("depot-2") == "depot-2"


# --------------------------------------------------------------------------------------
# The commands


def test_study_maps_writes_what_make_map_writes(tmp_path, capsys):
    assert main(["make-map", "maze", "--seed", "7", "--out", str(tmp_path / "m.csv")]) == 0
    out = tmp_path / "study"
    args = ["study-maps", "--family", "maze", "--generator", "maze", "--seeds", "7"]
    assert main([*args, "--starts", "2", "--out-dir", str(out)]) == 0
    name = generated_name("maze", 7)
    assert (out / f"{name}.csv").read_bytes() == (tmp_path / "m.csv").read_bytes()
    assert (out / f"{name}.starts.csv").read_bytes() == (tmp_path / "m.starts.csv").read_bytes()
    info = json.loads((out / f"{name}.info.json").read_text())
    assert (info["family"], info["name"], info["seed"], info["generator"]) == (
        "maze",
        name,
        7,
        "maze",
    )
    # the figures of darepro map-info --json
    capsys.readouterr()
    assert main(["map-info", str(tmp_path / "m.csv"), "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)
    for key in ("interior_area_m2", "loops", "dead_ends", "n_segments", "passages"):
        assert info[key] == ref[key]


def test_study_maps_imports_a_folder_and_samples_missing_starts(tmp_path):
    out = tmp_path / "maps"
    files = [str(EXAMPLE / "hall.yaml"), str(EXAMPLE / "ring.csv")]
    assert main(["study-maps", "--family", "lab", "--files", *files, "--out-dir", str(out)]) == 0
    for name, source in (("hall", files[0]), ("ring", files[1])):
        starts = (out / f"{name}.starts.csv").read_text().splitlines()
        assert starts[0] == "x_m,y_m" and len(starts) == 11  # sampled: 10 farthest points
        info = json.loads((out / f"{name}.info.json").read_text())
        assert (info["family"], info["name"], info["source"]) == ("lab", name, source)
    assert (out / "ring.csv").read_bytes() == (EXAMPLE / "ring.csv").read_bytes()


def test_study_maps_imports_a_slam_map_of_a_folder(tmp_path):
    """A SLAM-like map_server map (ragged walls, sub-cell gaps, unknown margin) opens as it is."""
    from darepro.world.raster import write_map_server
    from nav2_like import depot

    img, res = depot()
    write_map_server(tmp_path / "plans" / "depot.yaml", img, res, (-3.25, 1.5, 0.0))
    maps = folder_maps("plans", tmp_path)
    assert [m.name for m in maps] == ["depot"]
    out = tmp_path / "maps"
    source = str(tmp_path / str(maps[0].path))
    argv = ["study-maps", "--family", "slam", "--files", source, "--starts", "3"]
    assert main([*argv, "--out-dir", str(out)]) == 0
    info = json.loads((out / "depot.info.json").read_text())
    assert info["interior_components"] == 1 and info["passages"]["core_components"] == 1
    assert 300 < info["interior_area_m2"] < 30 * 15


def test_study_maps_refuses_a_map_with_too_few_starts(tmp_path):
    (tmp_path / "tiny.csv").write_bytes((EXAMPLE / "ring.csv").read_bytes())
    (tmp_path / "tiny.starts.csv").write_text("x_m,y_m\n1.125,1.125\n")
    args = ["study-maps", "--family", "lab", "--files", str(tmp_path / "tiny.csv")]
    assert main([*args, "--starts", "2", "--out-dir", str(tmp_path / "o")]) == 2


def test_study_episodes_equal_darepro_episode_and_record_their_cost(tmp_path):
    m = tmp_path / "ring.csv"
    m.write_bytes((EXAMPLE / "ring.csv").read_bytes())
    out = tmp_path / "E"
    args = ["study-episodes", "--maps", str(m), "--planner", "da", "--protocol", "paper"]
    args += ["--family", "lab", "--starts", "2", "--out-dir", str(out)]
    assert main([*args, "--cost", str(tmp_path / "cost.json")]) == 0
    for k in (0, 1):
        ref = tmp_path / f"ref{k}"
        assert (
            main(
                [
                    "episode",
                    "--map",
                    str(m),
                    "--planner",
                    "da",
                    "--start",
                    str(k),
                    "--out",
                    str(ref),
                    "--quiet",
                ]
            )
            == 0
        )
        a = json.loads((out / "ring" / f"s{k}" / "result.json").read_text())
        b = json.loads((ref / "result.json").read_text())
        assert a["tags"] == {"family": "lab", "map": "ring", "protocol": "paper", "start": str(k)}
        for key in ("d_T_m", "steps", "plans", "termination", "curves", "start"):
            assert a[key] == b[key]
    cost = json.loads((tmp_path / "cost.json").read_text())
    assert cost["maps"]["ring"]["episodes"] == 2
    assert cost["maps"]["ring"]["cpu_s"] > 0 and cost["peak_rss_mb"] > 50


# --------------------------------------------------------------------------------------
# The statistics


def episodes_frame(d_T, finished=None):
    """Episodes of one protocol: ``d_T[planner][map]`` is a list, one value per start."""
    rows = []
    for planner, by_map in d_T.items():
        for name, values in by_map.items():
            for k, v in enumerate(values):
                done = True if finished is None else finished.get((planner, name, k), True)
                rows.append(
                    dict(
                        family="f",
                        map=name,
                        protocol=PAPER,
                        planner=planner,
                        start=k,
                        d_T_m=v,
                        finished=done,
                    )
                )
    return pd.DataFrame(rows)


def tiny_study(maps=3, starts=2):
    return study_design(
        {
            "families": {"f": {"generator": "maze", "maps": maps}},
            "starts": starts,
            "runs": {"paper": {"nf": "all", "da": "all"}},
        }
    )


def test_maps_table_compares_means_over_starts_and_leaves_out_unfinished_maps():
    s = tiny_study(maps=2)
    e = episodes_frame(
        {"nf": {"a": [100.0, 110.0], "b": [90.0, 90.0]}, "da": {"a": [84.0, 84.0], "b": [99, 81]}},
        finished={("da", "b", 1): False},
    )
    t = st.maps_table(e, s)
    row = t[(t["map"] == "a") & (t["planner"] == "da")].iloc[0]
    assert row["ratio_to_baseline"] == pytest.approx(84.0 / 105.0)
    assert row["gain_vs_baseline"] == pytest.approx(1 - 84.0 / 105.0)
    b = t[(t["map"] == "b") & (t["planner"] == "da")].iloc[0]
    assert math.isnan(b["ratio_to_baseline"]) and b["note"] == "1 of 2 episodes unfinished"
    assert t[t["planner"] == "nf"]["ratio_to_baseline"].isna().all()


def test_ratios_count_shares_with_an_exact_interval():
    s = tiny_study(maps=10, starts=1)
    nf = {f"m{i}": [100.0] for i in range(10)}
    da = {f"m{i}": [90.0 if i < 8 else 105.0] for i in range(10)}
    t = st.ratios_table(st.maps_table(episodes_frame({"nf": nf, "da": da}), s), s, 500, 0)
    r = t.iloc[0]
    assert (r["maps"], r["shorter"], r["longer"]) == (10, 8, 2)
    ci = sps.binomtest(8, 10).proportion_ci(method="exact")
    assert (r["share_ci_low"], r["share_ci_high"]) == pytest.approx((ci.low, ci.high))
    assert r["median_ratio"] == pytest.approx(0.9)
    assert r["mean_delta_m"] == pytest.approx((8 * -10 + 2 * 5) / 10)
    assert r["wilcoxon_p"] == pytest.approx(sps.wilcoxon([-10] * 8 + [5] * 2).pvalue)
    assert majority(r) == "most maps" or r["share_ci_low"] <= 0.5


def test_spearman_and_its_bootstrap_interval():
    rng = np.random.default_rng(3)
    x = rng.normal(size=40)
    y = x + rng.normal(scale=0.5, size=40)
    rho, p = st.spearman(x, y)
    ref = sps.spearmanr(x, y)
    assert (rho, p) == pytest.approx((ref.statistic, ref.pvalue))
    lo, hi = st.spearman_interval(x, y, 2000, 0)
    assert lo < rho < hi and lo > 0.3 and hi <= 1.0
    assert st.spearman_interval(x, y, 2000, 0) == (lo, hi)  # seeded
    assert all(math.isnan(v) for v in st.spearman_interval([1.0] * 5, y[:5], 100, 0))


def test_connectivity_says_why_a_correlation_is_undefined():
    s = tiny_study(maps=4, starts=1)
    e = episodes_frame(
        {"nf": {f"m{i}": [100.0] for i in range(4)}, "da": {f"m{i}": [80.0 + i] for i in range(4)}}
    )
    maps = st.maps_table(e, s)
    info = pd.DataFrame(
        {
            "family": "f",
            "map": [f"m{i}" for i in range(4)],
            "loops_per_100m2": [1.0, 2.0, 3.0, 4.0],
            "dead_ends_per_100m2": 1.0,
            "loops": 6,
            "dead_ends": [1, 2, 3, 4],
            "interior_area_m2": 1300.0,
            "segments": [4, 3, 2, 1],
        }
    )
    c = st.connectivity_table(maps, info, s, 200, 0).set_index("measure")
    assert c.loc["loops_per_100m2", "rho"] == pytest.approx(-1.0)  # gain falls as loops rise
    assert c.loc["segments", "rho"] == pytest.approx(1.0)
    assert math.isnan(c.loc["loops", "rho"]) and c.loc["loops", "note"] == (
        "loops is the same on every map"
    )
    assert trend(c.loc["loops_per_100m2"]) == "cannot be judged on 4 maps"
    assert trend(c.loc["loops"]) == "is undefined"


def test_verdicts():
    every = {"maps": 20, "shorter": 20, "longer": 0, "share_ci_low": 0.83, "share_ci_high": 1.0}
    assert majority(every) == "every map"
    lo, hi = st.share_interval(15, 20)
    most = {"maps": 20, "shorter": 15, "longer": 5, "share_ci_low": lo, "share_ci_high": hi}
    assert majority(most) == "most maps" and majority(most, longer=True) == "a minority of maps"
    n = MIN_TREND_MAPS
    assert trend({"rho": 0.4, "rho_ci_low": 0.1, "rho_ci_high": 0.6, "maps": n}) == "rises"
    assert trend({"rho": -0.4, "rho_ci_low": -0.6, "rho_ci_high": -0.1, "maps": n}) == "falls"
    no = {"rho": 0.1, "rho_ci_low": -0.2, "rho_ci_high": 0.4, "maps": n}
    assert trend(no) == "shows no clear trend"
    few = {"rho": -1.0, "rho_ci_low": -1.0, "rho_ci_high": -1.0, "maps": n - 1}
    assert trend(few) == f"cannot be judged on {n - 1} maps"


def loops_rising(maps: list[str]) -> pd.DataFrame:
    """A family ``f``'s map_info table whose loops per 100 m² rise 0, 1, 2, ... map by map."""
    return pd.DataFrame(
        {
            "family": "f",
            "map": maps,
            "loops_per_100m2": np.arange(float(len(maps))),
            "dead_ends_per_100m2": 1.0,
            "loops": 1,
            "dead_ends": 1,
            "interior_area_m2": 1.0,
            "segments": 1,
        }
    )


def test_the_report_says_where_it_contradicts_the_paper():
    s = tiny_study(maps=12, starts=1)
    nf = {f"m{i}": [100.0] for i in range(12)}
    da = {f"m{i}": [95.0 if i < 5 else 101.0] for i in range(12)}  # shorter on 5 of 12
    maps = st.maps_table(episodes_frame({"nf": nf, "da": da}), s)
    ratios = st.ratios_table(maps, s, 200, 0)
    info = loops_rising(list(nf))
    conn = st.connectivity_table(maps, info, s, 200, 0)
    text = study_markdown(s, ratios, conn, 200, 0)
    first = text.split("\n\n")[1]  # the answer leads, in one paragraph
    assert first.startswith("Under the paper protocol, DA is shorter than NF on 5 of 12 f maps")
    assert (
        "Where this contradicts the paper: under the paper protocol DA is shorter than NF "
        "on only 5 of 12 f maps (no clear majority), not consistently" in first
    )
    assert "12 f maps generated by `darepro make-map maze` (seeds 1 to 12)" in text


@pytest.mark.parametrize(
    ("longer", "clause"), [(1, "1 of 20 is longer"), (3, "3 of 20 are longer")]
)
def test_the_report_counts_the_exceptions_of_most_maps(longer, clause):
    s = tiny_study(maps=20, starts=1)
    nf = {f"m{i}": [100.0] for i in range(20)}
    da = {f"m{i}": [101.0 if i < longer else 90.0] for i in range(20)}
    maps = st.maps_table(episodes_frame({"nf": nf, "da": da}), s)
    ratios = st.ratios_table(maps, s, 200, 0)
    info = loops_rising(list(nf))
    conn = st.connectivity_table(maps, info, s, 200, 0)
    first = study_markdown(s, ratios, conn, 200, 0).split("\n\n")[1]
    assert (
        f"under the paper protocol DA is shorter than NF on most f maps but not on every one "
        f"({clause})" in first
    )


# --------------------------------------------------------------------------------------
# The committed results


STUDY_DIR = ROOT / "results" / "study"


def committed_study():
    return st.read_study_config(STUDY_DIR / "design.yaml")


def test_committed_study_report_is_written_from_its_tables():
    study, samples, seed = committed_study()
    ratios = st.read_table(STUDY_DIR / "tables" / "ratios.csv")
    conn = st.read_table(STUDY_DIR / "tables" / "connectivity.csv")
    assert (STUDY_DIR / "STUDY.md").read_text() == study_markdown(
        study, ratios, conn, samples, seed
    )


def test_committed_study_tables_follow_from_its_episodes():
    study, samples, seed = committed_study()
    episodes = st.read_table(STUDY_DIR / "tables" / "episodes.csv")
    assert list(episodes.columns[:4]) == ["family", "map", "protocol", "planner"]
    assert len(episodes) == study.episodes
    info = st.read_table(STUDY_DIR / "tables" / "map_info.csv")
    maps = st.maps_table(episodes, study)
    assert frame_csv(maps) == (STUDY_DIR / "tables" / "maps.csv").read_text()
    ratios = st.ratios_table(maps, study, samples, seed)
    assert frame_csv(ratios) == (STUDY_DIR / "tables" / "ratios.csv").read_text()
    conn = st.connectivity_table(maps, info, study, samples, seed)
    assert frame_csv(conn) == (STUDY_DIR / "tables" / "connectivity.csv").read_text()


def test_committed_design_is_a_config_file_of_the_workflow():
    doc = yaml.safe_load((STUDY_DIR / "design.yaml").read_text())
    assert set(doc) == {"study", "stats"}
    # the committed study ran the default study's protocols and planners
    defaults = yaml.safe_load((ROOT / "workflow" / "study.yaml").read_text())["study"]
    assert {p: set(r) for p, r in doc["study"]["runs"].items()} == {
        p: set(r) for p, r in defaults["runs"].items()
    }


def test_study_dry_run_of_the_defaults_names_every_job(tmp_path):
    """The default study's DAG: one job per chunk of maps and per run, as the design says."""
    s = study_design(
        yaml.safe_load((ROOT / "workflow" / "study.yaml").read_text())["study"], root=ROOT
    )
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "-s",
        str(ROOT / "Snakefile"),
        "-d",
        str(tmp_path),
        "-n",
        "study",
        "--quiet",
        "rules",
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    counts = {}
    for line in r.stdout.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].isdigit():
            counts[parts[0]] = int(parts[1])
    assert counts.get("total") == len(s.map_jobs()) + len(s.episode_jobs()) + 4
    assert sum(v for k, v in counts.items() if k.startswith("study_episodes_")) == len(
        s.episode_jobs()
    )
    # the defaults' floor: NF and DA on at least 100 maps a family from at least 2 starts
    # under the paper protocol, IG and the public code's protocol on at least 20
    assert s.starts >= 2 and {f.name for f in s.families} == {"office", "cave", "maze"}
    for f in s.families:
        assert len(s.maps_of(f.name, PAPER, "nf")) >= 100
        assert len(s.maps_of(f.name, PAPER, "da")) >= 100
        assert len(s.maps_of(f.name, PAPER, "ig")) >= 20
        for planner in ("nf", "da", "ig"):
            assert len(s.maps_of(f.name, "public_code", planner)) >= 20


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("study: {starts: 2.0}", "study.starts: 2.0; expected an integer"),
        ("study: {families: {office: {generator: office, maps: 0}}}", "maps: 0 is less than"),
        ("study: {runs: {paper: {nf: 5, da: all}}}", "study.runs.paper.da: all maps, more than"),
        ("study: {families: {lab: nowhere/}}", "study.families.lab: 'nowhere/' is not a folder"),
    ],
)
def test_a_study_config_that_could_never_run_stops_the_workflow(tmp_path, text, match):
    (tmp_path / "bad.yaml").write_text(text + "\n")
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(tmp_path)]
    r = subprocess.run(
        [*cmd, "-n", "study", "--configfile", "bad.yaml"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode != 0 and match in r.stdout + r.stderr
    assert not (tmp_path / "results").exists()  # nothing written
