"""Typed, frozen, validated configuration, read once at the edge.

Every setting is a field of a frozen dataclass whose ``metadata`` gives its unit and valid
range; :func:`from_mapping` builds a dataclass from plain data (YAML, JSON, CLI) and raises a
:class:`~darepro.errors.ConfigError` naming the key for an unknown key, a wrong type or a
value out of range. :func:`to_mapping` turns a config back into plain data, so every result
file embeds the exact configuration that produced it. YAML is read with ``yaml.safe_load``
and never evaluated as code. Infinity is written ``inf`` (YAML also accepts ``.inf``).
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml

from darepro.errors import ConfigError, clip, did_you_mean, short_repr
from darepro.inputs import read_text

T = TypeVar("T")
_SAME: Any = object()
"""``spec(public=...)`` left out: the public code's value is the default."""


def spec(
    doc: str,
    *,
    unit: str = "",
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple[str, ...] | None = None,
    rule: str = "",
    public: Any = _SAME,
    allowed: str = "",
) -> dict[str, Any]:
    """Metadata of one config field: its documentation, unit and valid range.

    ``rule`` names the rule of the simulation protocol the key belongs to
    (:data:`darepro.sim.rules.RULES`), ``public`` its value under the authors' public
    code's protocol when that differs from the default (the paper protocol's).
    """
    meta = {"doc": doc, "unit": unit, "ge": ge, "gt": gt, "le": le, "lt": lt, "choices": choices}
    meta["rule"] = rule
    if allowed:
        meta["allowed"] = allowed  # the valid values, in words, where a range says less
    if public is not _SAME:
        meta["public"] = public
    return meta


@dataclass(frozen=True)
class GridConfig:
    """Rasterisation of the world and of the robot's map."""

    cell_size_m: float = field(
        default=0.25, metadata=spec("side of a grid cell", unit="m", gt=0.01, le=5.0)
    )
    margin_m: float = field(
        default=1.0,
        metadata=spec(
            "free border added around the walls' bounding box",
            unit="m",
            ge=0.0,
            le=100.0,
            rule="walls",
            public=10.0,
        ),
    )
    max_cells: int = field(
        default=16_777_216,
        metadata=spec(
            "cell budget: a map whose grid (rows x cols) would exceed it is refused before "
            "anything is allocated (the default, 2**24, is 1 km x 1 km of 0.25 m cells, about "
            "1 GB for an episode)",
            unit="cells",
            ge=16,
            le=2**31,
        ),
    )


@dataclass(frozen=True)
class SensorConfig:
    """The 360-degree lidar (paper, Section V-A)."""

    n_rays: int = field(
        default=720,
        metadata=spec(
            "rays (beams) evenly spaced over 360 degrees", ge=8, le=100_000, rule="rays", public=360
        ),
    )
    max_range_m: float = field(
        default=4.5, metadata=spec("maximum range", unit="m", gt=0.0, le=100.0)
    )
    angles: str = field(
        default="seeded",
        metadata=spec(
            "ray angles: seeded (the first ray's angle drawn from the episode seed, the paper "
            "protocol) or fixed (numpy.linspace(-pi, pi, n_rays, endpoint=False), the public "
            "code)",
            choices=("seeded", "fixed"),
            rule="rays",
            public="fixed",
        ),
    )


@dataclass(frozen=True)
class PathConfig:
    """Shortest paths and their tie-breaking (paper, Section V-B)."""

    clearance_cap_cells: int = field(
        default=8,
        metadata=spec(
            "wall distance beyond which equally short paths are no longer told apart",
            unit="cells",
            ge=0,
            le=1000,
        ),
    )
    local_margin_m: float = field(
        default=0.0,
        metadata=spec(
            "margin around the local window inside which the local planners search the "
            "robot's paths to the window's frontiers",
            unit="m",
            ge=0.0,
            le=1000.0,
        ),
    )


