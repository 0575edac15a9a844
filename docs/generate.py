"""Write the documentation pages made from the code: ``.venv/bin/python docs/generate.py``.

* ``docs/configuration.md``: the configuration reference
  (:func:`darepro.config_reference.configuration_page`);
* the table of switches in ``docs/protocols.md``, between its ``switches`` markers
  (:func:`darepro.sim.rules.registry.switch_table`).

``tests/test_docs_generated.py`` fails while a page differs from what this writes;
``--check`` does the same here (exit status 1).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from darepro.config_reference import configuration_page
from darepro.sim.rules.registry import switch_table

DOCS = Path(__file__).resolve().parent
BEGIN = "<!-- switches: made by docs/generate.py from darepro.sim.rules.registry -->"
END = "<!-- end of switches -->"


def pages() -> dict[Path, str]:
    """Return every generated page's path and its text."""
    protocols = DOCS / "protocols.md"
    text = protocols.read_text(encoding="utf-8")
    block = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.S)
    if not block.search(text):
        raise SystemExit(f"{protocols}: no {BEGIN} ... {END} block")
    table = f"{BEGIN}\n{switch_table()}\n{END}"
    return {
        DOCS / "configuration.md": configuration_page(),
        protocols: block.sub(lambda _: table, text),
    }


def main() -> int:
    """Write the stale pages (or, with ``--check``, name them and exit 1)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only say which pages are stale")
    args = ap.parse_args()
    stale = []
    for path, text in pages().items():
        old = path.read_text(encoding="utf-8") if path.exists() else ""
        if old != text:
            stale.append(path)
            if not args.check:
                path.write_text(text, encoding="utf-8")
    for path in stale:
        print(f"{'stale' if args.check else 'wrote'}: {path.relative_to(DOCS.parent)}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
