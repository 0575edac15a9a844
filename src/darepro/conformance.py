"""Conformance: whether darepro's public-code protocol drives the robot as the public code.

A *reference trace* is one episode of the authors' public implementation, recorded as a
folder (``tests/reference/public-code/README.md``): ``summary.json`` (map, algorithm,
start cell, the grid's origin and scale, ``d_T``, plans, states, wall time, and the error
the program raised, if any) and ``plans.csv.gz`` (at every plan: the robot's position, the
goal cell's centre, the distance driven and the trajectory states before it). Positions are
metres of the map file.

:func:`check_trace` runs the same episode under ``protocols/public_code.yaml`` and compares
it plan by plan: the position (within :data:`POSITION_TOL_M`), the goal (exactly), the
distance driven (within :data:`DISTANCE_RTOL`, relative) and the states, and at the end the
number of plans, the states and ``d_T``. The first plan where the two part is reported
with both sides. Where the reference raised, the comparison ends at its error: the plans it
made must match, and the episode's recorded event (``result.json``'s ``extra.events``) must
sit where the reference stopped.
"""

from __future__ import annotations

import csv
import dataclasses
import gzip
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from darepro.config import EpisodeConfig
from darepro.errors import DareproError

POSITION_TOL_M = 1e-9
"""Largest difference of a position, metres, that still counts as the same."""
DISTANCE_RTOL = 1e-9
"""Largest relative difference of a distance driven that still counts as the same."""
PLANNER_OF = {
    "NearestFrontier": "nf",
    "DistanceAdvantage": "da",
    "InformationGain": "ig",
    "InformationGainSquareRoot": "igsqrt",
    "TravelingSalesman": "tsp",
}
"""darepro's planner for each of the public code's algorithm classes."""


class TraceError(DareproError):
    """A reference trace folder is missing a file or holds something unreadable."""


@dataclass(frozen=True, eq=False)
class Trace:
    """One reference episode (module docstring).

    Attributes
    ----------
    name : str
        The folder's name.
    map : str
        Map file, relative to the repository root.
    planner : str
        darepro's planner name (:data:`PLANNER_OF`).
    start : tuple of int
        Start cell ``(row, col)``.
    start_m : tuple of float
        The start cell's centre ``(x, y)`` in metres as the summary gives it (empty if not).
    origin_m, scale_m
        The reference grid's origin (metres) and cell size.
    d_T_m, plans, states, wall_s, error
        From ``summary.json``.
    xy, goal_xy : ndarray of shape (P, 2), float64
        Position and goal at each plan, metres.
    distance_m : ndarray of shape (P,), float64
    states_before : ndarray of shape (P,), int64

    """

    name: str
    map: str
    planner: str
    start: tuple[int, int]
    start_m: tuple[float, ...]
    origin_m: tuple[float, float]
    scale_m: float
    d_T_m: float
    plans: int
    states: int
    wall_s: float
    error: str | None
    xy: NDArray[np.float64]
    goal_xy: NDArray[np.float64]
    distance_m: NDArray[np.float64]
    states_before: NDArray[np.int64]


