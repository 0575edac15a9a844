"""The protocol ablation: its rows, their configurations, and its table on synthetic runs."""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from darepro.analysis.ablation import (
    KEYS,
    PLANNERS,
    ablation_figure,
    ablation_table,
    episode_args,
    jobs,
    parse_signature,
    report_section,
    rows,
    settings,
    signature,
    table_markdown,
)
from darepro.config import EpisodeConfig, PlannerConfig, apply_sets, load_episode_config
from darepro.errors import DareproError
from darepro.sim.planners import planner_params_type, resolve_planner_config

PUBLIC = Path(__file__).resolve().parents[1] / "protocols" / "public_code.yaml"


def _base(planner: str) -> EpisodeConfig:
    params = planner_params_type(planner)
    return EpisodeConfig(planner=PlannerConfig(planner, params() if params else None))


@pytest.mark.parametrize("planner", PLANNERS)
def test_no_switch_is_the_paper_protocol_and_all_switches_the_public_profile(planner):
    # planner parameters stay plain data until resolved against the planner's dataclass
    unchanged = apply_sets(_base(planner), settings(frozenset(), planner))
    assert resolve_planner_config(unchanged) == _base(planner)
    public = resolve_planner_config(apply_sets(_base(planner), settings(frozenset(KEYS), planner)))
    profile = resolve_planner_config(load_episode_config(PUBLIC, planner={"name": planner}))
    if planner != "ig":
        assert public == profile
    else:
        assert public.protocol == profile.protocol and public.sensor == profile.sensor
        assert public.planner.params.lambda_m == profile.planner.params.lambda_m
        assert public.planner.params.gain == profile.planner.params.gain


def test_rows_depart_by_one_switch():
    rs = rows()
    by = {r.name: r for r in rs}
    assert len(rs) == 2 + 2 * len(KEYS)
    for r in rs:
        if r.switch is not None:
            assert r.on ^ by[r.departs_from].on == {r.switch}


def test_signatures_share_episodes_only_where_a_switch_cannot_matter():
    assert signature({"ig"}, "nf") == signature(set(), "nf") == "paper"
    assert signature({"ig"}, "ig") == "ig"
    assert signature({"extent"}, "nf") == "paper"  # NF sees predictions only via its paths
    assert signature({"extent", "paths"}, "nf") == "paths-extent"
    assert signature({"extent"}, "da") == "extent"
    for sig in ("paper", "rays-mapping", "ig"):
        assert signature(parse_signature(sig), "ig") == sig
    envs_jobs = jobs(["maze"])
    assert len(envs_jobs) == len(set(envs_jobs))
    assert len(envs_jobs) < len(rows()) * len(PLANNERS)


def test_episode_args_run_every_start_with_explicit_settings():
    args = episode_args("maps/maze.csv", "da", "mapping", [0, 1], "out/s{start}")
    assert args[args.index("--start") + 1] == "0,1"
    sets = [args[i + 1] for i, a in enumerate(args) if a == "--set"]
    assert 'protocol.mapping="ray_traversal"' in sets
    assert 'protocol.walls="touch"' in sets
    assert not any(s.startswith("planner.") for s in sets)


def _fake_runs(root: Path, env: str, starts: int) -> None:
    """Synthetic result files: d_T depends on planner and on the switches on."""
    rng = np.random.default_rng(0)
    base = {"nf": 1000.0, "da": 800.0, "ig": 1200.0}
    for _env, planner, sig in jobs([env]):
        on = parse_signature(sig)
        for k in range(starts):
            d = base[planner] + 50.0 * ("mapping" in on) + 10.0 * k + rng.normal(0, 1)
            peak = {"nf": 40.0, "da": 20.0, "ig": 30.0}[planner]
            # the starts switch moves the start; the walls switch moves the grid's frame only
            col = k + (100 if "starts" in on else 0)
            cell = [col + (36 if "walls" in on else 0), 5]
            doc = {
                "d_T_m": d,
                "termination": "no_reachable_frontier",
                "start": {"cell": cell, "xy_m": [col * 0.25 + 0.125, 1.375]},
                "curves": {
                    "distance_m": [0.0, d / 2, d],
                    "coverage_m2": [0.0, 5.0, 10.0],
                    "frontier_cells": [1.0, peak, 0.0],
                },
            }
            p = root / env / planner / sig / f"s{k}" / "result.json"
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(json.dumps(doc))