@dataclass(frozen=True)
class PredictionConfig:
    """The oracle map predictor (paper, Sections V-C and VII-A)."""

    window_m: float = field(
        default=30.0,
        metadata=spec(
            "side of the square local window centred on the robot", unit="m", gt=0.0, le=1000.0
        ),
    )
    c_p_cells: float = field(
        default=math.inf,
        metadata=spec(
            "prediction range: unknown cells within this straight-line distance of known "
            "space are predicted (0: no predictions, inf: the whole window)",
            unit="cells",
            ge=0.0,
        ),
    )


@dataclass(frozen=True)
class PlannerConfig:
    """Which planner runs, by registry name, and its own parameters.

    ``params`` is plain data (a mapping, as read from YAML) or an instance of the planner's
    parameter dataclass; ``None`` for the defaults. It is checked against the planner when
    the planner is loaded (:func:`darepro.sim.planners.resolve_planner_config`), not here.
    """

    name: str = "nf"
    params: Any = None


@dataclass(frozen=True)
class ProtocolConfig:
    """Simulation protocol: the paper's (the defaults) or the authors' public code's choices.

    Each field is one difference between the paper's protocol, as darepro implements it,
    and the authors' public re-implementation (``protocols/public_code.yaml`` switches them
    all; docs, "Protocols and the ablation"). The defaults reproduce the paper protocol exactly.
    Every field belongs to one rule (its metadata's ``rule``); the rules are built from these
    fields, and combinations of rules that cannot work refused, by
    :func:`darepro.sim.rules.build_rules`, the only reader of this section.
    """

    mapping: str = field(
        default="certified",
        metadata=spec(
            "scan integration: certified (beams; a cell is free only if its whole square is "
            "seen wall-free; the start cell is known free) or ray_traversal (the public "
            "code's thin rays in cell units; cells a ray passes through are free unless a "
            "4-neighbour stays purely unknown, checked twice, a hit's cell occupied, "
            "occupied wins; darepro.sim.ray_mapping)",
            choices=("certified", "ray_traversal"),
            rule="mapping",
            public="ray_traversal",
        ),
    )
    unobservable: str = field(
        default="mark",
        metadata=spec(
            "unknown cells next to the robot after a scan: mark (unobservable, no longer "
            "frontier-making; darepro's rule that keeps every episode finite) or never (the "
            "public code)",
            choices=("mark", "never"),
            rule="unobservable",
            public="never",
        ),
    )
    walls: str = field(
        default="touch",
        metadata=spec(
            "ground-truth raster: touch (a cell is occupied iff its closed square touches a "
            "wall) or line (the public code's: its frame, each segment drawn as the line of "
            "cells it passes through, 4-connected interior, sealed cells unknown to the "
            "predictor; darepro.world.lines)",
            choices=("touch", "line"),
            rule="walls",
            public="line",
        ),
    )
    connectivity: int = field(
        default=8,
        metadata=spec(
            "path connectivity: 8 (steps 1 and sqrt 2) or 4 (unit steps, BFS)",
            unit="neighbours",
            ge=4,
            le=8,
            allowed="4 or 8",
            rule="search",
            public=4,
        ),
    )
    motion: str = field(
        default="cells",
        metadata=spec(
            "how the robot follows a path: cells (one cell per step, scan at each centre) or "
            "line_of_sight (straight to the last path cell in sight, then along the path, "
            "with continuous waypoints at most waypoint_spacing_cells apart)",
            choices=("cells", "line_of_sight"),
            rule="motion",
            public="line_of_sight",
        ),
    )
    waypoint_spacing_cells: float = field(
        default=1.5,
        metadata=spec(
            "largest distance between waypoints (scans) of line_of_sight motion",
            unit="cells",
            gt=0.0,
            le=100.0,
            rule="motion",
        ),
    )
    path_map: str = field(
        default="known",
        metadata=spec(
            "cells the robot's paths may use, for every planner: known (known free cells) "
            "or predicted (known free plus predicted free cells)",
            choices=("known", "predicted"),
            rule="paths",
            public="predicted",
        ),
    )
    prediction_extent: str = field(
        default="window",
        metadata=spec(
            "cells the oracle predicts: window (the local window) or all (every unknown "
            "cell; the window still bounds DA's set R and the candidates)",
            choices=("window", "all"),
            rule="extent",
            public="all",
        ),
    )
    frontiers: str = field(
        default="adjacent8",
        metadata=spec(
            "frontier rule: adjacent8 (free cells 8-adjacent to unknown) or "
            "adjacent4_decimated (4-adjacent, then thinned on a checkerboard)",
            choices=("adjacent8", "adjacent4_decimated"),
            rule="frontiers",
            public="adjacent4_decimated",
        ),
    )
    unreachable_frontiers: str = field(
        default="keep",
        metadata=spec(
            "frontier cells the robot's search cannot reach: keep, or forget (turned "
            "unknown at each plan, twice before every 100th plan, as the public code's main "
            "loop plans once more there)",
            choices=("keep", "forget"),
            rule="frontiers",
            public="forget",
        ),
    )
    ties: str = field(
        default="wall_penalty",
        metadata=spec(
            "how equal choices are made: wall_penalty (paths keep away from walls, then "
            "settle order) or public (the public code's breadth-first search: a path steps "
            "to the parent of largest (col, row); equal goals by path steps, then (col, "
            "row); needs connectivity 4)",
            choices=("wall_penalty", "public"),
            rule="search",
            public="public",
        ),
    )
    candidates: str = field(
        default="window",
        metadata=spec(
            "the goals DA, IG and TSP score: window (the local window's reachable frontiers, "
            "else the nearest one) or nearest (the public code's: the 500 nearest frontiers "
            "by path within the window's half-width and the next one; DA's R all free cells "
            "of the window reachable by any path)",
            choices=("window", "nearest"),
            rule="candidates",
            public="nearest",
        ),
    )
    frontier_min_distance_cells: float = field(
        default=0.0,
        metadata=spec(
            "frontiers whose path length from the robot is below this are not goals",
            unit="cells",
            ge=0.0,
            le=1000.0,
            rule="frontiers",
        ),
    )
    ig_score: str = field(
        default="log_max1",
        metadata=spec(
            "information-gain utility: log_max1 (lambda ln max(G, 1) - d) or log1p "
            "(lambda ln(1 + G) - d)",
            choices=("log_max1", "log1p"),
            rule="ig",
            public="log1p",
        ),
    )
    ig_gain_at: str = field(
        default="path",
        metadata=spec(
            "where information gain is collected: path (every scan along the path, union) "
            "or goal (one scan at the goal cell)",
            choices=("path", "goal"),
            rule="ig",
            public="goal",
        ),
    )
    starts: str = field(
        default="farthest_point",
        metadata=spec(
            "start locations: farthest_point (the map's starts file, or farthest-point "
            "sampling), uniform (uniformly random interior cells, seeded by starts_seed) or "
            "public (the public code's: numpy's permutation of the interior cells in "
            "column-major order, seeded by starts_seed; start K is its start K + 1)",
            choices=("farthest_point", "uniform", "public"),
            rule="starts",
            public="public",
        ),
    )
    starts_seed: int = field(
        default=0,
        metadata=spec(
            "seed of the uniform and the public start locations",
            ge=0,
            le=2**63 - 1,
            rule="starts",
            public=42,
        ),
    )

    def __post_init__(self) -> None:
        if self.connectivity not in (4, 8):
            raise ConfigError(
                f"config.protocol.connectivity: {self.connectivity!r} is not valid; expected 4 or 8"
            )


