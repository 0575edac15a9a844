"""A user's own experiment: their maps and planners through the paper's statistics.

The section ``user_experiment`` of a Snakemake config file (``--configfile my.yaml``;
schema ``workflow/schemas/user.schema.yaml``, rules ``workflow/rules/user.smk``) names the
maps (any format :func:`darepro.world.load_map` reads), the planners (registered names,
each under a label, with parameters), the number of start locations, the baseline label
and episode settings. Its episodes live under ``RESULTS/user/NAME/episodes/MAP/LABEL/sK``;
this module turns them into

* a table, per map and planner: d_T mean (sample std) over the finished episodes, the
  ratio to the baseline, and the paired difference to the baseline start by start, with
  the bootstrap interval and the Wilcoxon p-value of :mod:`darepro.analysis.stats`;
* Fig. 4-style curves per map: coverage and frontier size against distance travelled,
  mean and 10th-90th percentile band per planner;
* a REPORT section (Markdown) with both.
"""

from __future__ import annotations

import json
import math
import shlex
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from darepro.analysis.curves import band, distance_grid, read_curves, stack
from darepro.analysis.episodes import episodes_frame, find_result_files
from darepro.analysis.stats import compare, paired_differences, summarise
from darepro.analysis.table_text import (
    few_starts_note,
    interval,
    markdown,
    mean_std,
    num,
    p_value,
)
from darepro.errors import ConfigError
from darepro.outputs import figure_bytes, write_bytes_atomic, write_text_atomic

COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2"]


@dataclass(frozen=True)
class UserExperiment:
    """The parts of a ``user_experiment`` section the analysis needs."""

    name: str
    maps: tuple[str, ...]
    labels: tuple[str, ...]
    baseline: str
    starts: int
    bootstrap_samples: int
    bootstrap_seed: int


def user_experiment(section: Mapping[str, Any], stats: Mapping[str, Any]) -> UserExperiment:
    """Read a (schema-validated) ``user_experiment`` section and the config's ``stats``.

    Raises
    ------
    ConfigError
        For a missing key or a baseline that is not one of the planner labels.

    """
    try:
        labels = tuple(str(k) for k in section["planners"])
        baseline = str(section.get("baseline", labels[0]))
        exp = UserExperiment(
            name=str(section["name"]),
            maps=tuple(str(k) for k in section["maps"]),
            labels=labels,
            baseline=baseline,
            starts=int(section["starts"]),
            bootstrap_samples=int(stats["bootstrap_samples"]),
            bootstrap_seed=int(stats["bootstrap_seed"]),
        )
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise ConfigError(f"user_experiment: missing or malformed entry ({exc!r})") from None
    if baseline not in labels:
        raise ConfigError(
            f"user_experiment.baseline: {baseline!r} is not a planner label; expected one of "
            f"{', '.join(labels)}"
        )
    return exp


def read_user_episodes(episodes_dir: str | Path) -> pd.DataFrame:
    """Read every result under ``episodes_dir`` (``MAP/LABEL/sK/result.json``).

    Returns the episode table of :func:`darepro.analysis.episodes.episodes_frame` with the
    columns ``map`` and ``label`` added from each result's path.
    """
    frame = episodes_frame(find_result_files([episodes_dir]))
    parts = [Path(r).parts for r in frame["result"]]
    frame["map"] = [p[-4] for p in parts]
    frame["label"] = [p[-3] for p in parts]
    return frame


def user_table(frame: pd.DataFrame, exp: UserExperiment) -> pd.DataFrame:
    """One row per (map, planner label): d_T, ratio and paired difference to the baseline."""
    rows = []
    for m in exp.maps:
        ref = frame[(frame["map"] == m) & (frame["label"] == exp.baseline)]
        ref_s = summarise(ref, exp.starts)
        ref_done = ref[ref["finished"].astype(bool)]
        for label in exp.labels:
            sel = frame[(frame["map"] == m) & (frame["label"] == label)]
            s = summarise(sel, exp.starts)
            row: dict[str, Any] = {
                "map": m,
                "planner": label,
                **s.columns("d_T_mean_m", "d_T_std_m"),
            }
            row["ratio_to_baseline"] = (
                s.mean / ref_s.mean if ref_s.mean and math.isfinite(ref_s.mean) else math.nan
            )
            if label != exp.baseline and len(sel) and len(ref):
                diffs = paired_differences(sel[sel["finished"].astype(bool)], ref_done)
                c = compare(diffs.to_numpy(), exp.bootstrap_samples, exp.bootstrap_seed)
                row.update(
                    delta_n=c.n,
                    delta_mean_m=c.mean,
                    delta_std_m=c.std,
                    delta_ci_low_m=c.ci_low,
                    delta_ci_high_m=c.ci_high,
                    wilcoxon_p=c.p,
                    note="; ".join(n for n in (s.flag, c.note) if n),
                )
            else:
                row.update(
                    delta_n=0,
                    delta_mean_m=math.nan,
                    delta_std_m=math.nan,
                    delta_ci_low_m=math.nan,
                    delta_ci_high_m=math.nan,
                    wilcoxon_p=math.nan,
                    note=s.flag,
                )
            rows.append(row)
    return pd.DataFrame(rows)


