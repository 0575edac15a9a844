"""Checks of a workflow config beyond its JSON schema, run when the workflow loads.

``workflow/rules/common.smk`` calls :func:`check_workflow_config` before Snakemake's own
``validate``, so that a config that could never run stops the workflow at once, a dry run
of the default target included, naming the file or key, the bad value and what was
expected:

* every config file is read again with darepro's YAML loader: a key given twice in one
  mapping (two planner labels ``da``, two map labels) is an error naming both lines, where
  YAML and Snakemake keep the last silently;
* a value that expands to more than :data:`MAX_CONFIG_NODES` nodes (a YAML alias bomb) is
  refused before anything walks it (JSON Schema's messages would print it);
* where the schema says ``integer`` a float is refused (JSON Schema takes ``2.0`` as an
  integer, ``range(2.0)`` then fails); NaN anywhere, and infinity where the schema says
  ``number``, are refused;
* the config is validated against its JSON Schema here, so that any mistake is one line
  (:func:`check_schema`): a misspelt or unknown key names the key, the file and line it is
  on and the nearest valid key; any other schema error names the value's key and file.
  Snakemake's ``validate`` would print the whole schema (about 100 lines);
* a ``user_experiment``'s maps must exist, their import options be valid, its planners be
  registered with valid parameters, and its ``settings`` be episode settings with valid
  values: each (planner, settings) pair is built as ``darepro episode`` will build it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from darepro.config import load_yaml
from darepro.errors import ConfigError, DareproError, clip, short_repr

MAX_CONFIG_NODES = 100_000
"""Most values (mappings, lists and scalars, counted as expanded) a workflow config may hold;
the paper's holds about 200."""


def check_workflow_config(
    config: Mapping[str, Any],
    files: Iterable[str | Path],
    schema: str | Path,
    user_schema: str | Path | None = None,
) -> None:
    """Run every check of the module docstring that does not need the schema validated.

    Parameters
    ----------
    config : mapping
        Snakemake's merged config.
    files : iterable of path
        The config files it was read from, in order of precedence, lowest first (the
        ``configfile:`` directives, then ``--configfile``'s files): an error names the last
        one that sets the key.
    schema, user_schema : path
        The JSON Schemas (YAML) of the config and of its ``user_experiment`` section.

    Raises
    ------
    ConfigError
        Naming the file and lines, or the key, the bad value and what was expected.

    """
    files = list(files)
    for f in files:
        check_config_file(f)
    check_size(config)
    main = load_yaml(schema)
    section = config.get("user_experiment")
    user = load_yaml(user_schema) if user_schema is not None else None
    check_keys(config, main, "config", files)
    if isinstance(section, Mapping) and user is not None:
        check_keys(section, user, "user_experiment", files, ("user_experiment",))
    check_numbers(config, main, "config", files)
    if isinstance(section, Mapping) and user is not None:
        check_numbers(section, user, "user_experiment", files, ("user_experiment",))
    check_schema(config, main, "config", files)
    if isinstance(section, Mapping) and user is not None:
        check_schema(section, user, "user_experiment", files, ("user_experiment",))


def check_config_file(path: str | Path) -> None:
    """Read a config file with darepro's loader: a repeated key is an error naming its lines."""
    p = Path(path)
    if p.suffix.lower() == ".json":
        return  # Snakemake reads JSON first, and JSON keeps the last key too, but rarely
    try:
        doc = load_yaml(p)
    except ConfigError as exc:  # "FILE:LINE: not valid YAML: key 'da' appears twice (...)"
        raise ConfigError(f"config file {exc}".replace("not valid YAML: key ", "key ")) from None
    try:
        check_size(doc)
    except ConfigError as exc:
        raise ConfigError(f"config file {p}: {exc}") from None


def check_size(value: Any, where: str = "config", limit: int = MAX_CONFIG_NODES) -> None:
    """Refuse a value that expands to more than ``limit`` nodes, naming its largest key.

    Aliases are counted as often as they are used, each shared value measured once, so a
    bomb of nine levels of nine aliases costs 81 steps here, not 9**9.

    >>> a = ["x"] * 9
    >>> for _ in range(8):
    ...     a = [a] * 9
    >>> check_size({"settings": {"max_steps": a}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: config.settings.max_steps: expands to 435848050 values ...
    """
    sizes: dict[int, int] = {}

    def size(v: Any, depth: int = 0) -> int:
        if depth > 100:
            raise ConfigError(f"{where}: nested more than 100 levels deep; expected a config")
        key = id(v)
        if key in sizes:
            return sizes[key]
        if isinstance(v, Mapping):
            n = 1 + sum(size(x, depth + 1) for x in v.values())
        elif isinstance(v, list | tuple):
            n = 1 + sum(size(x, depth + 1) for x in v)
        else:
            n = 1
        if isinstance(v, Mapping | list | tuple):
            sizes[key] = n
        return n

    if size(value) <= limit:
        return
    path, node = where, value
    while isinstance(node, Mapping):  # descend through the keys to the value over the limit
        big = [(f"{path}.{k}", x) for k, x in node.items() if size(x) > limit]
        if not big:
            break
        path, node = big[0]
    raise ConfigError(
        f"{path}: expands to {size(node)} values (a YAML alias bomb?); expected a config of "
        f"at most {limit} values"
    )