def test_ablation_table_on_synthetic_runs(tmp_path):
    _fake_runs(tmp_path, "maze", 3)
    t = ablation_table(tmp_path, "maze", 3, samples=200, seed=0)
    assert len(t) == len(rows()) * 3
    mapping = t[(t["row"] == "paper+mapping") & (t["planner"] == "nf")].iloc[0]
    assert mapping["delta_m"] == pytest.approx(50.0, abs=3.0)
    assert mapping["ci_low_m"] <= mapping["delta_m"] <= mapping["ci_high_m"]
    assert mapping["paired"]
    starts = t[(t["row"] == "paper+starts") & (t["planner"] == "nf")].iloc[0]
    assert not starts["paired"]
    walls = t[(t["row"] == "paper+walls") & (t["planner"] == "nf")].iloc[0]
    assert walls["paired"]  # other cells in another frame, the same places
    assert t["claims"].all()  # DA < NF < IG in every row
    paper = t[(t["row"] == "paper") & (t["planner"] == "da")].iloc[0]
    assert paper["ratio_nf"] == pytest.approx(0.8, abs=0.01)
    assert paper["peak_ratio_nf_da"] == pytest.approx(2.0, rel=0.05)
    md = table_markdown(t)
    table, _, note = md.partition("\n\n")
    assert table.count("\n") == 2 + len(rows()) - 1 and "PASS" in table
    # three starts: every interval is marked, and the note under the table says why
    assert "] ‡" in table and note.startswith("‡ interval from fewer than 5 start locations")
    ablation_figure(t, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").stat().st_size > 0 and (tmp_path / "fig.pdf").exists()
    sec = report_section(t, "fig.png")
    assert "moves NF's d_T the most from the paper protocol: **mapping**" in sec


def test_a_partial_ablation_reports_missing_runs_as_not_run(tmp_path):
    """With allow_missing, a run lacking one start is left out whole; the rest is kept."""
    _fake_runs(tmp_path, "maze", 2)
    with pytest.raises(DareproError, match="cannot read the ablation episode"):
        shutil.rmtree(tmp_path / "maze" / "da" / "mapping" / "s1")
        ablation_table(tmp_path, "maze", 2, samples=50)
    t = ablation_table(tmp_path, "maze", 2, samples=50, allow_missing=True)
    row = t[t["row"] == "paper+mapping"].set_index("planner")
    assert row.loc["da", "n"] == 0 and math.isnan(row.loc["da", "mean_m"])
    assert row.loc["nf", "n"] == 2 and row.loc["nf", "delta_m"] == pytest.approx(50.0, abs=3)
    assert row["claims"].isna().all() and math.isnan(row.loc["nf", "peak_ratio_nf_da"])
    # the other rows are whole, and judged
    assert t[t["row"] == "paper"]["claims"].tolist() == [True] * 3
    md = table_markdown(t)
    line = next(x for x in md.splitlines() if x.startswith("| paper+mapping |"))
    assert line.count("not run") == 2  # DA's cell and the claims column
    sec = report_section(t, "fig.png")
    n = len(rows()) - 1
    assert f"{n} of {n} rows pass; 1 rows lack a planner (not run)" in sec
    ablation_figure(t, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").stat().st_size > 0
    # from one start: no std and no interval to show
    one = table_markdown(ablation_table(tmp_path, "maze", 1, samples=50, allow_missing=True))
    line = next(x for x in one.splitlines() if x.startswith("| paper+rays |"))
    assert "(" not in line.split("|")[3] and "[" not in line


def test_ablation_cli_writes_its_outputs(tmp_path):
    from darepro.cli import main

    _fake_runs(tmp_path / "ep", "maze", 2)
    rc = main(
        [
            "ablation",
            "--episodes",
            str(tmp_path / "ep"),
            "--envs",
            "maze",
            "--starts",
            "2",
            "--out-prefix",
            str(tmp_path / "tables" / "ablation"),
            "--figure",
            str(tmp_path / "figures" / "ablation.png"),
            "--report",
            str(tmp_path / "ABLATION.md"),
            "--bootstrap-samples",
            "100",
        ]
    )
    assert rc == 0
    for f in ("tables/ablation.csv", "tables/ablation.md", "figures/ablation.png", "ABLATION.md"):
        assert (tmp_path / f).exists()
    assert "figures/ablation.png" in (tmp_path / "ABLATION.md").read_text()
    assert (
        main(
            [
                "ablation",
                "--episodes",
                str(tmp_path / "none"),
                "--envs",
                "maze",
                "--starts",
                "2",
                "--out-prefix",
                str(tmp_path / "x"),
                "--figure",
                str(tmp_path / "x.png"),
                "--report",
                str(tmp_path / "x.md"),
            ]
        )
        == 2
    )


def test_report_includes_the_ablation_section_when_it_was_run(tmp_path):
    from darepro.analysis.report import _ablation_section

    assert _ablation_section(tmp_path, tmp_path) == []
    (tmp_path / "ABLATION.md").write_text("## Protocol ablation\n\n![a](figures/ablation.png)\n")
    same = _ablation_section(tmp_path, tmp_path)
    assert same[0].startswith("## Protocol ablation") and "](figures/ablation.png)" in same[0]
    other = tmp_path / "elsewhere"
    other.mkdir()
    moved = _ablation_section(tmp_path, other)
    assert "](../figures/ablation.png)" in moved[0]


def test_the_unobservable_guard_is_off_only_with_both_public_mapping_and_frontiers():
    from darepro.analysis.ablation import UNOBSERVABLE_OFF_WITH

    assert {"mapping", "frontiers"} == UNOBSERVABLE_OFF_WITH
    for r in rows():
        for p in PLANNERS:
            guard = [a for a in settings(r.on, p) if a.startswith("protocol.unobservable=")]
            want = "never" if {"mapping", "frontiers"} <= r.on else "mark"
            assert guard == [f'protocol.unobservable="{want}"'], (r.name, p)


def test_the_gap_table_splits_public_minus_paper_by_switch():
    from darepro.analysis.ablation import gap_markdown

    recs = []
    for r in rows():
        for p in PLANNERS:
            # each switch adds 10 m to NF alone and 20 m last; DA and IG do not move
            add = {"nf": 10.0 * len(r.on)} if r.name != "public" else {"nf": 100.0 + 5.0}
            if r.name.startswith("public-"):
                add = {"nf": 105.0 - 20.0}
            recs.append(
                {"env": "e", "row": r.name, "planner": p, "mean_m": 1000.0 + add.get(p, 0.0)}
            )
    md = gap_markdown(pd.DataFrame.from_records(recs))
    lines = md.splitlines()
    assert lines[4].startswith("| (the gap) | 105.0 m |  | 0.0 m |")
    rays = next(x for x in lines if x.startswith("| rays |"))
    assert rays.startswith("| rays | +10.0 (+10%) | +20.0 (+19%) | +0.0 | +0.0 |")
    rest = next(x for x in lines if x.startswith("| (not explained"))
    assert rest.startswith("| (not explained by one switch) | +5.0 (+5%) | -95.0 (-90%) |")


def test_the_protocols_page_quotes_the_committed_ablation():
    """docs/protocols.md's table of the two ends is results/tables/ablation.csv's rows."""
    root = PUBLIC.parents[1]
    with open(root / "results" / "tables" / "ablation.csv", newline="") as fh:
        rec = {(r["row"], r["planner"]): r for r in csv.DictReader(fh) if r["env"] == "office"}
    want = []
    for row in ("paper", "public"):
        mean = [f"{float(rec[(row, p)]['mean_m']):.1f}" for p in ("nf", "da", "ig")]
        ratios = [f"{float(rec[(row, p)]['ratio_nf']):.3f}" for p in ("da", "ig")]
        want.append([row, *mean, *ratios])
    page = (root / "docs" / "protocols.md").read_text(encoding="utf-8")
    block = page.split("<!-- ablation-ends:")[1].split("\n\n")[0].splitlines()[3:]
    got = [[c.strip() for c in line.strip("|").split("|")] for line in block]
    assert got == want
