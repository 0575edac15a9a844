"""The documentation site as built: the API pages show no raw Sphinx role or ``::``.

The docstrings are numpydoc with Sphinx roles (``:class:`World```) and literal blocks
(``para::``); the build converts them (``docs/hooks.py``, a griffe extension). The site is
built here as CI builds it, and every page's text outside code is searched.
"""

from __future__ import annotations

import html
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

RAW = re.compile(r":(?:class|func|meth|mod|data|attr|exc|obj):|\S::(?=\s|$)")
"""What must never show in the text of a page: a role's name, a literal block's ``::``."""


def _hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def raw_roles(page: str) -> list[str]:
    """Return the raw roles in a page's text: code, scripts and tags left out."""
    text = re.sub(r"<(pre|code|script|style)\b.*?</\1>", " ", page, flags=re.DOTALL)
    text = html.unescape(re.sub(r"<[^>]+>", " ", text))
    return [text[max(m.start() - 30, 0) : m.end() + 30] for m in RAW.finditer(text)]


def test_the_check_finds_a_raw_role_and_a_literal_block_marker():
    assert raw_roles("<p>see :class:<code>World</code></p>")
    assert raw_roles("<p>the closed square::</p>")
    assert not raw_roles("<p>fine</p><pre><code>a::b :func:</code></pre><code>x::</code>")


def test_convert_makes_roles_cross_references_and_literal_blocks_code():
    convert = _hooks().convert
    text = "Use :func:`~darepro.world.load_map` on :class:`World`::\n\n    w = load(x)\n\nThen."
    out = convert(text, lambda name: "pkg." + name)
    assert ":func:" not in out and "::" not in out
    assert '<autoref identifier="pkg.darepro.world.load_map" optional><code>load_map</code>' in out
    assert '<autoref identifier="pkg.World" optional><code>World</code></autoref>' in out
    assert "```python\nw = load(x)\n```" in out and out.endswith("\n\nThen.")
    # a paragraph ending in "::" followed by text, not an indented block, stays as it is
    assert convert("a::\nb") == "a::\nb"


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    run = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=dict(os.environ, NO_MKDOCS_2_WARNING="1"),
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return out


def test_the_built_api_pages_have_no_raw_roles(site):
    pages = sorted((site / "api").rglob("*.html"))
    assert len(pages) >= 6
    found = {str(p.relative_to(site)): raw_roles(p.read_text(encoding="utf-8")) for p in pages}
    assert not {k: v for k, v in found.items() if v}
    # the roles became links: the world page links to World from the functions that name it
    world = (site / "api" / "world" / "index.html").read_text(encoding="utf-8")
    assert 'href="#darepro.world.truth.World"' in world
    # and the planners' literal block is a highlighted Python block
    planners = (site / "api" / "planners" / "index.html").read_text(encoding="utf-8")
    assert '<span class="nd">@register_planner</span>' in planners


def test_no_page_of_the_site_has_raw_roles(site):
    bad = {}
    for page in site.rglob("*.html"):
        found = raw_roles(page.read_text(encoding="utf-8"))
        if found:
            bad[str(page.relative_to(site))] = found
    assert not bad


def test_the_hooks_doctests_pass():
    import doctest

    result = doctest.testmod(_hooks())
    assert result.attempted >= 2 and result.failed == 0