@dataclass(frozen=True)
class EpisodeConfig:
    """Everything that determines an episode besides the map and the start location."""

    seed: int = field(
        default=0, metadata=spec("episode seed (first ray angle, ...)", ge=0, le=2**63 - 1)
    )
    max_steps: int = field(
        default=200_000,
        metadata=spec(
            "step budget; an episode still exploring then ends as budget_exhausted", ge=1
        ),
    )
    grid: GridConfig = field(default_factory=GridConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    path: PathConfig = field(default_factory=PathConfig)
    prediction: PredictionConfig = field(default_factory=PredictionConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    protocol: ProtocolConfig = field(default_factory=ProtocolConfig)


def config_field(key: str) -> dataclasses.Field[Any]:
    """Return the field of :class:`EpisodeConfig` at a dotted key (``"protocol.mapping"``).

    Raises
    ------
    ConfigError
        When no section or field has that name.

    """
    cls: Any = EpisodeConfig
    parts = key.split(".")
    for i, part in enumerate(parts):
        fields = {f.name: f for f in dataclasses.fields(cls)}
        if part not in fields:
            raise ConfigError(
                f"config key {key!r}: no field {part!r}; expected one of {sorted(fields)}"
            )
        f = fields[part]
        if i == len(parts) - 1:
            return f
        cls = typing.get_type_hints(cls)[part]
        if not dataclasses.is_dataclass(cls):
            raise ConfigError(f"config key {key!r}: {part!r} is not a section")
    raise ConfigError(f"config key {key!r}: empty")  # pragma: no cover


def field_default(f: dataclasses.Field[Any]) -> Any:
    """Return a field's default value (calling its default factory)."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise ConfigError(f"config field {f.name!r} has no default")  # pragma: no cover


# --------------------------------------------------------------------------------------
# Building configs from plain data


def _parse_float(value: Any, where: str) -> float:
    if isinstance(value, bool):
        raise ConfigError(f"{where}: expected a number, got {short_repr(value)}")
    if isinstance(value, int | float):
        out = float(value)
    elif isinstance(value, str) and value.strip().lower() in {"inf", ".inf", "+inf", "infinity"}:
        out = math.inf
    else:
        raise ConfigError(f"{where}: expected a number, got {short_repr(value)}")
    if math.isnan(out):
        raise ConfigError(f"{where}: expected a number, got NaN")
    return out


def _parse_int(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: expected an integer, got {short_repr(value)}")
    if isinstance(value, float) and (not math.isfinite(value) or value != int(value)):
        raise ConfigError(f"{where}: expected an integer, got {short_repr(value)}")
    return int(value)


def _check_range(value: float, meta: Mapping[str, Any], where: str) -> None:
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    bounds = [
        ("ge", lambda v, b: v >= b, ">="),
        ("gt", lambda v, b: v > b, ">"),
        ("le", lambda v, b: v <= b, "<="),
        ("lt", lambda v, b: v < b, "<"),
    ]
    for key, ok, sym in bounds:
        bound = meta.get(key)
        if bound is not None and not ok(value, bound):
            raise ConfigError(
                f"{where}: {short_repr(value)}{unit} is out of range; expected {sym} {bound}{unit}"
            )


def _resolve_hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def from_mapping(cls: type[T], data: Mapping[str, Any] | None, where: str = "config") -> T:
    """Build the frozen dataclass ``cls`` from plain data, validating every key.

    Parameters
    ----------
    cls : dataclass type
        The config class to build.
    data : mapping or None
        Plain data (from YAML/JSON); missing keys take their defaults.
    where : str
        Name of the section, used in error messages (``"config.sensor"``).

    Raises
    ------
    ConfigError
        For an unknown key (with a suggestion), a value of the wrong type or out of range.

    Examples
    --------
    >>> from_mapping(SensorConfig, {"max_range_m": 6})
    SensorConfig(n_rays=720, max_range_m=6.0, angles='seeded')
    >>> from_mapping(SensorConfig, {"max_rang_m": 6})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: config: unknown key 'max_rang_m' (did you mean 'max_range_m'?); ...

    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping of keys to values, got {short_repr(data)}")
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    hints = _resolve_hints(cls)
    for key in data:
        if key not in fields:
            raise ConfigError(
                f"{where}: unknown key {short_repr(key)}{did_you_mean(str(key)[:100], fields)}; "
                f"valid keys: {', '.join(sorted(fields))}"
            )
    if cls is PlannerConfig:
        return _planner_from_mapping(data, where)  # type: ignore[return-value]
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        if name not in data:
            continue
        kwargs[name] = _parse_value(hints[name], data[name], f.metadata, f"{where}.{name}")
    return cls(**kwargs)


def _parse_value(hint: Any, value: Any, meta: Mapping[str, Any], where: str) -> Any:
    if dataclasses.is_dataclass(hint):
        return from_mapping(typing.cast(type, hint), value, where)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        return _parse_value(args[0], value, meta, where)
    if hint is float:
        out: Any = _parse_float(value, where)
        _check_range(out, meta, where)
    elif hint is int:
        out = _parse_int(value, where)
        _check_range(out, meta, where)
    elif hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {short_repr(value)}")
        out = value
    elif hint is str:
        choices = meta.get("choices") or ()
        if isinstance(value, bool) and str(value).lower() in choices:
            # YAML reads an unquoted `true` as a boolean; a choice of that name is meant.
            value = str(value).lower()
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {short_repr(value)}")
        out = value
    else:
        raise ConfigError(f"{where}: cannot parse a value of type {hint!r}")  # pragma: no cover
    choices = meta.get("choices")
    if choices is not None and out not in choices:
        raise ConfigError(
            f"{where}: {short_repr(out)} is not valid{did_you_mean(str(out)[:100], choices)}; "
            f"expected one of {', '.join(choices)}"
        )
    return out


def _planner_from_mapping(data: Mapping[str, Any], where: str) -> PlannerConfig:
    # The parameters stay plain data here: checking them against the planner's dataclass
    # needs the planner, which darepro.sim.planners.resolve_planner_config loads, so that
    # reading a config file never imports the planners (and numba).
    name = data.get("name", "nf")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where}.name: expected a planner name, got {short_repr(name)}")
    raw = data.get("params")
    if raw is not None and not isinstance(raw, Mapping):
        raise ConfigError(
            f"{where}.params: expected a mapping of parameters, got {short_repr(raw)}"
        )
    return PlannerConfig(name=name, params=dict(raw) if raw else None)


def to_mapping(config: Any) -> Any:
    """Return plain data (dicts, lists, numbers, strings) for a config dataclass.

    Infinity becomes the string ``"inf"`` so that the result is valid JSON; reading it back
    with :func:`from_mapping` gives an equal config.
    """
    if dataclasses.is_dataclass(config) and not isinstance(config, type):
        return {f.name: to_mapping(getattr(config, f.name)) for f in dataclasses.fields(config)}
    if isinstance(config, float) and math.isinf(config):
        return "inf" if config > 0 else "-inf"
    if isinstance(config, tuple | list):
        return [to_mapping(v) for v in config]
    return config


MAX_CONFIG_BYTES = 1 << 20
"""Largest YAML file :func:`load_yaml` reads (a config is a few kilobytes; parsing takes
about 0.4 s a megabyte, so a larger one is refused before it is parsed)."""

MAX_NESTING = 100
"""Deepest nesting of mappings and sequences a YAML or JSON input may have (a config
nests three levels): deeper is refused before it is built, since building it (and
every function that walks it) recurses once a level."""


def check_yaml_nesting(text: str, where: str) -> None:
    """Refuse YAML text nested deeper than :data:`MAX_NESTING`, naming its line.

    Scans the parser's events, which neither recurse nor expand aliases, so that a
    10,000-deep document costs a moment and no traceback.

    >>> check_yaml_nesting("a: [[1]]", "x")
    >>> check_yaml_nesting("[" * 101 + "]" * 101, "--set seed")
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: --set seed:1: nested more than 100 levels deep; expected ...
    """
    depth = 0
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, yaml.CollectionStartEvent):
                depth += 1
                if depth > MAX_NESTING:
                    line = event.start_mark.line + 1 if event.start_mark else "?"
                    raise ConfigError(
                        f"{where}:{line}: nested more than {MAX_NESTING} levels deep; "
                        "expected a configuration of a few levels"
                    )
            elif isinstance(event, yaml.CollectionEndEvent):
                depth -= 1
    except yaml.YAMLError:
        return  # the loader reports it, with its line