def _resolve(schema: Mapping[str, Any], root: Mapping[str, Any]) -> Mapping[str, Any]:
    ref = schema.get("$ref")
    if isinstance(ref, str) and ref.startswith("#/"):
        node: Any = root
        for part in ref[2:].split("/"):
            node = node.get(part, {}) if isinstance(node, Mapping) else {}
        return node if isinstance(node, Mapping) else {}
    return schema


def check_numbers(
    value: Any,
    schema: Mapping[str, Any],
    where: str,
    files: Iterable[str | Path] = (),
    prefix: tuple[str | int, ...] = (),
) -> None:
    """Refuse floats where ``schema`` says integer, NaN anywhere, infinity for a number.

    With ``files`` the error names the file and line of the value (:func:`locate`).

    >>> check_numbers({"seed": 2.0}, {"properties": {"seed": {"type": "integer"}}}, "config")
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: config.seed: 2.0; expected an integer
    """
    try:
        _walk(value, schema, schema, where, prefix)
    except _BadNumber as bad:
        raise ConfigError(f"{locate(files, bad.keys)}{bad.message}") from None


class _BadNumber(Exception):
    def __init__(self, message: str, keys: tuple[str | int, ...]) -> None:
        self.message, self.keys = message, keys


def _walk(
    value: Any,
    schema: Mapping[str, Any],
    root: Mapping[str, Any],
    where: str,
    keys: tuple[str | int, ...],
) -> None:
    schema = _resolve(schema, root)
    if isinstance(value, float) and math.isnan(value):
        raise _BadNumber(f"{where}: NaN; expected a number", keys)
    kind = schema.get("type")
    if kind == "integer" and isinstance(value, float | bool):
        raise _BadNumber(f"{where}: {short_repr(value)}; expected an integer", keys)
    if kind == "number" and isinstance(value, float) and math.isinf(value):
        raise _BadNumber(f"{where}: {short_repr(value)}; expected a finite number", keys)
    if isinstance(value, Mapping):
        props = schema.get("properties", {})
        extra = schema.get("additionalProperties")
        for k, v in value.items():
            sub = props.get(k) if isinstance(props, Mapping) else None
            if sub is None and isinstance(extra, Mapping):
                sub = extra
            _walk(v, sub or {}, root, f"{where}.{k}", (*keys, k))
    elif isinstance(value, list):
        items = schema.get("items")
        for i, v in enumerate(value):
            sub = items if isinstance(items, Mapping) else {}
            _walk(v, sub, root, f"{where}[{i}]", (*keys, i))


def locate(files: Iterable[str | Path], keys: tuple[str | int, ...], key: bool = False) -> str:
    """Return ``"FILE:LINE: "`` of the value at ``keys`` in the last file that sets it.

    Later config files override earlier ones, so the last file holding the keys gave the
    value; with ``key`` the line of the key itself. A value in none of ``files`` came from
    Snakemake's ``--config`` (``"--config: "``); without files, ``""``.
    """
    files = list(files)
    for f in reversed(files):
        node = _compose(f)
        for i, k in enumerate(keys):
            node = _child(node, k, key and i == len(keys) - 1)
            if node is None:
                break
        if node is not None:
            return f"{f}:{node.start_mark.line + 1}: "
    return "--config: " if files else ""


def _compose(path: str | Path) -> Any:
    import yaml

    try:
        return yaml.compose(Path(path).read_text(encoding="utf-8"), Loader=yaml.SafeLoader)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None


def _child(node: Any, k: str | int, key: bool) -> Any:
    import yaml

    if isinstance(node, yaml.MappingNode):
        for knode, vnode in node.value:
            if knode.value == str(k):
                return knode if key else vnode
    elif isinstance(node, yaml.SequenceNode) and isinstance(k, int) and k < len(node.value):
        return node.value[k]
    return None


def nearest(name: str, valid: Iterable[str]) -> str:
    """Return the valid name most like ``name`` (by difflib's ratio; the first of equals).

    >>> nearest("startz", ["name", "starts", "seed"])
    'starts'
    """
    import difflib

    return max(valid, key=lambda v: difflib.SequenceMatcher(None, name, v).ratio())


