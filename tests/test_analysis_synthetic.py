"""Synthetic runs for the analysis tests: result documents with known d_T, and their checks.

``synthetic_docs(config)`` makes one result document per canonical episode of a workflow
config (NF once per truth and start with prediction ``same``; IG with true gain with
prediction ``same`` and no c_p; lambda = 0 is NF), with

    d_T = BASE[env] * factor(method, condition) + 10 * start

so every number in a table can be computed by hand. The factors make every claim of
:mod:`darepro.analysis.claims` pass; ``overrides`` changes single episodes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from darepro.analysis.episodes import episode_row, episodes_frame
from darepro.results import write_result

BASE = {"maze": 1000.0, "cave": 2000.0}

CONFIG: dict[str, Any] = {
    "maps": {"maze": "maps/maze.csv"},
    "starts": 3,
    "seed": 0,
    "lambda_default": 4.0,
    "table1": {"envs": ["maze", "cave"]},
    "fig4": {"env": "maze"},
    "fig1": {"env": "maze", "lambdas": [-2.0, 0.0, 2.0, 4.0]},
    "fig5": {"env": "maze", "c_p": [0, 5, "inf"]},
    "table2": {"env": "maze", "clutter_seed": 0},
    "fig2": {"env": "maze", "start": 0, "step": 30},
    "stats": {"bootstrap_samples": 500, "bootstrap_seed": 0},
}

PEAK = {"nf": 100.0, "da": 50.0, "ig": 200.0}
"""Frontier-size peak of every synthetic run's curve, per planner."""


def factor(planner: str, gain: str, lam: float, c_p: float, truth: str, prediction: str) -> float:
    """The synthetic d_T / BASE of a method in a condition."""
    if planner == "nf":
        f = 1.0
    elif planner == "da":
        f = 0.85 if math.isinf(c_p) else 0.92 - 0.01 * c_p
    else:
        f = (
            1.0
            + (0.04 if gain == "true" else 0.02) * lam
            + (0.0 if math.isnan(c_p) else 0.001 * min(c_p, 50))
        )
    if truth.endswith("_cluttered"):
        f *= 1.08 if prediction in ("same", "clean") else 1.1
    return f


def doc(
    truth: str,
    planner: str,
    start: int,
    d_T: float,
    prediction: str = "same",
    gain: str | None = None,
    lam: float | None = None,
    c_p: float = math.inf,
    termination: str = "no_reachable_frontier",
) -> dict[str, Any]:
    """A minimal result document (the keys the analysis reads), with curves."""
    params = None if planner != "ig" else {"lambda_m": lam, "gain": gain, "path_stride": 1}
    dist = np.linspace(0.0, d_T, 11)
    front = np.array([0, 0.3, 0.7, 1.0, 0.8, 0.6, 0.5, 0.3, 0.2, 0.1, 0.0]) * PEAK[planner]
    return {
        "d_T_m": d_T,
        "steps": int(d_T * 4),
        "plans": int(d_T),
        "termination": termination,
        "fallbacks": 0,
        "known_interior_fraction": 1.0 if termination == "no_reachable_frontier" else 0.5,
        "map": {
            "path": f"maps/{truth}.csv",
            "prediction_map": None if prediction == "same" else f"p_{prediction}.csv",
            "interior_area_m2": 1297.5,
        },
        "start": {"index": start, "cell": [0, 0], "xy_m": [0.0, 0.0]},
        "config": {
            "seed": 0,
            "prediction": {"window_m": 30.0, "c_p_cells": "inf" if math.isinf(c_p) else c_p},
            "planner": {"name": planner, "params": params},
        },
        "curves": {
            "distance_m": dist.tolist(),
            "coverage_m2": np.linspace(0.0, 1297.5, 11).tolist(),
            "frontier_cells": front.tolist(),
        },
        "tags": {"truth": truth, "prediction": prediction, "start": str(start)},
    }


