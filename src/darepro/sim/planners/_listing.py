"""What ``darepro planners`` prints, without importing the built-in planners' kernels.

A built-in planner module imports its numba kernels (and SciPy) when it is imported, about
a second before the first line could be printed. Its :class:`~darepro.sim.planners.PlannerSpec`
is written in its source, though, as the literal arguments of its ``register_planner``
call: this module reads them from the source (:mod:`ast`), without running it. It reads
the name, the label, the function's docstring (first line), the parameter dataclass's
fields and defaults (through module constants, a base class, and ``from darepro.X import
...`` of another module of the package, read the same way) and ``uses_predictions``
(a literal, or a function of the parameters: its docstring's first line).

Whatever it cannot read that way (a value computed by a call, a name it cannot follow) it
does not guess: that module is imported and its registered spec is used. A module already
imported, a ``module:function`` reference and an entry point (whose module is imported to
register it) are described from their registered spec. ``tests/test_planner_listing.py``
checks that both routes describe every built-in planner alike.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import importlib.util
import inspect
import pkgutil
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

PACKAGE = "darepro.sim.planners"


@dataclass(frozen=True)
class PlannerInfo:
    """One line of ``darepro planners``.

    Parameters
    ----------
    name : str
    label : str
        The name in tables and legends.
    summary : str
        First line of the planner function's docstring.
    params : tuple of (str, object)
        Parameter names and defaults, in the dataclass's field order.
    predictions : str
        ``yes``, ``no``, or, when it depends on the parameters, the first line of the
        docstring of the spec's ``uses_predictions`` function.

    """

    name: str
    label: str
    summary: str
    params: tuple[tuple[str, Any], ...]
    predictions: str


class _Unreadable(Exception):
    """The source says something this reader does not evaluate."""


def info_of_spec(spec: Any) -> PlannerInfo:
    """Describe a registered :class:`~darepro.sim.planners.PlannerSpec`."""
    params: tuple[tuple[str, Any], ...] = ()
    if spec.params_type is not None:
        params = tuple((f.name, f.default) for f in dataclasses.fields(spec.params_type))
    return PlannerInfo(spec.name, spec.label, spec.summary, params, _predictions(spec))


def _predictions(spec: Any) -> str:
    uses: bool | Callable[..., bool] = spec.uses_predictions
    if callable(uses):
        return _first_line(inspect.getdoc(uses)) or "depends on the parameters"
    return "yes" if uses else "no"


def _first_line(doc: str | None) -> str:
    return doc.splitlines()[0] if doc else ""


def builtin_modules(path: list[str], shared: frozenset[str]) -> list[str]:
    """Return the names of the package's planner modules (not ``_*``, not ``shared``)."""
    return sorted(
        info.name
        for info in pkgutil.iter_modules(path)
        if not info.name.startswith("_") and info.name not in shared
    )


def builtin_infos(
    path: list[str], shared: frozenset[str], registry: Mapping[str, Any]
) -> list[PlannerInfo]:
    """Describe every built-in planner, from its source where it is readable.

    ``registry``: the planner registry (name to spec), which a module imported here fills.
    """
    out = []
    for name in builtin_modules(path, shared):
        module = f"{PACKAGE}.{name}"
        if module not in sys.modules:
            try:
                out += _Module.of(module).planners()
                continue
            except _Unreadable:
                pass
        mod = importlib.import_module(module)
        out += [info_of_spec(s) for s in registry.values() if s.fn.__module__ == mod.__name__]
    return out