def check_keys(
    value: Any,
    schema: Mapping[str, Any],
    where: str,
    files: Iterable[str | Path] = (),
    prefix: tuple[str | int, ...] = (),
) -> None:
    """Refuse a key that the schema does not allow, in one line naming its file and line.

    Wherever the schema lists a mapping's ``properties`` and allows no others.

    >>> check_keys({"startz": 3}, {"properties": {"starts": {}}, "additionalProperties": False},
    ...            "config")
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: config: unknown key 'startz' (did you mean 'starts'?); expected one of: starts
    """  # noqa: E501
    _keys(value, schema, schema, where, list(files), prefix)


def _keys(
    value: Any,
    schema: Mapping[str, Any],
    root: Mapping[str, Any],
    where: str,
    files: list[str | Path],
    keys: tuple[str | int, ...],
) -> None:
    schema = _resolve(schema, root)
    if isinstance(value, Mapping):
        props = schema.get("properties")
        props = props if isinstance(props, Mapping) else {}
        extra = schema.get("additionalProperties")
        for k, v in value.items():
            if k not in props and extra is False and props:
                valid = list(props)
                raise ConfigError(
                    f"{locate(files, (*keys, k), key=True)}{where}: unknown key "
                    f"{short_repr(k)} (did you mean {nearest(str(k), valid)!r}?); expected one "
                    f"of: {', '.join(valid)}"
                )
            sub = props.get(k)
            if sub is None and isinstance(extra, Mapping):
                sub = extra
            _keys(v, sub or {}, root, f"{where}.{k}", files, (*keys, k))
    elif isinstance(value, list):
        items = schema.get("items")
        for i, v in enumerate(value):
            sub = items if isinstance(items, Mapping) else {}
            if "anyOf" in sub and isinstance(v, Mapping):  # a {name, params} planner entry
                sub = next((a for a in sub["anyOf"] if a.get("type") == "object"), {})
            _keys(v, sub, root, f"{where}[{i}]", files, (*keys, i))


def check_schema(
    value: Any,
    schema: Mapping[str, Any],
    where: str,
    files: Iterable[str | Path] = (),
    prefix: tuple[str | int, ...] = (),
) -> None:
    """Validate ``value`` against its JSON Schema; the first error is one line.

    The line names the key and the file and line of the value, and says what was wrong
    in JSON Schema's words (``-1 is less than the minimum of 1``).

    >>> check_schema({"starts": 0}, {"properties": {"starts": {"minimum": 1}}}, "config")
    Traceback (most recent call last):
    ...
    darepro.errors.ConfigError: config.starts: 0 is less than the minimum of 1
    """
    import jsonschema
    from jsonschema.exceptions import best_match

    cls = jsonschema.validators.validator_for(schema, default=jsonschema.Draft202012Validator)
    error = best_match(cls(schema).iter_errors(value))
    if error is None:
        return
    path = tuple(error.absolute_path)
    name = where + "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in path)
    if error.validator == "additionalProperties" and isinstance(error.instance, Mapping):
        check_keys(error.instance, error.schema, name, files, (*prefix, *path))
    where = locate(files, (*prefix, *path))
    if error.validator in ("oneOf", "anyOf") and isinstance(error.schema, Mapping):
        kinds = [_resolve(a, schema) for a in error.schema[error.validator]]
        if isinstance(error.instance, Mapping):  # the mapping it was meant to be, by its keys
            maps = [k for k in kinds if isinstance(k.get("properties"), Mapping)]
            if maps:
                like = max(maps, key=lambda k: len(set(k["properties"]) & set(error.instance)))
                check_keys(error.instance, like, name, files, (*prefix, *path))
                check_schema(error.instance, like, name, files, (*prefix, *path))
        raise ConfigError(
            f"{where}{name}: {short_repr(error.instance)}; expected "
            + " or ".join(_kind(k) for k in kinds)
        )
    raise ConfigError(f"{where}{name}: {clip(error.message, 200)}")


def _kind(schema: Mapping[str, Any]) -> str:
    """Say in a few words what a value of ``schema`` is (``an integer >= 1``, ``null``).

    >>> _kind({"type": "object", "properties": {"path": {}, "resolution": {}}})
    'a mapping {path, resolution}'
    """
    if "const" in schema:
        return repr(schema["const"])
    if "enum" in schema:
        return "one of " + ", ".join(map(repr, schema["enum"]))
    kind = schema.get("type")
    if kind == "object":
        props = schema.get("properties")
        return "a mapping {" + ", ".join(props) + "}" if isinstance(props, Mapping) else "a mapping"
    words = {"null": "null", "string": "a string", "integer": "an integer", "number": "a number"}
    text = words.get(str(kind), f"a {kind}")
    if "minimum" in schema:
        text += f" >= {schema['minimum']}"
    return text


