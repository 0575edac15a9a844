"""What the figure modules share: the method colours, and writing PNG and PDF atomically."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path

from matplotlib.figure import Figure

from darepro.outputs import figure_bytes, write_files

DPI = 150
"""Resolution of the PNG files."""


class _Colours(Mapping[str, str]):
    """Planner colours, read from each planner's spec (``colour``, ``colours``).

    ``COLOURS[name]`` is the planner's colour, ``COLOURS[f"{name}_{gain}"]`` that of its
    variant with that gain estimator (IG with true gain: ``ig_true``), else its colour.
    """

    def __getitem__(self, key: str) -> str:
        from darepro.sim.planners import get_planner, planner_names

        names = planner_names()
        if key in names:
            return get_planner(key).colour
        name, _, variant = key.rpartition("_")
        if name in names:
            spec = get_planner(name)
            return spec.colours.get(variant, spec.colour)
        return get_planner(key).colour  # a module:function reference, or unknown: raises

    def __iter__(self) -> Iterator[str]:
        from darepro.sim.planners import planner_names

        return iter(planner_names())

    def __len__(self) -> int:
        from darepro.sim.planners import planner_names

        return len(planner_names())


COLOURS: Mapping[str, str] = _Colours()
"""One colour per method in every figure, from the planners' specs (IG with true gain:
``ig_true``)."""


def marker(planner: str) -> str:
    """Return the planner's marker in every figure (from its spec)."""
    from darepro.sim.planners import get_planner

    return get_planner(planner).marker


PAPER_COLOUR = "#555555"
"""Grey, for the paper's numbers."""


def save_png_pdf(fig: Figure, out: str | Path) -> list[Path]:
    """Write ``fig`` as ``out`` with suffix ``.png`` and ``.pdf``; return the two paths.

    Both are rendered to memory first, so a failure leaves neither file half-written, and
    file metadata holds no dates, so a redraw gives the same bytes.
    """
    base = Path(out)
    files = [
        (
            base.with_suffix(suffix),
            figure_bytes(fig, base.with_suffix(suffix), dpi=DPI, metadata=meta),
        )
        for suffix, meta in (
            (".png", {"Software": None}),
            (".pdf", {"CreationDate": None, "Producer": None, "Creator": "darepro"}),
        )
    ]
    write_files(files)  # both or neither
    return [p for p, _ in files]