def read_trace(folder: str | Path) -> Trace:
    """Read a reference trace folder; :class:`TraceError` naming the file for anything amiss.

    Checked: the summary's keys and values (a cell size ``scale_m`` > 0, a finite origin,
    ``d_T_m`` >= 0, ``plans`` >= 0, ``states`` >= 1), and one row of ``plans.csv.gz`` for
    each of its ``plans``, every value finite.
    """
    d = Path(folder)
    summary_path = d / "summary.json"
    plans_path = d / "plans.csv.gz"
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TraceError(f"{d}: no summary.json; expected a reference trace folder") from None
    except (OSError, ValueError) as exc:
        raise TraceError(f"{summary_path}: cannot read it as JSON ({exc})") from None
    try:
        algorithm = str(summary["algorithm"])
        planner = PLANNER_OF[algorithm]
        x, y = (int(v) for v in summary["start_cell"])
        ox, oy = (float(v) for v in summary["origin_m"])
        start_m = tuple(float(v) for v in summary.get("start_m", ()))
        fields: dict[str, Any] = {
            "map": str(summary["map"]),
            "d_T_m": float(summary["d_T_m"]),
            "plans": int(summary["plans"]),
            "states": int(summary["states"]),
            "wall_s": float(summary["wall_s"]),
            "scale_m": float(summary["scale_m"]),
            "error": summary.get("error"),
        }
    except KeyError as exc:
        raise TraceError(
            f"{summary_path}: missing or unknown {exc}; expected the keys of a reference "
            f"summary and an algorithm among {', '.join(PLANNER_OF)}"
        ) from None
    except (TypeError, ValueError) as exc:
        raise TraceError(f"{summary_path}: a value has the wrong form ({exc})") from None
    d_T, scale = fields["d_T_m"], fields["scale_m"]
    checks = [
        ("scale_m", scale, "a cell size > 0 m", math.isfinite(scale) and scale > 0),
        ("origin_m", [ox, oy], "two finite numbers", math.isfinite(ox) and math.isfinite(oy)),
        ("d_T_m", d_T, "a finite distance >= 0", math.isfinite(d_T) and d_T >= 0),
        ("plans", fields["plans"], "a count >= 0", fields["plans"] >= 0),
        ("states", fields["states"], "a count >= 1", fields["states"] >= 1),
    ]
    for key, value, expected, ok in checks:
        if not ok:
            raise TraceError(f"{summary_path}: {key} {value!r}; expected {expected}")
    rows = _read_plans(plans_path)
    if len(rows) != fields["plans"]:
        raise TraceError(
            f"{plans_path}: {len(rows)} rows; {summary_path.name} says {fields['plans']} plans "
            "(an emptied or cut trace?); expected one row a plan"
        )
    if len(rows) and not (np.isfinite(rows).all() and (rows[:, 6] >= 0).all()):
        row = int(np.flatnonzero(~np.isfinite(rows).all(axis=1) | (rows[:, 6] < 0))[0])
        raise TraceError(
            f"{plans_path}: row {row + 1} holds {rows[row, 1:].tolist()!r}; expected finite "
            "positions and distances and a state count >= 0"
        )
    if len(rows) and (rows[:, 0] != np.arange(len(rows))).any():
        row = int(np.flatnonzero(rows[:, 0] != np.arange(len(rows)))[0])
        raise TraceError(
            f"{plans_path}: row {row + 1} is plan {rows[row, 0]:g}; expected the plans "
            "numbered 0, 1, 2, ... in order"
        )
    return Trace(
        name=d.name,
        planner=planner,
        start=(y, x),
        start_m=start_m,
        origin_m=(ox, oy),
        xy=rows[:, 1:3].copy(),
        goal_xy=rows[:, 3:5].copy(),
        distance_m=rows[:, 5].copy(),
        states_before=rows[:, 6].astype(np.int64),
        **fields,
    )


def _read_plans(path: Path) -> NDArray[np.float64]:
    """Rows ``plan, x, y, goal_x, goal_y, distance, states`` of ``plans.csv.gz``, exactly parsed."""
    want = ["plan", "x_m", "y_m", "goal_x_m", "goal_y_m", "distance_m", "states"]
    try:
        with gzip.open(path, "rt", encoding="utf-8", newline="") as fh:
            reader = csv.DictReader(fh)
            rows = [[float(r[k]) for k in want] for r in reader]
    except FileNotFoundError:
        raise TraceError(f"{path}: missing; expected one row a plan") from None
    except (OSError, KeyError, ValueError, EOFError) as exc:
        raise TraceError(f"{path}: expected columns {', '.join(want)} ({exc})") from None
    return np.array(rows, dtype=np.float64).reshape(-1, 7)