def canonical(config: dict[str, Any]) -> set[tuple[str, str, str, str, float, float]]:
    """(truth, prediction, planner, gain, lambda, c_p) of every episode the config needs."""
    lam0, inf, nan = float(config["lambda_default"]), math.inf, math.nan
    out: set[tuple[str, str, str, str, float, float]] = set()

    def add(
        truth: str, pred: str, planner: str, gain: str = "", lam: float = nan, c_p: float = nan
    ) -> None:
        if planner == "ig" and lam == 0:
            planner, gain, lam, c_p = "nf", "", nan, nan
        if planner == "nf" or gain == "true":
            pred = "same"
        if planner == "nf":
            c_p = nan
        out.add((truth, pred, planner, gain, lam, nan if gain == "true" else c_p))

    envs = list(config.get("table1", {}).get("envs", []))
    envs += [config[s]["env"] for s in ("fig4", "table2") if s in config]
    for env in envs:
        add(env, "same", "nf")
        add(env, "same", "da", c_p=inf)
        add(env, "same", "ig", "naive", lam0, inf)
    if "fig1" in config:
        env = config["fig1"]["env"]
        for lam in config["fig1"]["lambdas"]:
            add(env, "same", "ig", "naive", float(lam), 0.0)
            add(env, "same", "ig", "true", float(lam))
    if "fig5" in config:
        env = config["fig5"]["env"]
        add(env, "same", "nf")
        for c in config["fig5"]["c_p"]:
            c_p = inf if c == "inf" else float(c)
            add(env, "same", "da", c_p=c_p)
            add(env, "same", "ig", "naive", lam0, c_p)
    if "table2" in config:
        cl = config["table2"]["env"] + "_cluttered"
        add(cl, "same", "nf")
        for pred in ("clean", "cluttered"):
            add(cl, pred, "da", c_p=inf)
            add(cl, pred, "ig", "naive", lam0, inf)
    return out


def synthetic_docs(
    config: dict[str, Any] = CONFIG, overrides: dict[tuple[Any, ...], dict[str, Any]] | None = None
) -> list[dict[str, Any]]:
    """One document per canonical episode and start; ``overrides`` by (key..., start)."""
    docs = []
    for truth, pred, planner, gain, lam, c_p in sorted(canonical(config), key=str):
        for k in range(int(config["starts"])):
            env = truth.removesuffix("_cluttered")
            d_T = BASE[env] * factor(planner, gain, lam, c_p, truth, pred) + 10.0 * k
            kw: dict[str, Any] = {
                "prediction": pred,
                "gain": gain or None,
                "lam": None if math.isnan(lam) else lam,
                "c_p": math.inf if math.isnan(c_p) else c_p,
            }
            kw.update((overrides or {}).get((truth, pred, planner, gain, lam, c_p, k), {}))
            d_T = kw.pop("d_T", d_T)
            docs.append(doc(truth, planner, k, d_T, **kw))
    return docs


def write_run(root: Path, docs: list[dict[str, Any]], config: dict[str, Any] = CONFIG) -> Path:
    """Write result files under ``root/episodes`` and the config under ``root/summary``."""
    for i, d in enumerate(docs):
        write_result(root / "episodes" / f"e{i:04d}" / "result.json", d)
    (root / "summary").mkdir(parents=True, exist_ok=True)
    (root / "summary" / "config.yaml").write_text(yaml.safe_dump(config), encoding="utf-8")
    return root


def frame_of(docs: list[dict[str, Any]], root: Path) -> pd.DataFrame:
    """The episode table of documents written by :func:`write_run` under ``root``."""
    write_run(root, docs)
    return episodes_frame(sorted((root / "episodes").rglob("result.json")))


def test_the_synthetic_run_has_one_episode_per_key_and_start(tmp_path):
    docs = synthetic_docs()
    frame = frame_of(docs, tmp_path)
    assert len(frame) == len(docs) == len(canonical(CONFIG)) * CONFIG["starts"]
    assert frame["finished"].all()
    # NF on the cluttered truth ran once, under prediction "same" (the workflow's canonical key)
    nf = frame[(frame["truth"] == "maze_cluttered") & (frame["planner"] == "nf")]
    assert set(nf["prediction"]) == {"same"} and len(nf) == CONFIG["starts"]


def test_rows_match_their_documents():
    d = doc("maze", "da", 2, 123.0, c_p=5.0)
    row = episode_row(d, "x.json")
    assert (row["truth"], row["planner"], row["c_p"], row["start"], row["d_T_m"]) == (
        "maze",
        "da",
        5.0,
        2,
        123.0,
    )
