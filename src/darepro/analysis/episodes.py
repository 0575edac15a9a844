"""Episode tables: one row per ``result.json``, the input of every table, figure and check.

A row identifies its episode by its fields, never by the directory it was found in:

* ``truth``: the ``truth`` tag (a map name, or ``<env>_cluttered``), else the stem of the
  map file;
* ``prediction``: the ``prediction`` tag (``same``, ``clean``, ``cluttered``), else ``same``
  when the predictions came from the true map and the prediction map's stem otherwise;
* ``planner``, ``gain``, ``lambda_m``, ``c_p``: from the result's ``config`` (authoritative).
  ``gain`` and ``lambda_m`` are the planner's parameters of those names (IG, IG-sqrt);
  ``c_p`` (cells, ``inf`` unlimited) applies to a planner that uses predictions with its
  parameters, as its :class:`~darepro.sim.planners.PlannerSpec` says (not NF, not IG with
  true gain). A field that does not apply is ``""`` for text and NaN for numbers (an
  empty CSV cell);
* ``params``: the planner's other parameters that name its variant in result paths, written
  as the path writes them (its spec's ``path_params``: ``elkai`` for TSP, ``rank2`` for a
  plugin's ``rank = 2``; see :meth:`~darepro.sim.planners.PlannerSpec.variant_params`), so
  that two settings of any planner are two rows. The column is written to CSV only when a
  row has a value (the paper's planners never do, so their tables keep the paper's
  columns) and read as ``""`` when absent;
* ``start``: the result's start index (its ``start`` tag must agree when both are there).

``finished`` is False for an episode whose ``termination`` is not
``no_reachable_frontier``, or whose result says ``explored: false`` (it ended knowing less
than 99% of the interior: ``darepro.sim.episode.EXPLORED_THRESHOLD``): its ``d_T_m`` is that
of an unfinished exploration. Tables and
figures exclude such episodes from their statistics and say so; they are never averaged
in silently.
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from darepro.errors import ConfigError, DareproError
from darepro.outputs import write_text_atomic
from darepro.results import read_result
from darepro.sim.planners import PlannerSpec, get_planner

FINISHED = "no_reachable_frontier"
"""The termination of an episode that explored everything it could reach."""

TEXT_COLUMNS = ("truth", "prediction", "planner", "gain", "params", "termination", "result")
NUMBER_COLUMNS = ("lambda_m", "c_p", "d_T_m", "known_interior_fraction")
INT_COLUMNS = ("start", "steps", "plans", "fallbacks")
EPISODE_COLUMNS = (
    "truth",
    "prediction",
    "planner",
    "gain",
    "lambda_m",
    "c_p",
    "params",
    "start",
    "d_T_m",
    "steps",
    "plans",
    "termination",
    "finished",
    "known_interior_fraction",
    "fallbacks",
    "result",
)
"""The columns of an episode table, in order (``params`` only when a row has one)."""
OPTIONAL_COLUMNS = ("params",)
"""Columns left out of the CSV text when every row has ``""``, and read as ``""`` if absent."""
OWN_COLUMNS = ("gain", "lambda_m")
"""Planner parameters with a column of their own (not repeated in ``params``)."""
KEY_COLUMNS = ("truth", "prediction", "planner", "gain", "lambda_m", "c_p", "params", "start")
"""The columns that identify an episode; no two rows of a table share them."""


class ResultFileError(DareproError):
    """A result file or an episode table is missing, malformed or inconsistent."""


def find_result_files(paths: Iterable[str | Path]) -> list[Path]:
    """Return the result files named by ``paths``, sorted, each once.

    Parameters
    ----------
    paths : iterable of path
        ``result.json`` files, or directories searched recursively for ``result.json``.

    Raises
    ------
    ResultFileError
        When a path does not exist or nothing was found.

    """
    found: set[Path] = set()
    for p in map(Path, paths):
        if p.is_dir():
            found.update(p.rglob("result.json"))
        elif p.is_file():
            found.add(p)
        else:
            raise ResultFileError(f"{p}: no such file or directory")
    if not found:
        raise ResultFileError(
            f"no result.json found in {', '.join(map(str, paths))}; expected result files "
            "or directories holding them"
        )
    return sorted(found)


def episode_row(doc: Mapping[str, Any], result: str) -> dict[str, Any]:
    """Return the table row of one result document.

    Parameters
    ----------
    doc : mapping
        A ``result.json`` document (see :mod:`darepro.results`).
    result : str
        Its path, stored in the ``result`` column.

    Returns
    -------
    dict
        One value per :data:`EPISODE_COLUMNS`.

    Raises
    ------
    ResultFileError
        When a key is missing or the start index and its tag disagree.

    Examples
    --------
    >>> doc = {"d_T_m": 12.5, "steps": 40, "plans": 9, "termination": "budget_exhausted",
    ...        "fallbacks": 0, "known_interior_fraction": 0.5,
    ...        "map": {"path": "maps/maze.csv", "prediction_map": None},
    ...        "start": {"index": 3},
    ...        "config": {"prediction": {"c_p_cells": "inf"},
    ...                   "planner": {"name": "ig", "params": {"lambda_m": 2.0, "gain": "true"}}},
    ...        "tags": {"truth": "maze"}}
    >>> row = episode_row(doc, "r.json")
    >>> row["truth"], row["prediction"], row["gain"], row["lambda_m"], row["c_p"], row["finished"]
    ('maze', 'same', 'true', 2.0, nan, False)

    """
    try:
        config = doc["config"]
        planner = str(config["planner"]["name"])
        params = config["planner"].get("params") or {}
        tags = doc.get("tags") or {}
        c_p = _c_p(config["prediction"]["c_p_cells"])
        gain = str(params["gain"]) if "gain" in params else ""
        lambda_m = float(params["lambda_m"]) if "lambda_m" in params else math.nan
        spec = _spec(planner, result)
        if not spec.predicts(params):
            c_p = math.nan
        try:
            variant = spec.variant_params(params, exclude=OWN_COLUMNS)
        except ConfigError as exc:
            raise ResultFileError(f"{result}: planner parameters: {exc}") from exc
        prediction_map = doc["map"].get("prediction_map")
        default_prediction = "same" if prediction_map is None else Path(prediction_map).stem
        row = {
            "truth": str(tags.get("truth", Path(doc["map"]["path"]).stem)),
            "prediction": str(tags.get("prediction", default_prediction)),
            "planner": planner,
            "gain": gain,
            "lambda_m": lambda_m,
            "c_p": c_p,
            "params": variant,
            "start": _start(doc, tags, result),
            "d_T_m": float(doc["d_T_m"]),
            "steps": int(doc["steps"]),
            "plans": int(doc["plans"]),
            "termination": str(doc["termination"]),
            "finished": doc["termination"] == FINISHED and doc.get("explored", True) is True,
            "known_interior_fraction": float(doc["known_interior_fraction"]),
            "fallbacks": int(doc["fallbacks"]),
            "result": result,
        }
    except (KeyError, TypeError, ValueError) as exc:
        raise ResultFileError(f"{result}: not a darepro result document ({exc!r})") from exc
    return row


def episodes_frame(files: Sequence[str | Path]) -> pd.DataFrame:
    """Read result files into an episode table, sorted by :data:`KEY_COLUMNS`.

    Raises
    ------
    ResultFileError
        When a file is unreadable or two files describe the same episode.

    """
    rows = []
    for f in files:
        try:
            doc = read_result(f)
        except (OSError, ValueError) as exc:
            raise ResultFileError(f"{f}: cannot read a result document ({exc})") from exc
        rows.append(episode_row(doc, Path(f).as_posix()))
    return _checked(pd.DataFrame(rows, columns=list(EPISODE_COLUMNS)), "the result files")


def unfinished(frame: pd.DataFrame) -> pd.DataFrame:
    """Return the rows of episodes that did not finish (``finished`` False)."""
    return frame[~frame["finished"].astype(bool)]


def episodes_csv(frame: pd.DataFrame) -> str:
    """Return an episode table as CSV text (numbers at full precision, ``inf`` as ``inf``)."""
    return str(frame.loc[:, _written(frame)].to_csv(index=False, lineterminator="\n"))


def _written(frame: pd.DataFrame) -> list[str]:
    """Return the columns of the CSV text: all but the optional ones that are all empty."""
    return [
        c
        for c in EPISODE_COLUMNS
        if c not in OPTIONAL_COLUMNS or (c in frame.columns and (frame[c] != "").any())
    ]


def write_episodes(path: str | Path, frame: pd.DataFrame) -> None:
    """Write an episode table as CSV, atomically."""
    write_text_atomic(path, episodes_csv(frame))


def run_episodes(results_dir: str | Path) -> pd.DataFrame:
    """Read the episode table of a run's results directory, ``RESULTS/summary/episodes.csv``.

    Raises
    ------
    ResultFileError
        When the directory holds no run (``summary/`` is not committed, so a fresh clone's
        ``results/`` has none), or as :func:`read_episodes`.

    """
    path = Path(results_dir) / "summary" / "episodes.csv"
    if not path.is_file():
        raise ResultFileError(
            f"{results_dir}: no summary/episodes.csv; expected the results directory of a "
            "finished run (summary/ is not committed: run 'snakemake --cores 2' first)"
        )
    return read_episodes(path)


def read_episodes(path: str | Path) -> pd.DataFrame:
    """Read an episode table written by :func:`write_episodes`.

    Raises
    ------
    ResultFileError
        When the file is missing, lacks a column or holds a value of the wrong kind.

    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot read the episode table ({exc})") from exc
    raw = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    for c in OPTIONAL_COLUMNS:
        if c not in raw.columns:
            raw[c] = ""
    missing = [c for c in EPISODE_COLUMNS if c not in raw.columns]
    if missing:
        raise ResultFileError(
            f"{path}: missing columns {', '.join(missing)}; expected {', '.join(EPISODE_COLUMNS)}"
        )
    frame = raw.loc[:, list(EPISODE_COLUMNS)].copy()
    try:
        for c in NUMBER_COLUMNS:
            frame[c] = pd.to_numeric(frame[c].replace("", np.nan)).astype(float)
        for c in INT_COLUMNS:
            frame[c] = frame[c].astype(int)
    except ValueError as exc:
        raise ResultFileError(f"{path}: a column holds a value of the wrong kind ({exc})") from exc
    bad = ~frame["finished"].isin(["True", "False"])
    if bad.any():
        raise ResultFileError(
            f"{path}: finished = {frame['finished'][bad].iloc[0]!r}; expected True or False"
        )
    frame["finished"] = frame["finished"] == "True"
    return _checked(frame, str(path))