@dataclass(frozen=True)
class PlanState:
    """One side of a plan: position and goal (metres), distance driven, states so far."""

    xy: tuple[float, float]
    goal_xy: tuple[float, float]
    distance_m: float
    states: int


@dataclass(frozen=True)
class Verdict:
    """How one trace compared.

    ``departure`` is None when darepro drove as the reference did; otherwise the index of
    the first plan where they part (the number of plans, when one side made fewer) with
    both sides' states (None for a side that made no such plan), or ``what`` differs at
    the end. ``seconds`` and ``cpu_seconds``: darepro's wall-clock and CPU time from the
    episode's start to the reference's last state (its end, or its error);
    ``reference_s``: the reference's own wall time.
    """

    trace: str
    planner: str
    plans: int
    reference_error: str | None
    departure: int | None = None
    ours: PlanState | None = None
    theirs: PlanState | None = None
    what: str = ""
    seconds: float = math.nan
    cpu_seconds: float = math.nan
    reference_s: float = math.nan
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def identical(self) -> bool:
        """Whether no departure was found."""
        return self.departure is None and not self.what


def _check_start(trace: Trace) -> None:
    """Refuse a trace whose ``start_m`` or plan 0 is not the centre of its ``start_cell``."""
    row, col = trace.start
    centre = (
        trace.origin_m[0] + (col + 0.5) * trace.scale_m,
        trace.origin_m[1] + (row + 0.5) * trace.scale_m,
    )
    cell = f"start_cell [{col}, {row}] (centre {list(centre)!r})"
    if trace.start_m and not (
        len(trace.start_m) == 2 and np.allclose(trace.start_m, centre, rtol=0, atol=1e-9)
    ):
        raise TraceError(
            f"{trace.name}: summary.json's start_m {list(trace.start_m)!r} is not the centre "
            f"of its {cell}; expected the start cell's centre"
        )
    if trace.plans and not np.allclose(trace.xy[0], centre, rtol=0, atol=1e-9):
        raise TraceError(
            f"{trace.name}: plans.csv.gz's plan 0 is at {trace.xy[0].tolist()!r}, not at the "
            f"centre of the summary's {cell}; expected the first plan at the start"
        )


