"""Planners as small strategies, each declared once by a :class:`PlannerSpec`.

A planner is one file. It registers a function, and everything the command line, the
workflow, the tables and the figures need to know about it is declared in the same call::

    from darepro.sim.planners import register_planner

    @register_planner("second", label="Second nearest", colour="#dd8452", uses_predictions=False)
    def second_nearest_frontier(ctx):
        \"\"\"Go to the second nearest reachable frontier (the nearest if it is alone).\"\"\"
        res = ctx.search_from_robot(stop_after=2)
        if len(res.targets_found) == 0:
            return None
        goal = res.targets_found[-1]
        return ctx.decision_to(res, goal, score=-float(res.length(goal)))

A planner with parameters also names a frozen dataclass; its fields become the
``planner.params`` keys of the config and the function is called as ``plan(ctx, params)``.

Where planners come from (:func:`get_planner`):

* the built-in modules of this package;
* the entry-point group ``darepro.planners`` of installed distributions (the entry point's
  name is the planner's name; loading it imports the module, which registers the planner);
* a reference ``package.module:function`` anywhere a name is accepted (CLI ``--planner``,
  workflow configs): the module is imported and the function is the planner. Its registry
  name is the reference itself, so another process can find it again;
* a reference ``path/to/file.py:NAME`` likewise, without ``PYTHONPATH``: the file is
  imported, ``NAME`` is its function or a name it registers (:func:`_load_file_reference`).

Configs keep a planner's parameters as plain data (:class:`~darepro.config.PlannerConfig`);
:func:`resolve_planner_config` checks them against the planner's dataclass and fills in
the defaults, so reading a YAML file never imports a planner.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import os
import pkgutil
import re
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from darepro.config import EpisodeConfig, PlannerConfig, from_mapping, to_mapping
from darepro.errors import ConfigError, UnknownNameError, clip, did_you_mean, short_repr
from darepro.sim.planners._listing import PlannerInfo

if TYPE_CHECKING:
    from darepro.sim.planners.base import (
        Decision,
        PlannerContractError,
        PlanningContext,
        check_decision,
    )
    from darepro.sim.rules.planning import CandidatesRule

_FROM_BASE = frozenset({"Decision", "PlannerContractError", "PlanningContext", "check_decision"})


def __getattr__(name: str) -> Any:
    # The planner contract (NumPy) is imported when first used, not to list planners.
    if name in _FROM_BASE:
        from darepro.sim.planners import base

        return getattr(base, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ENTRY_POINT_GROUP",
    "Decision",
    "PlannerContractError",
    "PlannerSpec",
    "PlanningContext",
    "check_decision",
    "get_planner",
    "planner_infos",
    "planner_names",
    "planner_params_type",
    "register_planner",
    "register_variant",
    "resolve_planner_config",
]

ENTRY_POINT_GROUP = "darepro.planners"
"""Entry-point group through which installed distributions provide planners."""

_NAME = re.compile(r"[a-z][a-z0-9_-]*")
_REF = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_]*")

Params = Mapping[str, Any]
"""A planner's parameters as plain data (field name -> value), defaults filled in."""


def fmt(x: float) -> str:
    """Write a number for a path: ``inf``, ``-4``, ``2``, ``0.5`` (shortest exact form).

    Examples
    --------
    >>> [fmt(v) for v in (float("inf"), -4.0, 2, 0.5, 1e-3)]
    ['inf', '-4', '2', '0.5', '0.001']

    """
    v = float(x)
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == int(v):
        return str(int(v))
    return repr(v)


