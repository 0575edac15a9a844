"""What the figure modules share: the method colours, and writing PNG and PDF atomically."""

from __future__ import annotations

import io
from pathlib import Path

from matplotlib.figure import Figure

from darepro.world.mapfile import write_bytes_atomic

DPI = 150
"""Resolution of the PNG files."""
COLOURS = {"nf": "#4c72b0", "da": "#55a868", "ig": "#c44e52", "ig_true": "#8172b2"}
"""One colour per method in every figure (IG with true gain: ``ig_true``)."""
PAPER_COLOUR = "#555555"
"""Grey, for the paper's numbers."""


def save_png_pdf(fig: Figure, out: str | Path) -> list[Path]:
    """Write ``fig`` as ``out`` with suffix ``.png`` and ``.pdf``; return the two paths.

    Both are rendered to memory first, so a failure leaves neither file half-written, and
    file metadata holds no dates, so a redraw gives the same bytes.
    """
    base = Path(out)
    data = {}
    for suffix, meta in (
        (".png", {"Software": None}),
        (".pdf", {"CreationDate": None, "Producer": None, "Creator": "darepro"}),
    ):
        buf = io.BytesIO()
        fig.savefig(buf, format=suffix[1:], dpi=DPI, metadata=meta)
        data[base.with_suffix(suffix)] = buf.getvalue()
    for path, content in data.items():
        write_bytes_atomic(path, content)
    return list(data)