def check_trace(trace: Trace, config: EpisodeConfig, root: str | Path = ".") -> Verdict:
    """Run ``trace``'s episode under ``config`` (the public-code protocol) and compare it."""
    from darepro.sim.setup import Setup

    setup = Setup(dataclasses.replace(config, planner=_planner_config(config, trace.planner)))
    world = setup.world(Path(root) / trace.map)
    frame = world.frame
    base = Verdict(trace.name, trace.planner, trace.plans, trace.error)
    if not (
        math.isclose(frame.origin_xy[0], trace.origin_m[0], abs_tol=1e-12)
        and math.isclose(frame.origin_xy[1], trace.origin_m[1], abs_tol=1e-12)
        and frame.cell_size == trace.scale_m
    ):
        raise TraceError(
            f"{trace.name}: the trace's grid (origin {trace.origin_m}, cells of "
            f"{trace.scale_m} m) is not the grid of its map {trace.map} under this protocol "
            f"(origin {frame.origin_xy}, cells of {frame.cell_size} m); expected a trace "
            "of this map, recorded with the same grid"
        )
    _check_start(trace)
    episode = setup.episode(world, trace.start)
    mine: list[PlanState] = []
    t0, c0 = time.perf_counter(), time.process_time()
    reached_end = cpu_end = math.nan  # seconds to the reference's last state (error or end)
    for rec in episode.run():
        past = len(mine) > trace.plans or rec.step + 1 >= trace.states
        if past and math.isnan(reached_end):
            reached_end = time.perf_counter() - t0
            cpu_end = time.process_time() - c0
        if past and trace.error is not None and episode.events:
            break  # past the reference's error, with the event recorded
        if rec.decision is not None:
            g = frame.center_of(rec.decision.goal)
            mine.append(
                PlanState(
                    (float(rec.xy[0]), float(rec.xy[1])),
                    (float(g[0]), float(g[1])),
                    rec.distance_m,
                    rec.step + 1,
                )
            )
    if math.isnan(reached_end):
        reached_end = time.perf_counter() - t0
        cpu_end = time.process_time() - c0
    base = dataclasses.replace(
        base, seconds=reached_end, cpu_seconds=cpu_end, reference_s=trace.wall_s
    )
    for i in range(len(trace.xy)):
        theirs = PlanState(
            (float(trace.xy[i, 0]), float(trace.xy[i, 1])),
            (float(trace.goal_xy[i, 0]), float(trace.goal_xy[i, 1])),
            float(trace.distance_m[i]),
            int(trace.states_before[i]),
        )
        ours = mine[i] if i < len(mine) else None
        if ours is None or not _same(ours, theirs):
            return dataclasses.replace(base, departure=i, ours=ours, theirs=theirs)
    events = episode.events
    if trace.error is None:
        res = episode.result
        assert res is not None
        ends = [
            ("plans", len(mine), trace.plans),
            ("states", res.steps + 1, trace.states),
        ]
        for what, a, b in ends:
            if a != b:
                return dataclasses.replace(base, what=f"{what}: ours {a}, reference {b}")
        if not math.isclose(res.d_T_m, trace.d_T_m, rel_tol=DISTANCE_RTOL, abs_tol=0.0):
            return dataclasses.replace(
                base, what=f"d_T: ours {res.d_T_m!r} m, reference {trace.d_T_m!r} m"
            )
        return dataclasses.replace(base, extra={"d_T_m": res.d_T_m})
    where = _reference_error_place(trace, events)
    if where:
        return dataclasses.replace(base, what=where)
    return dataclasses.replace(base, extra={"event": events[0]["event"]})


def _reference_error_place(trace: Trace, events: list[dict[str, Any]]) -> str:
    """Empty if darepro recorded an event where the reference raised; else what is wrong.

    A move through a wall raises in the reference when it tries the move: the trace ends
    with that plan's states, and the event's distance is the reference's ``d_T``. Any other
    error raises while planning: at plan ``plans``, after the trace's last state.
    """
    if not events:
        return f"the reference raised ({trace.error}) but darepro recorded no event"
    first = events[0]
    if str(first["event"]).startswith("move_through_wall"):
        want = (trace.plans - 1, trace.states - 1)
        same_d = math.isclose(
            float(first["distance_m"]), trace.d_T_m, rel_tol=DISTANCE_RTOL, abs_tol=1e-12
        )
    else:
        want = (trace.plans, trace.states - 1)
        same_d = True
    got = (int(first["plan"]), int(first["step"]))
    if got != want or not same_d:
        return (
            f"the reference raised ({trace.error}) at plan {want[0]}, state {want[1] + 1}; "
            f"darepro's first event is at plan {got[0]}, state {got[1] + 1}: {first['event']}"
        )
    return ""


def _same(a: PlanState, b: PlanState) -> bool:
    return (
        abs(a.xy[0] - b.xy[0]) <= POSITION_TOL_M
        and abs(a.xy[1] - b.xy[1]) <= POSITION_TOL_M
        and a.goal_xy == b.goal_xy
        and a.states == b.states
        and math.isclose(a.distance_m, b.distance_m, rel_tol=DISTANCE_RTOL, abs_tol=1e-12)
    )


def _planner_config(config: EpisodeConfig, name: str) -> Any:
    from darepro.config import PlannerConfig

    if config.planner.name == name:
        return config.planner
    return PlannerConfig(name=name, params=None)


__all__ = [
    "DISTANCE_RTOL",
    "PLANNER_OF",
    "POSITION_TOL_M",
    "PlanState",
    "Trace",
    "TraceError",
    "Verdict",
    "check_trace",
    "read_trace",
]