@dataclass(frozen=True)
class PlannerSpec:
    """A registered planner: the one place that says everything about it.

    Parameters
    ----------
    name : str
        Registry name (``"nf"``, ``"da"``, ...), also its directory in result paths and its
        ``planner`` in episode tables.
    fn : callable
        ``fn(ctx)`` or ``fn(ctx, params)`` returning a :class:`Decision` or None.
    params_type : type or None
        Frozen dataclass of the planner's parameters.
    summary : str
        First line of the function's docstring.
    label : str
        Short name in tables and legends (default: the name in capitals).
    title : str
        Long name, as a paper would write it (default: the label).
    colour : str
        Matplotlib colour of the planner in every figure.
    marker : str
        Matplotlib marker of the planner in every figure.
    colours : mapping of str to str
        Colours of variants, keyed by the value of the parameter ``gain`` (for example IG
        with true gain), used where a figure shows both.
    uses_predictions : bool or callable
        Whether the planner reads the map predictions (``config.prediction``), or a function
        of its parameters saying so. A planner that does not gets one episode whatever the
        predictions (prediction ``same``, no ``c_p`` in its path or table row).
    collapse : callable, optional
        ``collapse(params) -> name or None``: the planner these parameter settings are
        exactly (IG at ``lambda = 0`` is nearest frontier), so that the episode runs once.
    path_params : tuple of (str, str)
        ``(prefix, field)`` pairs: the parameters written into the variant of a result path,
        in order, each as ``prefix + value``. Default: every field, prefixed by its name
        without underscores. See :meth:`variant`.
    searches_window : bool
        Under the public code's candidates rule, the robot's breadth-first search runs
        until it has also reached every passable cell of the local window (distance
        advantage's set R), as the public code's distance advantage and the planners it
        derives from it do (:meth:`~darepro.sim.planners.base.PlanningContext.breadth_first`).
    rules : tuple of str
        The planner-specific rules of the protocol it reads (``candidates``, ``ig``;
        :data:`darepro.sim.rules.RULES`): a switch of such a rule changes only the episodes
        of the planners that declare it (the ablation runs it for them alone).
    variants : mapping of str to callable
        Implementations under the candidates rule's other variants, by variant name
        (``nearest``: the public code's candidates), registered with
        :func:`register_variant`; the episode binds the one its rule picks, once.

    """

    name: str
    fn: Callable[..., Decision | None]
    params_type: type | None = None
    summary: str = ""
    label: str = ""
    title: str = ""
    colour: str = "#7f7f7f"
    marker: str = "o"
    colours: Mapping[str, str] = field(default_factory=dict)
    uses_predictions: bool | Callable[[Params], bool] = True
    collapse: Callable[[Params], str | None] | None = None
    path_params: tuple[tuple[str, str], ...] | None = None
    searches_window: bool = False
    rules: tuple[str, ...] = ()
    variants: Mapping[str, Callable[..., Decision | None]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.label:
            object.__setattr__(self, "label", self.name.upper())
        if not self.title:
            object.__setattr__(self, "title", self.label)
        if self.path_params is None:
            fields = dataclasses.fields(self.params_type) if self.params_type else ()
            object.__setattr__(
                self, "path_params", tuple((f.name.replace("_", ""), f.name) for f in fields)
            )

    # -- parameters ------------------------------------------------------------------

    def params(self, raw: Any = None, where: str = "config.planner.params") -> Any:
        """Return the parameter dataclass instance for ``raw`` (plain data, an instance, None).

        Raises
        ------
        ConfigError
            For an unknown key, a wrong type or a value out of range (naming ``where``), or
            parameters given to a planner without any.

        """
        if self.params_type is None:
            if raw:
                raise ConfigError(
                    f"{where}: planner {self.name!r} takes no parameters, got {raw!r}"
                )
            return None
        if isinstance(raw, self.params_type):
            return raw
        if dataclasses.is_dataclass(raw) and not isinstance(raw, type):
            raise ConfigError(
                f"{where}: planner {self.name!r} expects {self.params_type.__name__}, got {raw!r}"
            )
        return from_mapping(self.params_type, raw, where)

    def plain_params(self, raw: Any = None) -> dict[str, Any]:
        """Return the parameters as plain data with every default filled in."""
        p = self.params(raw)
        return {} if p is None else dict(to_mapping(p))

    def predicts(self, params: Any = None) -> bool:
        """Whether the planner reads predictions under these parameters."""
        if callable(self.uses_predictions):
            return bool(self.uses_predictions(self.plain_params(params)))
        return bool(self.uses_predictions)

    def bind(
        self, params: Any, candidates: CandidatesRule | None = None
    ) -> Callable[[PlanningContext], Decision | None]:
        """Return ``plan(ctx)`` with the parameters bound (checked, defaults filled in).

        ``candidates``: the episode's candidates rule, which picks the implementation
        (:attr:`variants`); the planner's own function without one. A planner from outside
        darepro (a plugin) is returned inside the guard of :mod:`darepro.sim.planners._guard`:
        its exceptions, exits, wrong return types and changes to the robot's map end in one
        clear error.
        """
        from darepro.sim.planners._guard import guarded, is_plugin

        fn = self.fn if candidates is None else candidates.implementation(self.fn, self.variants)
        if self.params_type is None:
            self.params(params)
            plan: Callable[[PlanningContext], Decision | None] = fn
        else:
            bound = self.params(params)

            def plan(ctx: PlanningContext) -> Decision | None:
                return fn(ctx, bound)

        return guarded(self.name, plan, fn) if is_plugin(fn) else plan

    # -- result paths ----------------------------------------------------------------

    def variant(self, params: Any, c_p: float) -> str:
        """Name these settings in a result path: ``{prefix}{value}_..._cp{c_p}``, or ``base``.

        The ``cp`` part appears only for a planner that uses predictions.
        """
        p = self.plain_params(params)
        parts = self._variant_parts(p)
        if self.predicts(p):
            parts.append(f"cp{fmt(c_p)}")
        return "_".join(parts) or "base"

    def variant_params(self, params: Any, exclude: Collection[str] = ()) -> str:
        """Name the parameters of a variant as :meth:`variant` does, without ``c_p``.

        Fields in ``exclude`` are left out (an episode table has columns of their own for
        ``gain`` and ``lambda_m``); ``""`` when nothing is left.

        >>> get_planner("tsp").variant_params(None)
        'elkai'
        >>> get_planner("ig").variant_params(None, exclude=("gain", "lambda_m"))
        ''
        """
        return "_".join(self._variant_parts(self.plain_params(params), exclude))

    def _variant_parts(self, p: Mapping[str, Any], exclude: Collection[str] = ()) -> list[str]:
        parts = []
        for prefix, name in self.path_params or ():
            if name in exclude:
                continue
            value = p[name]
            text = (
                fmt(value)
                if isinstance(value, int | float) and not isinstance(value, bool)
                else str(value)
            )
            if "_" in text or "/" in text:
                raise ConfigError(
                    f"planner {self.name!r}: parameter {name} = {value!r} cannot be written "
                    "into a result path (no '_' or '/')"
                )
            parts.append(f"{prefix}{text}")
        return parts

    def parse_variant(self, variant: str) -> tuple[dict[str, Any], float]:
        """Invert :meth:`variant`: return (parameters as plain data, ``c_p``).

        Raises
        ------
        ConfigError
            When ``variant`` is not a variant of this planner.

        """
        bad = ConfigError(f"{variant!r} is not a variant of planner {self.name!r}")
        names = list(self.path_params or ())
        parts = [] if variant == "base" else variant.split("_")
        raw: dict[str, Any] = {}
        for prefix, name in names:
            if not parts or not parts[0].startswith(prefix):
                raise bad
            raw[name] = _plain_value(parts.pop(0)[len(prefix) :])
        c_p = math.inf
        try:
            p = self.plain_params(raw)
        except ConfigError:
            raise bad from None
        if self.predicts(p):
            if len(parts) != 1 or not parts[0].startswith("cp"):
                raise bad
            try:
                c_p = float(parts[0][2:])
            except ValueError:
                raise bad from None
            if math.isnan(c_p) or c_p < 0:
                raise bad
        elif parts:
            raise bad
        return raw, c_p


def _plain_value(text: str) -> Any:
    if text == "inf":
        return "inf"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


_REGISTRY: dict[str, PlannerSpec] = {}


def register_planner(
    name: str, params: type | None = None, **declared: Any
) -> Callable[[Callable[..., Decision | None]], Callable[..., Decision | None]]:
    """Register a planner function under ``name`` (decorator).

    Parameters
    ----------
    name : str
        Registry name: new; lower case letters, digits, ``_`` and ``-``, starting with a
        letter.
    params : type, optional
        Frozen dataclass of the planner's parameters.
    **declared
        The other fields of :class:`PlannerSpec` (``label``, ``colour``,
        ``uses_predictions``, ...).

    """
    if not _NAME.fullmatch(name) and not _REF.fullmatch(name):
        raise ValueError(
            f"planner name {name!r}: expected lower case letters, digits, '_' and '-', "
            "starting with a letter"
        )
    unknown = set(declared) - {f.name for f in dataclasses.fields(PlannerSpec)}
    if unknown or {"name", "fn", "params_type", "summary"} & set(declared):
        raise TypeError(f"register_planner({name!r}): unknown spec fields {sorted(declared)}")

    def deco(fn: Callable[..., Decision | None]) -> Callable[..., Decision | None]:
        if name in _REGISTRY and _REGISTRY[name].fn is not fn:
            raise ValueError(f"a planner named {name!r} is already registered")
        _check_arity(name, fn, params)
        doc = inspect.getdoc(fn) or ""
        spec = PlannerSpec(name, fn, params, doc.splitlines()[0] if doc else "", **declared)
        _REGISTRY[name] = spec
        fn.__darepro_planner__ = spec  # type: ignore[attr-defined]
        return fn

    return deco


def register_variant(
    name: str, candidates: str
) -> Callable[[Callable[..., Decision | None]], Callable[..., Decision | None]]:
    """Register a function as planner ``name``'s implementation under a candidates rule.

    ``candidates``: the rule's variant name (``"nearest"``, the public code's candidates;
    :class:`~darepro.sim.rules.planning.CandidatesRule`). The function takes what the
    planner takes; the planner must be registered first (in the same module, above).
    """

    def deco(fn: Callable[..., Decision | None]) -> Callable[..., Decision | None]:
        spec = _REGISTRY.get(name)
        if spec is None:
            raise ValueError(f"register_variant({name!r}): no planner {name!r} registered yet")
        _check_arity(name, fn, spec.params_type)
        spec = dataclasses.replace(spec, variants={**spec.variants, candidates: fn})
        _REGISTRY[name] = spec
        spec.fn.__darepro_planner__ = spec  # type: ignore[attr-defined]
        return fn

    return deco


def _check_arity(name: str, fn: Callable[..., Any], params: type | None) -> None:
    try:
        n_args = len(inspect.signature(fn).parameters)
    except (TypeError, ValueError):  # a callable without a signature: let the call decide
        return
    expected = 1 if params is None else 2
    if n_args != expected:
        raise TypeError(
            f"planner {name!r}: expected a function of {expected} argument(s) "
            f"({'ctx' if params is None else 'ctx, params'}), got {n_args}"
        )


def get_planner(name: str) -> PlannerSpec:
    """Return the planner ``name``: registered, an entry point, or ``package.module:function``.

    Raises
    ------
    UnknownNameError
        For an unknown name (listing the valid ones).
    ConfigError
        When a ``module:function`` reference or an entry point cannot be loaded.

    """
    _load_builtin()
    if name in _REGISTRY:
        return _REGISTRY[name]
    if re.fullmatch(r".+\.py:[A-Za-z_][A-Za-z0-9_-]*", name):
        return _load_file_reference(name)
    if _REF.fullmatch(name):
        return _load_reference(name)
    if _NAME.fullmatch(name) and _load_entry_point(name):
        return _REGISTRY[name]
    unknown = UnknownNameError("planner", name, planner_names())
    unknown.args = (f"{unknown}, or path/to/file.py:NAME for a planner in a file",)
    raise unknown from None


def _load_reference(ref: str) -> PlannerSpec:
    module_name, attr = ref.split(":")
    try:
        module = importlib.import_module(module_name)
        fn = getattr(module, attr)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(
            f"planner {ref!r}: cannot load {attr} from module {module_name} "
            f"({clip(str(exc), 200)}); expected package.module:function of an importable module"
        ) from exc
    except SystemExit as exc:
        raise ConfigError(
            f"planner {ref!r}: importing module {module_name} exited the interpreter "
            f"(sys.exit({short_repr(exc.code)})); expected a module that defines {attr}"
        ) from None
    except (KeyboardInterrupt, GeneratorExit):
        raise
    except BaseException as exc:  # the plugin's module itself fails: the user's input
        from darepro.sim.planners._guard import module_roots, raised_message

        when = f"while module {module_name} was imported"
        raise ConfigError(raised_message(ref, exc, when, module_roots(module_name))) from exc
    spec: PlannerSpec | None = getattr(fn, "__darepro_planner__", None)
    if spec is None:
        if not callable(fn):
            raise ConfigError(
                f"planner {ref!r}: {attr} is {short_repr(fn)} ({type(fn).__name__}); expected "
                "a function plan(ctx)"
            )
        try:
            _check_arity(ref, fn, None)
        except TypeError as exc:
            raise ConfigError(str(exc)) from None
        doc = inspect.getdoc(fn) or ""
        spec = PlannerSpec(ref, fn, None, doc.splitlines()[0] if doc else "", label=attr)
    else:
        spec = dataclasses.replace(spec, name=ref)
    _REGISTRY[ref] = spec
    return spec


def _load_file_reference(ref: str) -> PlannerSpec:
    """Load ``path/to/file.py:NAME``: a planner file of the user's, from any directory.

    The file is imported under its stem with its folder on ``sys.path`` (as ``python
    path/to/file.py`` would import it, so it may import modules beside it), without
    ``PYTHONPATH``; a relative path is relative to the working directory. ``NAME`` is a
    function of the file, or a planner name the file registers (``register_planner``), which
    is then known by that name as well. The registry name is the reference as given, so that
    another process (a workflow job, from the same directory) finds the planner again.
    """
    import sys
    from pathlib import Path

    file, name = ref.rsplit(":", 1)
    path = Path(file).expanduser().resolve()
    if not path.is_file():
        raise ConfigError(
            f"planner {ref!r}: no file {file} (relative to {Path.cwd()}); expected "
            "path/to/file.py:function, the path of a Python file"
        )
    stem = path.stem
    if not stem.isidentifier():
        raise ConfigError(
            f"planner {ref!r}: {path.name} cannot be imported as a module; expected a file "
            "name of letters, digits and '_' (not starting with a digit), ending in .py"
        )
    if str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))
    loaded = sys.modules.get(stem)
    origin = getattr(loaded, "__file__", None)
    if loaded is not None and (origin is None or Path(origin).resolve() != path):
        raise ConfigError(
            f"planner {ref!r}: a module named {stem} is already imported (from "
            f"{origin or 'built-in'}); expected a file named unlike any module (rename it)"
        )
    try:
        module = importlib.import_module(stem)
    except SystemExit as exc:
        raise ConfigError(
            f"planner {ref!r}: importing {path.name} exited the interpreter "
            f"(sys.exit({short_repr(exc.code)})); expected a file that defines {name}"
        ) from None
    except (KeyboardInterrupt, GeneratorExit):
        raise
    except BaseException as exc:  # the file itself fails: the user's input
        from darepro.sim.planners._guard import raised_message

        raise ConfigError(raised_message(ref, exc, f"while {file} was imported", (path,))) from exc
    mine = {n: s for n, s in _REGISTRY.items() if getattr(s.fn, "__module__", None) == stem}
    for n in mine:
        _FILE_OF.setdefault(n, path)
    if callable(getattr(module, name, None)):
        spec = _load_reference(f"{stem}:{name}")  # the function (the module is imported)
    elif name in mine:
        spec = mine[name]
    else:
        names = sorted(
            {k for k, v in vars(module).items() if inspect.isfunction(v) and v.__module__ == stem}
            | set(mine)
        )
        raise ConfigError(
            f"planner {ref!r}: {file} has no function {name} and registers no planner {name!r}"
            f"{did_you_mean(name, names)}; expected one of: {', '.join(names) or '(none)'}"
        )
    spec = dataclasses.replace(spec, name=ref)
    _REGISTRY[ref] = spec
    return spec


