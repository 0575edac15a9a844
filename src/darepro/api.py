"""The public Python API: one episode without the command line, and the planner contract check.

:func:`run_episode` runs one episode as ``darepro episode`` does (the same world, start
cell and rules: :mod:`darepro.sim.setup`) and returns its result.

:func:`check_planner` is the planner contract as a check anyone can run (in the spirit of
Gymnasium's ``check_env``). It runs a planner through whole episodes on small hand-made maps (a room
with a door and a pillar; two rooms joined by a corridor) and, at every planning step,
checks what the test suite checks on every built-in:

* the goal is a frontier cell the robot can reach, and the path starts at the robot, ends at
  the goal, takes 8-connected steps and stays on known free cells
  (:func:`~darepro.sim.planners.check_decision`);
* the planner does not give up (return None) while a frontier is reachable;
* the same state gives the same decision (it is called twice, on two equal contexts);
* it does not modify the robot's map;
* the episode ends with everything reachable explored.

A violation raises :class:`~darepro.sim.planners.PlannerContractError` naming the map, the
step and what was wrong.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from darepro.config import EpisodeConfig, PlannerConfig
from darepro.sim.planners import (
    Decision,
    PlannerContractError,
    PlannerSpec,
    PlanningContext,
    check_decision,
    get_planner,
)
from darepro.sim.planners.base import check_nothing_reachable
from darepro.world import World
from darepro.world.mapfile import WallMap
from darepro.world.truth import build_world


def _box(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]]


def contract_maps() -> dict[str, tuple[WallMap, tuple[float, float]]]:
    """Return the maps :func:`check_planner` uses: name -> (walls, start point in metres)."""
    room = [*_box(0, 0, 8, 6), [4, 0, 4, 2.5], [4, 3.5, 4, 6], *_box(1.5, 2.5, 2.0, 3.0)]
    corridor = [
        *_box(0, 0, 5, 4),
        *_box(11, 0, 16, 4),
        [5, 1.5, 11, 1.5],
        [5, 2.5, 11, 2.5],
    ]
    # Open the rooms' walls onto the corridor: cut the boxes' shared edges.
    corridor = [s for s in corridor if s not in ([5, 0, 5, 4], [11, 4, 11, 0])]
    corridor += [[5, 0, 5, 1.5], [5, 2.5, 5, 4], [11, 0, 11, 1.5], [11, 2.5, 11, 4]]
    return {
        "room_with_door": (WallMap(np.array(room, float), "room_with_door"), (1.0, 1.0)),
        "two_rooms_corridor": (
            WallMap(np.array(corridor, float), "two_rooms_corridor"),
            (2.5, 2.0),
        ),
    }


def _spec_of(planner: str | PlannerSpec | Callable[..., Any]) -> PlannerSpec:
    if isinstance(planner, PlannerSpec):
        return planner
    if isinstance(planner, str):
        return get_planner(planner)
    spec = getattr(planner, "__darepro_planner__", None)
    if spec is not None:
        return spec
    if not callable(planner):
        raise TypeError(f"check_planner: expected a planner name or function, got {planner!r}")
    name = getattr(planner, "__name__", "planner")
    return PlannerSpec(name, planner)


def check_planner(
    planner: str | PlannerSpec | Callable[..., Any],
    params: Any = None,
    config: EpisodeConfig | None = None,
    max_steps: int = 5000,
) -> None:
    """Run the planner contract checks; raise :class:`PlannerContractError` on a violation.

    Parameters
    ----------
    planner : str, PlannerSpec or callable
        A registered name, a ``module:function`` reference, a spec, or a function
        ``plan(ctx)`` (registered or not).
    params : optional
        The planner's parameters (plain data or its dataclass); defaults otherwise.
    config : EpisodeConfig, optional
        Sensor, grid and prediction settings (defaults: the paper's).
    max_steps : int
        Step budget of each episode; an episode still exploring then fails the check.

    """
    spec = _spec_of(planner)
    base = config if config is not None else EpisodeConfig()
    base = dataclasses.replace(
        base, max_steps=max_steps, planner=PlannerConfig(spec.name, spec.params(params))
    )
    from darepro.sim.episode import Episode

    for map_name, (walls, xy) in contract_maps().items():
        world = build_world(walls, base.grid, base.sensor.max_range_m)
        start = tuple(int(v) for v in world.frame.cell_of(xy))

        def around(plan: Callable[..., Any], map_name: str = map_name) -> Callable[..., Any]:
            return _checked(plan, spec.name, map_name)

        episode = Episode(world, (start[0], start[1]), base, planner=spec, around=around)
        for _ in episode.run():
            pass
        res = episode.result
        assert res is not None
        where = f"planner {spec.name!r} on {map_name}"
        if res.termination != "no_reachable_frontier":
            raise PlannerContractError(
                f"{where}: still exploring after {max_steps} steps ({res.termination}); "
                "expected every reachable frontier explored"
            )
        if res.known_interior_fraction < 0.99:
            raise PlannerContractError(
                f"{where}: ended knowing {res.known_interior_fraction:.0%} of the reachable "
                "interior; expected all of it"
            )


def _checked(
    plan: Callable[[PlanningContext], Decision | None], name: str, map_name: str
) -> Callable[[PlanningContext], Decision | None]:
    def wrapped(ctx: PlanningContext) -> Decision | None:
        where = f"planner {name!r} on {map_name} at step {ctx.step}"
        before = ctx.robot_map.grid.copy()
        try:
            first = plan(ctx)
            if not np.array_equal(before, ctx.robot_map.grid):
                raise PlannerContractError(f"{where}: the planner modified the robot's map")
            if first is not None:
                # the decision's own contract first: a path of NaNs is not "not deterministic"
                check_decision(first, ctx, name)
            again = plan(ctx.fresh())
        except PlannerContractError as exc:  # the guard's or the check's: name the map too
            raise PlannerContractError(f"{where}: {_what(exc)}") from None
        if (first is None) != (again is None) or (
            first is not None
            and again is not None
            and (
                tuple(first.goal) != tuple(again.goal)
                or not np.array_equal(np.asarray(first.path), np.asarray(again.path))
            )
        ):
            got = [None if d is None else tuple(d.goal) for d in (first, again)]
            raise PlannerContractError(
                f"{where}: not deterministic: the same state gave goals {got[0]} and {got[1]}; "
                "expected the same decision for the same state"
            )
        if first is None:
            check_nothing_reachable(ctx, where)
            return None
        if not ctx.robot_map.frontier[tuple(first.goal)]:
            raise PlannerContractError(f"{where}: goal {first.goal} is not a frontier cell")
        return first

    return wrapped


def _what(exc: PlannerContractError) -> str:
    """Return the violation without its ``planner 'NAME'[ at step K]:`` prefix."""
    text = str(exc)
    return text.split(": ", 1)[1] if text.startswith("planner ") and ": " in text else text


DEFAULT_PLANNER = PlannerConfig().name
"""The planner of an episode config that names none (``darepro.config.PlannerConfig``)."""


def run_episode(
    map: str | World,
    planner: str | Callable[..., Any] = DEFAULT_PLANNER,
    start: int | tuple[float, float] = 0,
    seed: int = 0,
    config: EpisodeConfig | str | None = None,
    prediction_map: str | World | None = None,
) -> Any:
    """Run one episode without the command line; return its :class:`EpisodeResult`.

    Parameters
    ----------
    map : str or World
        A map file (read as ``darepro episode --map`` reads it, by the configuration's
        walls rule) or a built world.
    planner : str or callable
        A planner name, a ``module:function`` reference, or a registered planner function;
        replaces the config's planner (keeping its parameters if it is the same one).
    start : int or (x, y)
        Index into the map's start locations (by the configuration's starts rule, as
        ``darepro episode --start``), or a point in metres.
    seed : int
        Episode seed (first lidar ray angle).
    config : EpisodeConfig or str, optional
        A config, a YAML file, or None for the paper's defaults.
    prediction_map : str or World, optional
        Where the predictions come from (default: the true map): a map file with a map
        file, a world on the same frame with a world.

    Raises
    ------
    ConfigError
        For a bad configuration or planner, or a start index out of range.
    StartLocationError
        For a start that is not a free interior cell of the map.

    Examples
    --------
    >>> import darepro
    >>> res = darepro.run_episode("maps/maze.csv", "nf", start=0)  # doctest: +SKIP
    >>> res.termination, round(res.d_T_m)  # doctest: +SKIP
    ('no_reachable_frontier', 1046)

    """
    from darepro.config import load_episode_config
    from darepro.sim.setup import Setup, prepare

    cfg = config if isinstance(config, EpisodeConfig) else load_episode_config(config)
    name = planner if isinstance(planner, str) else _spec_of(planner).name
    params = cfg.planner.params if cfg.planner.name == name else None
    cfg = dataclasses.replace(cfg, seed=seed, planner=PlannerConfig(name, params))
    if isinstance(map, World):
        if isinstance(start, int):
            raise TypeError("run_episode: a start index needs a map file; give (x, y) in metres")
        if isinstance(prediction_map, str):
            raise TypeError("run_episode: a built world's predictions need a built world")
        setup = Setup(cfg)
        cell, _ = setup.start(map, map.walls.name, start)
        episode = setup.episode(map, cell, prediction_map)
    else:
        if isinstance(prediction_map, World):
            raise TypeError("run_episode: a map file's predictions need a map file")
        episode = prepare(cfg, map, start, prediction_map).episode()
    for _ in episode.run():
        pass
    return episode.result
