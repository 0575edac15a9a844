"""Fig. 4 of the paper: coverage c(d) and total frontier size f(d) against distance d.

The three methods of Table I (NF, DA, IG) in ``fig4.env``, read from the result files the
episode table points to (its ``result`` column, relative to the working directory): per
method the mean curve across start locations as a line and the 10th-90th percentile band
(80% of the runs) shaded, every run interpolated onto one distance grid and holding its
final values after it ends (:mod:`darepro.analysis.curves`). A dashed vertical line marks
each method's mean d_T. Unfinished episodes are left out and counted in the legend. The
paper gives no numbers for this figure.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from numpy.typing import NDArray

from darepro.analysis.curves import Curve, band, distance_grid, method_curves, stack
from darepro.analysis.experiments import AnalysisConfig, Method, required
from darepro.analysis.plotting import COLOURS, save_png_pdf


def draw_fig4(
    grid: NDArray[np.float64], runs: list[tuple[Method, list[Curve], int]], env: str
) -> Figure:
    """Draw Fig. 4: coverage (top) and frontier size (bottom) on ``grid`` (metres)."""
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    cov_ax, fr_ax = fig.subplots(2, 1, sharex=True)
    for m, curves, unfinished in runs:
        if not curves:
            continue
        colour = COLOURS[m.planner]
        label = f"{m.label}, {len(curves)} runs"
        if unfinished:
            label += f" († {unfinished} unfinished left out)"
        for ax, field in ((cov_ax, "coverage_m2"), (fr_ax, "frontier_cells")):
            b = band(stack(grid, curves, field))
            ax.fill_between(grid, b.low, b.high, color=colour, alpha=0.18, linewidth=0)
            ax.plot(grid, b.mean, color=colour, linewidth=1.4, label=label)
            d_T = float(np.mean([c.distance_m[-1] for c in curves]))
            ax.axvline(d_T, color=colour, linestyle="--", linewidth=0.8)
    cov_ax.set_ylabel("coverage c(d) (m²)")
    fr_ax.set_ylabel("frontier size f(d) (cells)")
    fr_ax.set_xlabel("distance travelled d (m)")
    for ax in (cov_ax, fr_ax):
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0.0, float(grid[-1]) if grid.size else 1.0)
    cov_ax.legend(fontsize=8, loc="lower right")
    cov_ax.set_title(
        f"Fig. 4: {env}, mean (line) and 10th-90th percentile (band) across starts; "
        "dashed: mean d_T",
        fontsize=9,
    )
    return fig


def fig4(frame: pd.DataFrame, cfg: AnalysisConfig, out: str | Path) -> list[Path]:
    """Read the Fig. 4 runs' curves and write the figure as PNG and PDF."""
    env = required(cfg.fig4_env, cfg, "fig4")
    runs = method_curves(frame, cfg)
    grid = distance_grid([c for _, curves, _ in runs for c in curves])
    return save_png_pdf(draw_fig4(grid, runs, env), out)