_FILE_OF: dict[str, Path] = {}
"""Planner names registered by a planner file (``path/to/file.py:NAME``), and the file."""


def file_reference(name: str, start: str | Path = ".") -> tuple[Path, str] | None:
    """Return the planner file that registered the bare ``name``, and how to name it.

    Another process (a workflow job) knows such a name only once the file is named there
    too: the reference is ``FILE.py:name`` with the file's path relative to ``start``.
    None for a name no planner file registered in this process, or one given with its file.

    >>> file_reference("nf") is None
    True
    """
    file = _FILE_OF.get(name)
    if file is None or ".py:" in name:
        return None
    return file, f"{os.path.relpath(file, Path(start).resolve())}:{name}"


def _entry_points() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _load_entry_point(name: str) -> bool:
    ep = _entry_points().get(name)
    if ep is None:
        return False
    try:
        obj = ep.load()
    except SystemExit as exc:
        raise ConfigError(
            f"planner {name!r}: loading entry point {ep.value!r} of group {ENTRY_POINT_GROUP} "
            f"exited the interpreter (sys.exit({short_repr(exc.code)}))"
        ) from None
    except Exception as exc:
        raise ConfigError(
            f"planner {name!r}: entry point {ep.value!r} of group {ENTRY_POINT_GROUP} fails to "
            f"load ({type(exc).__name__}: {clip(str(exc), 200)})"
        ) from exc
    if name not in _REGISTRY:
        spec: PlannerSpec | None = getattr(obj, "__darepro_planner__", None)
        if spec is None:
            raise ConfigError(
                f"planner {name!r}: entry point {ep.value!r} is not a function registered with "
                "darepro.sim.planners.register_planner"
            )
        _REGISTRY[name] = dataclasses.replace(spec, name=name)
    return True


