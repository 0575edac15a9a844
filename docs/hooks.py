"""The documentation build's own steps: an MkDocs hook and a griffe extension.

* :func:`on_files` (MkDocs hook): the committed figures of ``results/figures/`` appear in the
  site as ``figures/``, so the pages show the figures the workflow wrote
  (``figures/fig3_maps.png``) instead of copies kept in ``docs/`` that would go stale when a
  figure is redrawn.
* :class:`SphinxRoles` (griffe extension, ``mkdocs.yml``: ``extensions:
  [docs/hooks.py:SphinxRoles]``): the docstrings are numpydoc, written with Sphinx's roles
  (``:class:`World```, ``:func:`~darepro.world.load_map```) and literal blocks (a
  paragraph ending in ``::``), which mkdocstrings would print as they stand. Before the
  docstrings are parsed, each role becomes a cross-reference to the object it names
  (resolved from the docstring's scope, as Sphinx resolves it; plain code where the object
  is not in the site) and each literal block a fenced code block (:func:`convert`). The
  sources keep their roles; ``tests/test_docs_site.py`` builds the site and fails on any
  role or ``::`` left in it.
"""

from __future__ import annotations

import ast
import html
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import griffe
from mkdocs.structure.files import File, Files


def on_files(files: Files, config: Any) -> Files:
    """Add every ``results/figures/*.png`` to the site under ``figures/``."""
    root = Path(config["config_file_path"]).parent
    for png in sorted((root / "results" / "figures").glob("*.png")):
        files.append(
            File(
                f"figures/{png.name}",
                str(root / "results"),
                config["site_dir"],
                config["use_directory_urls"],
            )
        )
    return files


ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|data|attr|exc|obj):`(~?)([^`<>]+)`")
"""A Sphinx cross-reference role: ``:class:`~a.b.C```; group 1 the ``~``, group 2 the name."""


def convert(text: str, resolve: Callable[[str], str] = str) -> str:
    r"""Return a docstring with its Sphinx roles and literal blocks in mkdocstrings' Markdown.

    ``resolve`` turns a name as written (``World``, ``Episode.run``) into the identifier of
    the object (``darepro.world.truth.World``). A role becomes an *optional* autorefs
    cross-reference: a link where the object is in the site, its name in code otherwise,
    never a warning. ``~`` shows the last part of the name, as in Sphinx.

    >>> convert(":class:`~a.World`", lambda name: "pkg." + name)
    '<autoref identifier="pkg.a.World" optional><code>World</code></autoref>'
    >>> print(convert("A square::\n\n    (r, c)\n\nafter"))
    A square:
    <BLANKLINE>
    ```text
    (r, c)
    ```
    <BLANKLINE>
    after
    """

    def role(m: re.Match[str]) -> str:
        name = m.group(2).strip().removesuffix("()")
        shown = name.rsplit(".", 1)[-1] if m.group(1) else name
        target = html.escape(resolve(name), quote=True)
        return (
            f'<autoref identifier="{target}" optional><code>{html.escape(shown)}</code></autoref>'
        )

    return ROLE.sub(role, _literal_blocks(text))


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip(" "))


def _literal_blocks(text: str) -> str:
    """Turn reST literal blocks (``para::`` then an indented block) into fenced code."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        j = i + 1
        while j < len(lines) and not lines[j].strip():
            j += 1
        if not line.rstrip().endswith("::") or j >= len(lines):
            out.append(line)
            i += 1
            continue
        base = _indent(line)
        if _indent(lines[j]) <= base:
            out.append(line)
            i += 1
            continue
        block: list[str] = []
        while j < len(lines) and (not lines[j].strip() or _indent(lines[j]) > base):
            block.append(lines[j])
            j += 1
        while block and not block[-1].strip():
            block.pop()
        depth = min(_indent(b) for b in block if b.strip())
        code = [b[depth:] for b in block]
        head = line.rstrip()[:-2].rstrip()
        if head.strip():
            out += [head if head.endswith(":") else head + ":", ""]
        pad = " " * base
        out += [f"{pad}```{_language(code)}", *(pad + c if c else "" for c in code), f"{pad}```"]
        if j < len(lines):
            out.append("")
        i = j
    return "\n".join(out)


def _language(code: list[str]) -> str:
    """``python`` for a block that parses as Python and holds a statement, else ``text``."""
    try:
        tree = ast.parse("\n".join(code))
    except SyntaxError:
        return "text"
    plain = all(isinstance(s, ast.Expr) for s in tree.body)
    return "text" if plain else "python"


class SphinxRoles(griffe.Extension):
    """Griffe extension: convert every docstring of a package with :func:`convert`."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        """Rewrite the docstrings of ``pkg`` and of everything in it, once it is loaded."""
        objects: list[griffe.Object] = []

        def collect(obj: griffe.Object) -> None:
            objects.append(obj)
            for member in obj.members.values():
                if not member.is_alias:
                    collect(member)  # type: ignore[arg-type]

        collect(pkg)
        by_name: dict[str, list[str]] = {}
        for obj in objects:
            by_name.setdefault(obj.name, []).append(obj.path)
        for obj in objects:
            if obj.docstring is not None:
                resolve = _resolver(obj, pkg.name, by_name)
                obj.docstring.value = convert(obj.docstring.value, resolve)


def _resolver(
    obj: griffe.Object, package: str, by_name: dict[str, list[str]]
) -> Callable[[str], str]:
    """Resolve a name as Sphinx would: in the docstring's scope, else a unique short name."""

    def resolve(name: str) -> str:
        head, _, rest = name.partition(".")
        if head == package:
            return name
        try:
            base = obj.resolve(head)
        except griffe.NameResolutionError:
            unique = by_name.get(head, [])
            if len(unique) != 1:
                return name
            base = unique[0]
        return f"{base}.{rest}" if rest else base

    return resolve
