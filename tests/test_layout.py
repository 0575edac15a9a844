"""The package's layout: one reader of the protocol section, no import circle.

* The configuration's protocol section (``config.protocol``, its fields, and
  ``sensor.angles``) is read in one module besides ``darepro/config.py``: the rules'
  builder, ``darepro/sim/rules/build.py``. Everything else receives rule objects.
* The import graph of ``darepro`` has no circle: every ``import`` and ``from ... import``
  of a module, at its top, inside a function or under ``TYPE_CHECKING``, is an edge.
"""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

from darepro.config import ProtocolConfig

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "darepro"
PROTOCOL_FIELDS = frozenset(f.name for f in dataclasses.fields(ProtocolConfig))
RULES_BUILDER = "darepro.sim.rules.build"


def _modules() -> dict[str, tuple[Path, bool]]:
    """Every module of the package: dotted name -> (file, whether it is a package)."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    return out


def protocol_reads(tree: ast.AST) -> list[int]:
    """Lines of a module that read the protocol section or ``sensor.angles``.

    ``X.protocol`` (an attribute of that name on anything), ``X.sensor.angles``, and a
    protocol field read off a name bound to ``X.protocol`` (``proto = cfg.protocol``).

    >>> protocol_reads(ast.parse("p = cfg.protocol\\nm = p.mapping\\ncfg.sensor.angles"))
    [1, 2, 3]
    """
    aliases = set()
    for node in ast.walk(tree):
        value = node.value if isinstance(node, ast.Assign) else None
        if isinstance(value, ast.Attribute) and value.attr == "protocol":
            aliases |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    lines = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Attribute):
            continue
        sensor = isinstance(node.value, ast.Attribute) and node.value.attr == "sensor"
        alias = isinstance(node.value, ast.Name) and node.value.id in aliases
        if (
            node.attr == "protocol"
            or (node.attr == "angles" and sensor)
            or (node.attr in PROTOCOL_FIELDS and alias)
        ):
            lines.append(node.lineno)
    for node in ast.walk(tree):  # getattr(config, "protocol")
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id == "getattr"
            and len(node.args) >= 2
            and isinstance(node.args[1], ast.Constant)
            and node.args[1].value == "protocol"
        ):
            lines.append(node.lineno)
    return sorted(set(lines))


def test_the_protocol_section_is_read_in_one_module_besides_the_config():
    readers = {}
    for name, (path, _) in _modules().items():
        if name == "darepro.config":
            continue
        lines = protocol_reads(ast.parse(path.read_text(encoding="utf-8")))
        if lines:
            readers[name] = lines
    assert set(readers) == {RULES_BUILDER}, (
        "only darepro.sim.rules.build reads config.protocol (and sensor.angles); "
        f"give the others rule objects: {readers}"
    )


def test_the_count_finds_the_reads_it_is_meant_to():
    tree = ast.parse("def f(ctx):\n    return ctx.config.protocol.ties == 'public'\n")
    assert protocol_reads(tree) == [2]
    assert protocol_reads(ast.parse("getattr(config, 'protocol')")) == [1]
    assert protocol_reads(ast.parse("x.angles; sensor.angles; cfg.sensor.n_rays")) == []


def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports (anywhere in its source)."""
    modules = _modules()
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, (path, is_package) in modules.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    pkg = name.split(".") if is_package else name.split(".")[:-1]
                    pkg = pkg[: len(pkg) - (node.level - 1)]
                    base = ".".join([*pkg, base] if base else pkg)
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                    for a in node.names
                ]
            else:
                continue
            for t in targets:
                while t and t not in modules:
                    t = t.rpartition(".")[0]
                if t and t != name:
                    graph[name].add(t)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The graph's strongly connected components of more than one module (Tarjan).

    >>> circles({"a": {"b"}, "b": {"a"}, "c": {"a"}})
    [['a', 'b']]
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_package_has_no_import_circle():
    graph = import_graph()
    assert len(graph) > 90 and "darepro.sim.episode" in graph["darepro.sim.setup"]
    assert circles(graph) == []