class _Module:
    """One built-in planner module's source, read but not run."""

    def __init__(self, name: str) -> None:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            raise _Unreadable(name)
        self.name = name
        self.tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))
        self.defs: dict[str, ast.AST] = {}
        self.imported: dict[str, tuple[str, str]] = {}
        for node in self.tree.body:
            if isinstance(node, ast.FunctionDef | ast.ClassDef):
                self.defs[node.name] = node
            elif isinstance(node, ast.Assign):
                for t in node.targets:
                    if isinstance(t, ast.Name):
                        self.defs[t.id] = node.value
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                if node.value is not None:
                    self.defs[node.target.id] = node.value
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                for alias in node.names:
                    self.imported[alias.asname or alias.name] = (node.module, alias.name)

    @staticmethod
    @cache
    def of(name: str) -> _Module:
        return _Module(name)

    def lookup(self, name: str) -> tuple[_Module, ast.AST]:
        """Return the module and node that define ``name`` (following imports from darepro)."""
        if name in self.defs:
            return self, self.defs[name]
        if name in self.imported:
            module, attr = self.imported[name]
            if module.startswith("darepro."):
                return _Module.of(module).lookup(attr)
        raise _Unreadable(f"{self.name}.{name}")

    def value(self, node: ast.AST) -> Any:
        """Evaluate a literal, or a name bound to one in this or another built-in module."""
        try:
            return ast.literal_eval(node)
        except (ValueError, TypeError, SyntaxError):
            pass
        if isinstance(node, ast.Name):
            module, target = self.lookup(node.id)
            if isinstance(target, ast.FunctionDef | ast.ClassDef):
                raise _Unreadable(node.id)
            return module.value(target)
        raise _Unreadable(ast.dump(node)[:80])

    def planners(self) -> list[PlannerInfo]:
        out = []
        for node in self.tree.body:
            if not isinstance(node, ast.FunctionDef):
                continue
            for deco in node.decorator_list:
                if (
                    isinstance(deco, ast.Call)
                    and isinstance(deco.func, ast.Name)
                    and deco.func.id == "register_planner"
                ):
                    out.append(self._planner(node, deco))
        return out

    def _planner(self, fn: ast.FunctionDef, call: ast.Call) -> PlannerInfo:
        if not call.args or len(call.args) > 2:
            raise _Unreadable(fn.name)
        name = self.value(call.args[0])
        kw = {k.arg: k.value for k in call.keywords}
        if None in kw:
            raise _Unreadable(fn.name)  # **kwargs
        params_node = call.args[1] if len(call.args) == 2 else kw.get("params")
        params: tuple[tuple[str, Any], ...] = ()
        if params_node is not None and not (
            isinstance(params_node, ast.Constant) and params_node.value is None
        ):
            if not isinstance(params_node, ast.Name):
                raise _Unreadable(fn.name)
            module, cls = self.lookup(params_node.id)
            if not isinstance(cls, ast.ClassDef):
                raise _Unreadable(params_node.id)
            params = tuple(module._fields(cls).items())
        label = self.value(kw["label"]) if "label" in kw else ""
        label = label or str(name).upper()
        predictions = "yes"
        if "uses_predictions" in kw:
            node = kw["uses_predictions"]
            if isinstance(node, ast.Name):
                module, target = self.lookup(node.id)
                if isinstance(target, ast.FunctionDef):
                    doc = _first_line(ast.get_docstring(target))
                    predictions = doc or "depends on the parameters"
                else:
                    predictions = "yes" if module.value(target) else "no"
            else:
                predictions = "yes" if self.value(node) else "no"
        summary = _first_line(ast.get_docstring(fn))
        return PlannerInfo(str(name), str(label), summary, params, predictions)

    def _fields(self, cls: ast.ClassDef) -> dict[str, Any]:
        """Return the dataclass fields of ``cls`` and their defaults, base classes first."""
        fields: dict[str, Any] = {}
        for base in cls.bases:
            if not isinstance(base, ast.Name):
                raise _Unreadable(cls.name)
            module, node = self.lookup(base.id)
            if not isinstance(node, ast.ClassDef):
                raise _Unreadable(base.id)
            fields.update(module._fields(node))
        for stmt in cls.body:
            if not isinstance(stmt, ast.AnnAssign) or not isinstance(stmt.target, ast.Name):
                continue
            if stmt.value is None:
                raise _Unreadable(f"{cls.name}.{stmt.target.id}: no default")
            fields[stmt.target.id] = self._default(stmt.value)
        return fields

    def _default(self, node: ast.AST) -> Any:
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id == "field"
        ):
            for k in node.keywords:
                if k.arg == "default":
                    return self.value(k.value)
            raise _Unreadable("field() without default")
        return self.value(node)