def planner_params_type(name: str) -> type | None:
    """Return the parameter dataclass of planner ``name`` (None if it has none)."""
    return get_planner(name).params_type


def planner_names(entry_points: bool = True) -> list[str]:
    """Return the names of all registered planners (and installed entry points), sorted."""
    _load_builtin()
    names = set(_REGISTRY)
    if entry_points:
        names |= set(_entry_points())
    return sorted(names)


def planner_infos() -> list[PlannerInfo]:
    """Describe every known planner (``darepro planners``), sorted by name.

    Built-in planners not imported yet are read from their source
    (:mod:`darepro.sim.planners._listing`), so listing them imports no numba kernel;
    entry points are loaded (their modules imported) and described from their specs.
    """
    from darepro.sim.planners._listing import builtin_infos, info_of_spec

    infos = {i.name: i for i in builtin_infos(list(__path__), _SHARED_MODULES, _REGISTRY)}
    for name, spec in list(_REGISTRY.items()):
        infos.setdefault(name, info_of_spec(spec))
    for name in _entry_points():
        if name not in infos and _load_entry_point(name):
            infos[name] = info_of_spec(_REGISTRY[name])
    return [infos[n] for n in sorted(infos)]


def resolve_planner_config(config: EpisodeConfig, where: str = "config") -> EpisodeConfig:
    """Return ``config`` with its planner's parameters checked, defaults filled in, as data.

    Raises
    ------
    ConfigError
        For an unknown planner or a bad parameter (naming ``where``).

    """
    pc = config.planner
    spec = get_planner(pc.name)
    params = spec.params(pc.params, f"{where}.planner.params")
    return dataclasses.replace(config, planner=PlannerConfig(pc.name, params))


_SHARED_MODULES = frozenset({"base", "local", "nearest_candidates"})
"""Modules of this package that hold shared code, not a planner."""
_loaded = False


def _load_builtin() -> None:
    # Every other module of this package declares its planner on import: adding a built-in
    # planner is adding one file here.
    global _loaded
    if _loaded:
        return
    _loaded = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if not info.name.startswith("_") and info.name not in _SHARED_MODULES:
            importlib.import_module(f"{__name__}.{info.name}")
