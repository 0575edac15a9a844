"""Episode result files: ``result.json``, written atomically, read back by the analysis.

A result file holds the metrics of one episode (``d_T_m``, ``steps``, ``plans``,
``termination``), its curves c(d) and f(d), the time per phase, and everything needed to
rerun it: the map file and its digest, the start cell and position, and the full
configuration. Everything but ``timings_s`` is deterministic: the same inputs give the same
file, byte for byte, once ``timings_s`` is removed.
"""

from __future__ import annotations

import itertools
import json
import math
import typing
from pathlib import Path
from typing import Any

from darepro import __version__
from darepro.config import EpisodeConfig, to_mapping
from darepro.errors import ConfigError, DareproError, short_repr
from darepro.outputs import write_bytes_atomic
from darepro.sim.episode import TERMINATIONS, EpisodeResult, is_explored
from darepro.sim.rules.build import motion_of_document
from darepro.world.truth import World

RESULT_FORMAT = 1


def result_document(
    result: EpisodeResult,
    world: World,
    start: tuple[int, int],
    config: EpisodeConfig,
    start_index: int | None = None,
    prediction_map: str | None = None,
    tags: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Return the plain-data document of one episode (see the module docstring)."""
    x, y = world.frame.center_of(start).tolist()
    return {
        "format": RESULT_FORMAT,
        "darepro_version": __version__,
        "d_T_m": result.d_T_m,
        "steps": result.steps,
        "plans": result.plans,
        "termination": result.termination,
        "fallbacks": result.fallbacks,
        "known_interior_fraction": result.known_interior_fraction,
        "known_start_component_fraction": result.known_interior_fraction,
        "known_whole_interior_fraction": result.known_whole_interior_fraction,
        "explored": result.explored,
        "map": {
            "path": world.walls.name,
            "sha256": world.walls.digest(),
            "segments": len(world.walls),
            "interior_area_m2": world.interior_area_m2,
            "prediction_map": prediction_map,
        },
        "start": {"index": start_index, "cell": [start[0], start[1]], "xy_m": [x, y]},
        "config": to_mapping(config),
        "curves": {
            "distance_m": result.distance_m.tolist(),
            "coverage_m2": result.coverage_m2.tolist(),
            "frontier_cells": result.frontier_cells.tolist(),
        },
        "tags": dict(tags or {}),
        "extra": result.extra,
        "timings_s": result.timings_s,
    }


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return "inf" if obj > 0 else ("-inf" if obj < 0 else "nan")
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return obj


def result_json(document: dict[str, Any]) -> bytes:
    """Return the bytes of a result document's file (JSON, non-finite floats as strings)."""
    return (json.dumps(_clean(document), indent=1, allow_nan=False) + "\n").encode("utf-8")


def write_result(path: str | Path, document: dict[str, Any]) -> None:
    """Write a result document as JSON, atomically (never a half-written file)."""
    write_bytes_atomic(path, result_json(document))


def read_result(path: str | Path) -> dict[str, Any]:
    """Read a result document."""
    with open(path, encoding="utf-8") as fh:
        doc: dict[str, Any] = json.load(fh)
    return doc


class ResultError(DareproError, ValueError):
    """A result document breaks the schema: a missing key, a bad value, an inconsistency."""


REL_TOL = 1e-9
"""Relative tolerance of the cross-field checks (the writer's floats are exact)."""


def validate_result(doc: Any, source: str | Path) -> None:
    """Check a result document against the schema, ranges and cross-field invariants.

    What :func:`result_document` writes always passes; a file edited by hand or by a bug
    does not reach a table. Checked: the metrics' types and ranges (``d_T_m`` finite and
    >= 0; ``steps``, ``plans``, ``fallbacks`` integers with ``fallbacks <= plans <= steps +
    1``; ``termination`` one of :data:`~darepro.sim.episode.TERMINATIONS`; every known
    fraction in [0, 1], and ``explored`` agreeing with them); ``d_T_m`` between ``steps``
    straight and ``steps`` diagonal moves of one cell (``config.grid.cell_size_m``, default
    0.25 m), or, with ``protocol.motion: line_of_sight``, at most ``steps`` legs of
    ``protocol.waypoint_spacing_cells``; the curves of equal length, ``distance_m`` rising
    from 0 to ``d_T_m``,
    ``coverage_m2`` rising within [0, ``map.interior_area_m2``] (its last value that area
    times ``known_whole_interior_fraction`` when recorded), ``frontier_cells`` >= 0; the
    start index an integer >= 0 or null; ``c_p_cells`` >= 0 or ``inf``.

    Raises
    ------
    ResultError
        Naming the file, the key, the bad value and what was expected.

    """
    v = _Validator(str(source))
    if not isinstance(doc, dict):
        v.fail("", doc, "a JSON object")
    d_T = v.number(doc, "d_T_m", lo=0.0)
    steps = v.integer(doc, "steps", lo=0)
    plans = v.integer(doc, "plans", lo=0, hi=steps + 1)
    v.integer(doc, "fallbacks", lo=0, hi=plans)
    termination = doc.get("termination")
    if termination not in TERMINATIONS:
        v.fail("termination", termination, f"one of {', '.join(TERMINATIONS)}")
    fractions = [v.number(doc, "known_interior_fraction", lo=0.0, hi=1.0)]
    for key in ("known_start_component_fraction", "known_whole_interior_fraction"):
        if key in doc:
            fractions.append(v.number(doc, key, lo=0.0, hi=1.0))
    if "explored" in doc and "known_whole_interior_fraction" in doc:
        expect = is_explored(fractions[0], fractions[-1])
        if doc["explored"] is not expect:
            v.fail("explored", doc["explored"], f"{expect} for the known fractions {fractions}")
    config = v.section(doc, "config")
    raw_grid = config.get("grid")
    grid: dict[str, Any] = raw_grid if isinstance(raw_grid, dict) else {}
    cell = v.number(grid, "cell_size_m", lo=0.0, where="config.grid.", default=0.25)
    try:
        motion = motion_of_document(config)
    except ConfigError as exc:
        raise ResultError(f"{source}: {exc} (not a valid darepro result document)") from None
    lo, hi, what = motion.d_T_bounds(steps, cell)
    lo, hi = lo * (1 - REL_TOL), hi * (1 + REL_TOL)
    if not lo <= d_T <= hi:
        v.fail("d_T_m", d_T, f"between {lo:g} and {hi:g} m ({what})")
    prediction = v.section(config, "prediction", "config.")
    c_p = prediction.get("c_p_cells")
    if not (c_p in ("inf", ".inf") or (_is_number(c_p) and 0 <= c_p <= math.inf)):
        v.fail("config.prediction.c_p_cells", c_p, "a number >= 0 or 'inf'")
    planner = v.section(config, "planner", "config.")
    if not isinstance(planner.get("name"), str):
        v.fail("config.planner.name", planner.get("name"), "a planner name")
    params = planner.get("params")
    if params is not None and not isinstance(params, dict):
        v.fail("config.planner.params", params, "a JSON object or null")
    _check_planner_params(v, planner["name"], params)
    tags = doc.get("tags", {})
    if not isinstance(tags, dict) or not all(
        isinstance(k, str) and isinstance(t, str) for k, t in tags.items()
    ):
        v.fail("tags", tags, "a JSON object of strings")
    if "start" in tags and not (tags["start"].isascii() and tags["start"].isdigit()):
        v.fail("tags.start", tags["start"], "a start index")
    map_ = v.section(doc, "map")
    area = v.number(map_, "interior_area_m2", lo=0.0, where="map.")
    if not isinstance(map_.get("path"), str):
        v.fail("map.path", map_.get("path"), "the map file's path")
    if map_.get("prediction_map") is not None and not isinstance(map_["prediction_map"], str):
        v.fail("map.prediction_map", map_["prediction_map"], "a map file's path or null")
    start = v.section(doc, "start")
    index = start.get("index")
    if index is not None and not (_is_int(index) and index >= 0):
        v.fail("start.index", index, "an integer >= 0 or null")
    _check_curves(v, v.section(doc, "curves"), d_T, area, doc)


def _check_planner_params(v: _Validator, name: str, params: dict[str, Any] | None) -> None:
    """Check that the parameters naming the episode's variant are there and all are valid.

    Which parameters name a variant (and so a row of a table) is the planner's spec's
    ``path_params`` (IG: ``gain``, ``lambda_m``); the values are checked against its
    parameter dataclass. A planner that cannot be loaded here is left to the episode
    table, which names it.
    """
    from darepro.sim.planners import get_planner

    try:
        spec = get_planner(name)
    except DareproError:
        return
    params = params or {}
    for _, key in spec.path_params or ():
        if key not in params:
            v.fail(f"config.planner.params.{key}", None, f"a parameter of planner {name!r}")
    try:
        spec.params(params, "config.planner.params")
    except ConfigError as exc:
        raise ResultError(f"{v.source}: {exc} (not a valid darepro result document)") from None


def _check_curves(
    v: _Validator, curves: dict[str, Any], d_T: float, area: float, doc: dict[str, Any]
) -> None:
    names = ("distance_m", "coverage_m2", "frontier_cells")
    arrays = {}
    for name in names:
        values = curves.get(name)
        if not isinstance(values, list) or not values:
            v.fail(f"curves.{name}", values, "a non-empty list of numbers")
        if not all(_is_number(x) and math.isfinite(x) for x in values):
            bad = next(x for x in values if not (_is_number(x) and math.isfinite(x)))
            v.fail(f"curves.{name}", bad, "finite numbers only")
        arrays[name] = values
    n = {len(a) for a in arrays.values()}
    if len(n) != 1:
        v.fail("curves", {k: len(a) for k, a in arrays.items()}, "three curves of one length")
    dist, cov = arrays["distance_m"], arrays["coverage_m2"]
    if dist[0] != 0 or any(b < a for a, b in itertools.pairwise(dist)):
        v.fail("curves.distance_m", dist[:4], "a distance rising from 0")
    if not math.isclose(dist[-1], d_T, rel_tol=REL_TOL, abs_tol=1e-12):
        v.fail("curves.distance_m", dist[-1], f"a last value equal to d_T_m = {d_T!r}")
    if any(b < a for a, b in itertools.pairwise(cov)) or cov[0] < 0:
        v.fail("curves.coverage_m2", cov[:4], "a known area rising from >= 0")
    if cov[-1] > area * (1 + REL_TOL):
        v.fail("curves.coverage_m2", cov[-1], f"at most map.interior_area_m2 = {area!r}")
    if "known_whole_interior_fraction" in doc:
        expect = doc["known_whole_interior_fraction"] * area
        if not math.isclose(cov[-1], expect, rel_tol=1e-6, abs_tol=1e-9):
            v.fail(
                "curves.coverage_m2",
                cov[-1],
                f"a last value equal to known_whole_interior_fraction x interior_area_m2 = "
                f"{expect!r}",
            )
    if min(arrays["frontier_cells"]) < 0:
        v.fail("curves.frontier_cells", min(arrays["frontier_cells"]), "counts >= 0")


def _is_number(x: Any) -> typing.TypeGuard[float]:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _is_int(x: Any) -> typing.TypeGuard[int]:
    return isinstance(x, int) and not isinstance(x, bool)


class _Validator:
    """Reads typed values out of a document, raising :class:`ResultError` naming the key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, value: Any, expected: str) -> typing.NoReturn:
        where = f" {key}" if key else ""
        raise ResultError(
            f"{self.source}:{where} = {short_repr(value)}; expected {expected} "
            "(not a valid darepro result document)"
        )

    def section(self, doc: dict[str, Any], key: str, where: str = "") -> dict[str, Any]:
        value = doc.get(key)
        if not isinstance(value, dict):
            self.fail(where + key, value, "a JSON object")
        return value

    def number(
        self,
        doc: dict[str, Any],
        key: str,
        lo: float = -math.inf,
        hi: float = math.inf,
        where: str = "",
        default: float | None = None,
    ) -> float:
        value = doc.get(key, default)
        if not (_is_number(value) and math.isfinite(value) and lo <= value <= hi):
            self.fail(where + key, value, f"a finite number in [{lo:g}, {hi:g}]")
        return float(value)

    def integer(self, doc: dict[str, Any], key: str, lo: int, hi: float = math.inf) -> int:
        value = doc.get(key)
        if not (_is_int(value) and lo <= value <= hi):
            self.fail(key, value, f"an integer in [{lo}, {hi:g}]")
        return int(value)
