"""The map study's figures: the ratio to NF map by map, and the gain against connectivity.

Both read the study's tables (:mod:`darepro.analysis.study`) and draw with matplotlib's
object API (no global state); every point's horizontal offset is a function of its map's
position in the table, so a redraw gives the same bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from darepro.analysis.plotting import COLOURS, marker, save_png_pdf
from darepro.analysis.study import MEASURES, POOLED, Measure, two_decimals
from darepro.sim.planners import get_planner
from darepro.study import Study

FAMILY_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")
"""One colour per family, in the config's order."""

SCATTER_MEASURES = ("loops_per_100m2", "dead_ends_per_100m2", "interior_area_m2")
"""The measures of the connectivity figure, one column each."""


def _offsets(n: int, width: float = 0.32) -> np.ndarray:
    """Horizontal offsets of ``n`` points, spread evenly over ``[-width, width]``.

    >>> _offsets(3).tolist()
    [-0.32, 0.0, 0.32]
    """
    return np.zeros(1) if n == 1 else np.linspace(-width, width, n)


def ratio_figure(maps: pd.DataFrame, ratios: pd.DataFrame, study: Study) -> Figure:
    """Each planner's per-map d_T ratio to the baseline: one point per map, per family.

    One row of panels per protocol, one panel per family; in a panel one column per
    planner: a point per map (spread sideways in map order), the median as a black bar and
    its bootstrap 95% interval as a black line.
    """
    families = [f.name for f in study.families]
    protocols = list(study.protocols)
    fig = Figure(
        figsize=(2.6 * len(families) + 0.8, 3.0 * len(protocols) + 0.4), layout="constrained"
    )
    axes = np.atleast_2d(fig.subplots(len(protocols), len(families), squeeze=False))
    for i, protocol in enumerate(protocols):
        planners = [p for p in study.planners(protocol) if p != study.baseline]
        for j, family in enumerate(families):
            ax = axes[i, j]
            ax.axhline(1.0, color="#555555", linewidth=0.8, linestyle="--")
            for x, planner in enumerate(planners):
                sel = maps[
                    (maps["family"] == family)
                    & (maps["protocol"] == protocol)
                    & (maps["planner"] == planner)
                ]
                r = sel["ratio_to_baseline"].to_numpy(dtype=np.float64)
                r = r[np.isfinite(r)]
                if r.size:
                    ax.scatter(
                        x + _offsets(r.size),
                        r,
                        s=9,
                        color=COLOURS[planner],
                        marker=marker(planner),
                        alpha=0.6,
                        linewidths=0,
                    )
                row = ratios[
                    (ratios["family"] == family)
                    & (ratios["protocol"] == protocol)
                    & (ratios["planner"] == planner)
                ]
                if len(row) and int(row["maps"].iloc[0]):
                    med = float(row["median_ratio"].iloc[0])
                    lo = float(row["median_ci_low"].iloc[0])
                    hi = float(row["median_ci_high"].iloc[0])
                    ax.hlines(med, x - 0.42, x + 0.42, color="black", linewidth=2.0)
                    ax.vlines(x + 0.45, lo, hi, color="black", linewidth=1.5)
            ax.set_xticks(range(len(planners)))
            base = get_planner(study.baseline).label
            ax.set_xticklabels([f"{get_planner(p).label or p}/{base}" for p in planners])
            ax.set_xlim(-0.6, len(planners) - 0.4)
            ax.grid(True, axis="y", alpha=0.3)
            ax.set_title(f"{family}, {protocol}", fontsize=9)
            if j == 0:
                ax.set_ylabel("d_T ratio to NF, per map")
    fig.suptitle(
        f"Per-map d_T ratio to {get_planner(study.baseline).label} (mean over {study.starts} "
        "starts); bar: median, line: its 95% bootstrap interval",
        fontsize=9,
    )
    return fig


def connectivity_figure(
    maps: pd.DataFrame, info: pd.DataFrame, connectivity: pd.DataFrame, study: Study, planner: str
) -> Figure:
    """``planner``'s gain over NF against connectivity measures, one point per map.

    One row of panels per protocol that runs ``planner``, one column per measure of
    :data:`SCATTER_MEASURES`; colours are families, the legend gives each family's
    Spearman rho.
    """
    protocols = [p for p in study.protocols if planner in study.planners(p)]
    measures = [m for m in MEASURES if m.column in SCATTER_MEASURES]
    fig = Figure(figsize=(4.0 * len(measures), 3.2 * len(protocols) + 0.4), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(protocols), len(measures), squeeze=False))
    sel = maps[maps["planner"] == planner].merge(info, on=["family", "map"], how="left")
    for i, protocol in enumerate(protocols):
        for j, m in enumerate(measures):
            _scatter(
                axes[i, j],
                sel[sel["protocol"] == protocol],
                connectivity,
                study,
                protocol,
                planner,
                m,
            )
            if j == 0:
                axes[i, j].set_ylabel(f"gain of {get_planner(planner).label} over NF\n{protocol}")
    fig.suptitle(
        f"{get_planner(planner).label}'s gain over {get_planner(study.baseline).label} "
        "(1 − d_T ratio, per map) against the map's connectivity; ρ: Spearman",
        fontsize=9,
    )
    return fig


def _scatter(ax, sel, connectivity, study, protocol, planner, m: Measure) -> None:  # type: ignore[no-untyped-def]
    for k, f in enumerate(study.families):
        g = sel[(sel["family"] == f.name)]
        g = g[np.isfinite(g["gain_vs_baseline"].to_numpy(dtype=np.float64))]
        row = connectivity[
            (connectivity["family"] == f.name)
            & (connectivity["protocol"] == protocol)
            & (connectivity["planner"] == planner)
            & (connectivity["measure"] == m.column)
        ]
        rho = float(row["rho"].iloc[0]) if len(row) else float("nan")
        label = f"{f.name}: ρ " + (f"= {two_decimals(rho)}" if np.isfinite(rho) else "undefined")
        ax.scatter(
            g[m.column],
            g["gain_vs_baseline"],
            s=10,
            color=FAMILY_COLOURS[k % len(FAMILY_COLOURS)],
            alpha=0.7,
            linewidths=0,
            label=label,
        )
    pooled = connectivity[
        (connectivity["family"] == POOLED)
        & (connectivity["protocol"] == protocol)
        & (connectivity["planner"] == planner)
        & (connectivity["measure"] == m.column)
    ]
    if len(pooled) and np.isfinite(float(pooled["rho"].iloc[0])):
        ax.plot([], [], " ", label=f"pooled: ρ = {two_decimals(float(pooled['rho'].iloc[0]))}")
    ax.axhline(0.0, color="#555555", linewidth=0.8, linestyle="--")
    ax.set_xlabel(f"{m.title} ({m.unit})", fontsize=8)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")


def write_figures(
    out_dir: str | Path,
    maps: pd.DataFrame,
    info: pd.DataFrame,
    ratios: pd.DataFrame,
    connectivity: pd.DataFrame,
    study: Study,
    planner: str,
) -> list[Path]:
    """Write ``ratios.png/.pdf`` and ``connectivity.png/.pdf`` to ``out_dir``."""
    out = Path(out_dir)
    written = save_png_pdf(ratio_figure(maps, ratios, study), out / "ratios.png")
    written += save_png_pdf(
        connectivity_figure(maps, info, connectivity, study, planner), out / "connectivity.png"
    )
    return written