def _checked(frame: pd.DataFrame, source: str) -> pd.DataFrame:
    key = list(KEY_COLUMNS)
    dup = frame[frame.duplicated(key, keep=False)]
    if len(dup):
        first = dup.iloc[0]
        same = dup[_nan_equal(dup, first)]
        raise ResultFileError(
            f"{source}: {len(same)} episodes share truth={first['truth']!r}, "
            f"prediction={first['prediction']!r}, planner={first['planner']!r}, "
            f"gain={first['gain']!r}, lambda_m={first['lambda_m']}, c_p={first['c_p']}, "
            f"params={first['params']!r}, start={first['start']} "
            f"({', '.join(same['result'])}); expected one"
        )
    order = frame.sort_values([*key, "result"], na_position="first", kind="mergesort")
    return order.reset_index(drop=True)


def _nan_equal(frame: pd.DataFrame, row: pd.Series) -> pd.Series:
    """Rows equal to ``row`` on the key columns, NaN equal to NaN."""
    eq = pd.Series(True, index=frame.index)
    for c in KEY_COLUMNS:
        eq &= frame[c].isna() if pd.isna(row[c]) else frame[c] == row[c]
    return eq


def _spec(planner: str, result: str) -> PlannerSpec:
    try:
        return get_planner(planner)
    except ConfigError as exc:
        raise ResultFileError(f"{result}: planner of the result: {exc}") from exc


def _c_p(value: Any) -> float:
    return math.inf if str(value).lower() in ("inf", ".inf") else float(value)


def _start(doc: Mapping[str, Any], tags: Mapping[str, Any], result: str) -> int:
    index: Any = doc["start"].get("index")
    tag: Any = tags.get("start")
    if index is None:
        if tag is None:
            raise ResultFileError(f"{result}: no start index and no start tag")
        return int(tag)
    if tag is not None and int(tag) != int(index):
        raise ResultFileError(
            f"{result}: start index {index} but tag start={tag!r}; expected them to agree"
        )
    return int(index)