def user_table_markdown(t: pd.DataFrame, exp: UserExperiment) -> str:
    """Return the table as Markdown, with a caption naming the baseline and the statistics."""
    headers = [
        "map",
        "planner",
        "n",
        "d_T (m), mean (std)",
        f"ratio to {exp.baseline}",
        f"Δ to {exp.baseline} (m), mean (std)",
        "95% CI of Δ",
        "Wilcoxon p",
        "note",
    ]
    body = []
    for r in t.itertuples():
        body.append(
            [
                str(r.map),
                str(r.planner),
                f"{r.n}/{r.expected}",
                mean_std(r.d_T_mean_m, r.d_T_std_m),
                num(r.ratio_to_baseline, 3),
                mean_std(r.delta_mean_m, r.delta_std_m),
                interval(r.delta_ci_low_m, r.delta_ci_high_m, r.delta_n),
                p_value(r.wilcoxon_p),
                str(r.note),
            ]
        )
    caption = (
        f"d_T over the finished episodes of {exp.starts} start locations per map; Δ is "
        f"d_T(planner) − d_T({exp.baseline}) per start location (paired), with a bootstrap "
        f"95% interval ({exp.bootstrap_samples} resamples of the starts, seed "
        f"{exp.bootstrap_seed}) and a two-sided Wilcoxon signed-rank p-value."
    )
    few = few_starts_note(list(zip(t["delta_n"], t["delta_ci_low_m"], strict=True)))
    caption += f"\n\n{few}" if few else ""
    return markdown(headers, body, text=2) + "\n\n" + caption + "\n"


def draw_curves(frame: pd.DataFrame, exp: UserExperiment, map_name: str) -> Figure:
    """Fig. 4-style curves of one map: coverage and frontier size against distance."""
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    cov_ax, fr_ax = fig.subplots(2, 1, sharex=True)
    runs = []
    for label in exp.labels:
        rows = frame[(frame["map"] == map_name) & (frame["label"] == label)]
        done = rows[rows["finished"].astype(bool)]
        runs.append((label, read_curves(done), len(rows) - len(done)))
    grid = distance_grid([c for _, curves, _ in runs for c in curves])
    for k, (label, curves, unfinished) in enumerate(runs):
        if not curves:
            continue
        colour = COLOURS[k % len(COLOURS)]
        text = f"{label}, {len(curves)} runs" + (
            f" († {unfinished} unfinished left out)" if unfinished else ""
        )
        for ax, field in ((cov_ax, "coverage_m2"), (fr_ax, "frontier_cells")):
            b = band(stack(grid, curves, field))
            ax.fill_between(grid, b.low, b.high, color=colour, alpha=0.18, linewidth=0)
            ax.plot(grid, b.mean, color=colour, linewidth=1.4, label=text)
            ax.axvline(
                float(np.mean([c.distance_m[-1] for c in curves])),
                color=colour,
                linestyle="--",
                linewidth=0.8,
            )
    cov_ax.set_ylabel("coverage c(d) (m²)")
    fr_ax.set_ylabel("frontier size f(d) (cells)")
    fr_ax.set_xlabel("distance travelled d (m)")
    for ax in (cov_ax, fr_ax):
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0.0, float(grid[-1]) if grid.size and grid[-1] > 0 else 1.0)
    cov_ax.legend(fontsize=8, loc="lower right")
    cov_ax.set_title(
        f"{exp.name}: {map_name}, mean (line) and 10th-90th percentile (band) across "
        "starts; dashed: mean d_T",
        fontsize=9,
    )
    return fig