def check_nesting(value: Any, where: str) -> None:
    """Refuse plain data (parsed JSON) nested deeper than :data:`MAX_NESTING` (no recursion)."""
    stack = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict | list):
            if depth >= MAX_NESTING:
                raise ConfigError(
                    f"{where}: nested more than {MAX_NESTING} levels deep; expected a "
                    "configuration of a few levels"
                )
            children = item.values() if isinstance(item, dict) else item
            stack.extend((c, depth + 1) for c in children)


def safe_load_text(text: str, where: str) -> Any:
    """Parse YAML text (a ``--set`` value, say) with the safe loader, its nesting checked."""
    check_yaml_nesting(text, where)
    return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass


class _UniqueKeyLoader(yaml.SafeLoader):
    """The safe loader, refusing a mapping that repeats a key (YAML says last wins)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            line = key_node.start_mark.line + 1
            try:
                first = seen.get(key)
            except TypeError:
                continue  # an unhashable key: the base class reports it
            if first is not None:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"key {short_repr(key)} appears twice (lines {first} and {line}); "
                    "expected each key once",
                    key_node.start_mark,
                )
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


# YAML 1.1, which PyYAML reads, takes ``1e-6`` and ``2.5e3`` for strings (its floats need a
# dot, and a sign after the ``e``); YAML 1.2 and every other reader take them for numbers.
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file with the safe loader, raising :class:`ConfigError` on failure.

    A key repeated within one mapping is an error (plain YAML keeps the last silently), and
    so is nesting deeper than :data:`MAX_NESTING`.
    """
    p = Path(path)
    try:
        text = read_text(p, MAX_CONFIG_BYTES)
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not a text file (byte {exc.start} is not UTF-8)") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read config file: {exc.strerror}") from exc
    check_yaml_nesting(text, str(p))
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(f"{p}{line}: not valid YAML: {clip(str(problem), 200)}") from None