def check_user_experiment(
    section: Mapping[str, Any], workdir: str | Path = ".", files: Iterable[str | Path] = ()
) -> None:
    """Check a (schema-validated) ``user_experiment`` as its jobs will use it.

    Maps exist (relative to ``workdir``) and their import options are valid; every planner
    label's planner, parameters and the ``settings`` make a valid episode config, built as
    ``darepro episode`` builds it from the rule's arguments. A bad parameter or setting is
    named with the file and line that gave it (``files``, lowest precedence first). A planner
    name that only a planner file registers is refused: each job is a process of its own,
    which knows the name only when the entry names the file (``FILE.py:NAME``).
    """
    from darepro.analysis.user_experiment import episode_sets
    from darepro.sim.planners import file_reference
    from darepro.world.raster import RasterOptions

    files = list(files)
    for label, entry in section["maps"].items():
        where = f"user_experiment.maps.{label}"
        path = Path(workdir) / entry["path"]
        if not path.is_file():
            raise ConfigError(
                f"{where}.path: {short_repr(entry['path'])} does not exist (relative to the "
                f"working directory {Path(workdir).resolve()}); expected a map file"
            )
        origin = entry.get("origin")
        at = entry.get("interior_at")
        try:
            RasterOptions(
                resolution_m=entry.get("resolution"),
                origin=tuple(origin) if origin is not None else None,
                unknown=entry.get("unknown", "wall"),
                min_obstacle_m2=entry.get("min_obstacle_m2", 0.01),
                close_gaps_m=entry.get("close_gaps_m", 0.0),
                interior_at=tuple(at) if at is not None else None,
                force_close_gaps=bool(entry.get("force_close_gaps", False)),
            )
        except (ConfigError, TypeError) as exc:
            raise ConfigError(f"{where}: {exc}") from None

    for label, p in section["planners"].items():
        where = f"user_experiment.planners.{label}"
        sets = episode_sets(section, label)
        try:
            _build_episode(p["name"], sets, where)
        except DareproError as exc:
            raise _setting_error(section, label, sets, exc, files) from None
        named = file_reference(p["name"], workdir)
        if named is not None:
            file, ref = named
            raise ConfigError(
                f"{locate(files, ('user_experiment', 'planners', label, 'name'))}{where}.name: "
                f"{p['name']!r} is registered by the planner file {file}, which a job loads "
                f"only when it is named; expected {ref!r}"
            )


def _build_episode(name: str, sets: list[str], where: str) -> None:
    """Build planner ``name``'s episode config with ``sets`` as ``darepro episode`` does."""
    from darepro.config import EpisodeConfig, PlannerConfig, apply_sets
    from darepro.sim.setup import Setup

    cfg = apply_sets(EpisodeConfig(planner=PlannerConfig(name=name)), sets)
    Setup(cfg, where)  # the planner, its parameters and the protocol's rules


def _setting_error(
    section: Mapping[str, Any],
    label: str,
    sets: list[str],
    exc: DareproError,
    files: list[str | Path],
) -> ConfigError:
    """Name the parameter or setting that alone makes planner ``label``'s config fail.

    ``sets`` are :func:`~darepro.analysis.user_experiment.episode_sets`: the planner's
    ``params`` first, then the section's ``settings``, in order.
    """
    where = f"user_experiment.planners.{label}"
    params = list(section["planners"][label].get("params") or {})
    name = section["planners"][label]["name"]
    try:
        _build_episode(name, [], where)
    except DareproError:  # the planner itself, not one of its settings
        sets = []
    for item in sets:
        key = item.split("=", 1)[0]
        param = key.removeprefix("planner.params.")
        try:
            _build_episode(name, [item], where)
        except DareproError as alone:
            if param != key and param in params:
                keys: tuple[str | int, ...] = ("planners", label, "params", param)
                text = str(alone).replace(f"{where}.planner.params", f"{where}.params")
            else:
                keys = ("settings", key)
                text = str(alone).replace("config (--set)", "user_experiment.settings")
                text = text.replace(f"{where}.planner.params", "user_experiment.settings")
            return ConfigError(f"{locate(files, ('user_experiment', *keys), key=True)}{text}")
    text = str(exc).replace("config (--set)", f"{where} with user_experiment.settings")
    text = text if text.startswith(where) else f"{where}: {text}"
    return ConfigError(f"{locate(files, ('user_experiment', 'planners', label))}{text}")