def write_user_outputs(
    episodes_dir: str | Path, out_dir: str | Path, exp: UserExperiment
) -> list[Path]:
    """Write ``table.csv``, ``table.md``, ``curves_MAP.png`` and ``REPORT.md`` to ``out_dir``."""
    frame = read_user_episodes(episodes_dir)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = user_table(frame, exp)
    md = user_table_markdown(t, exp)
    write_text_atomic(out / "table.csv", t.to_csv(index=False, lineterminator="\n"))
    write_text_atomic(out / "table.md", md)
    written = [out / "table.csv", out / "table.md"]
    figures = []
    for m in exp.maps:
        target = out / f"curves_{m}.png"
        fig = draw_curves(frame, exp, m)
        write_bytes_atomic(target, figure_bytes(fig, target, dpi=150, metadata={"Software": None}))
        figures.append(target)
    report = [
        f"## User experiment: {exp.name}",
        "",
        f"{len(exp.maps)} map(s) ({', '.join(exp.maps)}), planners "
        f"{', '.join(exp.labels)} (baseline {exp.baseline}), {exp.starts} start locations "
        f"each; {len(frame)} episodes.",
        "",
        md,
    ]
    for m, f in zip(exp.maps, figures, strict=True):
        report += [f"![{exp.name}: coverage and frontier size on {m}]({f.name})", ""]
    write_text_atomic(out / "REPORT.md", "\n".join(report))
    return [*written, *figures, out / "REPORT.md"]


# Command-line arguments of the workflow's rules (workflow/rules/user.smk).


def import_map_args(entry: Mapping[str, Any]) -> str:
    """Return the ``darepro import-map`` options of one ``maps`` entry.

    Each option is one shell word (quoted where needed), as the rule's shell line takes it.

    >>> import_map_args({"path": "p.png", "resolution": 0.05, "origin": [-1, 2, 0]})
    '--resolution=0.05 --origin=-1,2,0'
    """
    args = []
    if "resolution" in entry:
        args.append(f"--resolution={entry['resolution']}")
    if "origin" in entry:
        args.append("--origin=" + ",".join(str(v) for v in entry["origin"]))
    if "unknown" in entry:
        args.append(f"--unknown={entry['unknown']}")
    if "min_obstacle_m2" in entry:
        args.append(f"--min-obstacle={entry['min_obstacle_m2']}")
    if "close_gaps_m" in entry:
        args.append(f"--close-gaps={entry['close_gaps_m']}")
    if entry.get("force_close_gaps"):
        args.append("--force-close-gaps")
    if "interior_at" in entry:
        args.append("--interior-at=" + ",".join(str(v) for v in entry["interior_at"]))
    return " ".join(shlex.quote(a) for a in args)


def _scalar(v: Any) -> str:
    return v if isinstance(v, str) else json.dumps(v)


def episode_args(section: Mapping[str, Any], map_name: str, label: str, out_dir: str) -> str:
    """Return the ``darepro episode`` arguments (but ``--map``) of one (map, label) job.

    >>> sec = {"planners": {"ig2": {"name": "ig", "params": {"lambda_m": 2.0}}}, "starts": 2}
    >>> episode_args(sec, "maze", "ig2", "R")  # doctest: +NORMALIZE_WHITESPACE
    '--planner ig --start 0,1 --seed 0 --set=planner.params.lambda_m=2.0 --tag truth=maze
     --tag label=ig2 --tag start={start} --out R/maze/ig2/s{start}'
    """
    p = section["planners"][label]
    args = [f"--planner {shlex.quote(p['name'])}"]
    args.append(f"--start {','.join(map(str, range(section['starts'])))}")
    args.append(f"--seed {section.get('seed', 0)}")
    args += [shlex.quote(f"--set={item}") for item in episode_sets(section, label)]
    args += [f"--tag truth={map_name}", f"--tag label={label}", "--tag start={start}"]
    args.append(f"--out {shlex.quote(out_dir)}/{map_name}/{label}/s{{start}}")
    return " ".join(args)


def episode_sets(section: Mapping[str, Any], label: str) -> list[str]:
    """Return the ``KEY=VALUE`` settings (``--set``) of planner ``label``'s episodes.

    The planner's parameters as ``planner.params.*``, then the section's ``settings``.

    >>> episode_sets({"planners": {"a": {"name": "ig", "params": {"lambda_m": 2}}},
    ...               "settings": {"max_steps": 10}}, "a")
    ['planner.params.lambda_m=2', 'max_steps=10']
    """
    p = section["planners"][label]
    sets = {f"planner.params.{k}": v for k, v in (p.get("params") or {}).items()}
    sets.update(section.get("settings") or {})
    return [f"{k}={_scalar(v)}" for k, v in sets.items()]


def result_paths(section: Mapping[str, Any], episodes_dir: str) -> list[str]:
    """Return every episode's ``result.json`` path of the experiment."""
    return [
        f"{episodes_dir}/{m}/{label}/s{k}/result.json"
        for m in section["maps"]
        for label in section["planners"]
        for k in range(section["starts"])
    ]