def load_episode_config(path: str | Path | None, **overrides: Any) -> EpisodeConfig:
    """Read an :class:`EpisodeConfig` from YAML (or defaults), then apply ``overrides``.

    ``overrides`` are top-level keys (``seed=3``) or nested sections given as mappings
    (``sensor={"n_rays": 360}``), merged into the file's sections; a section naming a
    different planner (``planner={"name": "da"}``) replaces the file's planner section with
    its parameters. ``None`` values are ignored, so CLI options left unset keep the file's.
    """
    data: dict[str, Any] = {}
    if path is not None:
        loaded = load_yaml(path)
        if loaded is not None and not isinstance(loaded, Mapping):
            raise ConfigError(
                f"{path}: expected a mapping at the top level, got {short_repr(loaded)}"
            )
        data = dict(loaded or {})
    for key, value in overrides.items():
        if value is None:
            continue
        old = data.get(key)
        if isinstance(value, Mapping) and isinstance(old, Mapping):
            switches = "name" in value and old.get("name", value["name"]) != value["name"]
            data[key] = dict(value) if switches else {**old, **value}
        else:
            data[key] = value
    where = str(path) if path is not None else "config"
    return from_mapping(EpisodeConfig, data, where)


def parse_pairs(items: list[str], option: str) -> dict[str, str]:
    """Parse ``KEY=VALUE`` strings; a malformed one is a :class:`ConfigError` naming it."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{option}: expected KEY=VALUE, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def apply_sets(config: EpisodeConfig, sets: list[str]) -> EpisodeConfig:
    """Return ``config`` with dotted ``KEY=VALUE`` assignments applied and re-validated.

    Values are read as YAML scalars (``2``, ``inf``, ``naive``), never evaluated as code
    (``darepro episode --set``, the workflow's episode settings).
    """
    data = to_mapping(config)
    for key, raw in parse_pairs(sets, "--set").items():
        try:
            value = safe_load_text(raw, f"--set {key}") if raw else ""
        except yaml.YAMLError:
            raise ConfigError(f"--set {key}: {raw!r} is not a valid value") from None
        node = data
        parts = key.split(".")
        for part in parts[:-1]:
            nxt = node.get(part) if isinstance(node, dict) else None
            if nxt is None and isinstance(node, dict):
                nxt = node[part] = {}
            if not isinstance(nxt, dict):
                raise ConfigError(f"--set {key}: {part!r} is not a section of the config")
            node = nxt
        node[parts[-1]] = value
    return from_mapping(EpisodeConfig, data, "config (--set)")


# --------------------------------------------------------------------------------------
# The configuration reference (docs/configuration.md is made from these)


def reference_table(cls: type, prefix: str = "") -> str:
    """Return a Markdown table of a config dataclass's keys, from their field metadata.

    One row per key (nested sections are their own tables): the dotted key, its type, its
    default (the paper protocol's), the values allowed (choices or range, with the unit),
    the protocol rule it belongs to (:data:`darepro.sim.rules.RULES`), its value under the
    public code's protocol where that differs, and its documentation.

    >>> print(reference_table(SensorConfig, "sensor").splitlines()[2])  # doctest: +ELLIPSIS
    | `sensor.n_rays` | int | `720` | 8 to 100000 | `rays` | `360` | rays (beams) evenly ... |
    """
    hints = typing.get_type_hints(cls)
    lines = [
        "| key | type | default | allowed | rule | public code | what it is |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            continue
        meta = f.metadata
        rule = f"`{meta['rule']}`" if meta.get("rule") else ""
        public = f"`{_plain(meta['public'])}`" if "public" in meta else ""
        doc = " ".join(str(meta.get("doc", "")).split())
        key = f"{prefix}.{f.name}" if prefix else f.name
        lines.append(
            f"| `{key}` | {_type_name(hint)} | `{_plain(field_default(f))}` "
            f"| {_allowed(meta)} | {rule} | {public} | {doc} |"
        )
    return "\n".join(lines)


def _type_name(hint: Any) -> str:
    return getattr(hint, "__name__", None) or str(hint).replace("typing.", "")


def _plain(value: Any) -> str:
    plain = to_mapping(value)
    return "null" if plain is None else str(plain)


def _allowed(meta: Mapping[str, Any]) -> str:
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    if meta.get("choices"):
        return ", ".join(f"`{c}`" for c in meta["choices"])
    if meta.get("allowed"):
        return f"{meta['allowed']}{unit}"
    ge, gt, le, lt = (meta.get(k) for k in ("ge", "gt", "le", "lt"))
    if ge is not None and le is not None:
        return f"{_number(ge)} to {_number(le)}{unit}"
    parts = [
        f">= {_number(ge)}" if ge is not None else "",
        f"> {_number(gt)}" if gt is not None else "",
    ]
    parts += [
        f"<= {_number(le)}" if le is not None else "",
        f"< {_number(lt)}" if lt is not None else "",
    ]
    return (" and ".join(p for p in parts if p) + unit).strip() or "any"


def _number(v: float) -> str:
    if v == 2**63 - 1:
        return "2^63 - 1"
    if isinstance(v, int) and v >= 2**16 and v & (v - 1) == 0:
        return f"2^{v.bit_length() - 1}"
    return f"{v:g}" if isinstance(v, float) else str(v)
