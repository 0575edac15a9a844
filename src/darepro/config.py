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
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import yaml

from darepro.errors import ConfigError, did_you_mean

T = TypeVar("T")


def spec(
    doc: str,
    *,
    unit: str = "",
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple[str, ...] | None = None,
) -> dict[str, Any]:
    """Metadata of one config field: its documentation, unit and valid range."""
    return {"doc": doc, "unit": unit, "ge": ge, "gt": gt, "le": le, "lt": lt, "choices": choices}


@dataclass(frozen=True)
class GridConfig:
    """Rasterisation of the world and of the robot's map."""

    cell_size_m: float = field(
        default=0.25, metadata=spec("side of a grid cell", unit="m", gt=0.01, le=5.0)
    )
    margin_m: float = field(
        default=1.0,
        metadata=spec(
            "free border added around the walls' bounding box", unit="m", ge=0.0, le=100.0
        ),
    )


@dataclass(frozen=True)
class SensorConfig:
    """The 360-degree lidar (paper, Section V-A)."""

    n_rays: int = field(
        default=720, metadata=spec("rays (beams) evenly spaced over 360 degrees", ge=8, le=100_000)
    )
    max_range_m: float = field(
        default=4.5, metadata=spec("maximum range", unit="m", gt=0.0, le=100.0)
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


# --------------------------------------------------------------------------------------
# Building configs from plain data


def _parse_float(value: Any, where: str) -> float:
    if isinstance(value, bool):
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    if isinstance(value, int | float):
        out = float(value)
    elif isinstance(value, str) and value.strip().lower() in {"inf", ".inf", "+inf", "infinity"}:
        out = math.inf
    else:
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    if math.isnan(out):
        raise ConfigError(f"{where}: expected a number, got NaN")
    return out


def _parse_int(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
    if isinstance(value, float) and (not math.isfinite(value) or value != int(value)):
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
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
                f"{where}: {value!r}{unit} is out of range; expected {sym} {bound}{unit}"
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
    SensorConfig(n_rays=720, max_range_m=6.0)
    >>> from_mapping(SensorConfig, {"max_rang_m": 6})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: config: unknown key 'max_rang_m' (did you mean 'max_range_m'?); ...

    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping of keys to values, got {data!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    hints = _resolve_hints(cls)
    for key in data:
        if key not in fields:
            raise ConfigError(
                f"{where}: unknown key {key!r}{did_you_mean(str(key), fields)}; "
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
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        out = value
    elif hint is str:
        choices = meta.get("choices") or ()
        if isinstance(value, bool) and str(value).lower() in choices:
            # YAML reads an unquoted `true` as a boolean; a choice of that name is meant.
            value = str(value).lower()
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        out = value
    else:
        raise ConfigError(f"{where}: cannot parse a value of type {hint!r}")  # pragma: no cover
    choices = meta.get("choices")
    if choices is not None and out not in choices:
        raise ConfigError(
            f"{where}: {out!r} is not valid{did_you_mean(str(out), choices)}; "
            f"expected one of {', '.join(choices)}"
        )
    return out


def _planner_from_mapping(data: Mapping[str, Any], where: str) -> PlannerConfig:
    # The parameters stay plain data here: checking them against the planner's dataclass
    # needs the planner, which darepro.sim.planners.resolve_planner_config loads, so that
    # reading a config file never imports the planners (and numba).
    name = data.get("name", "nf")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where}.name: expected a planner name, got {name!r}")
    raw = data.get("params")
    if raw is not None and not isinstance(raw, Mapping):
        raise ConfigError(f"{where}.params: expected a mapping of parameters, got {raw!r}")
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


def load_yaml(path: str | Path) -> Any:
    """Read a YAML file with the safe loader, raising :class:`ConfigError` on failure."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read config file: {exc.strerror}") from exc
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{p}{line}: not valid YAML: {exc}") from exc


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
            raise ConfigError(f"{path}: expected a mapping at the top level, got {loaded!r}")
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
