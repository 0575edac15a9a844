"""``darepro make-table``: Table I, Table II or the paired comparisons, as CSV, MD and TeX."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

TABLES = ("table1", "table2", "comparisons", "baselines", "fig4_peaks")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``make-table`` subcommand."""
    p = sub.add_parser(
        "make-table",
        help="write Table I, Table II, the paired comparisons or the baselines table "
        "(CSV, Markdown, LaTeX), or Fig. 4's frontier peaks",
        description="Compute a table from an episode table (darepro aggregate) and the "
        "workflow config, beside the paper's numbers, and write PREFIX.csv, PREFIX.md and "
        "PREFIX.tex (fig4_peaks: the peak of each method's mean Fig. 4 frontier curve, read "
        "from the result files the table names, as PREFIX.csv and PREFIX.md).",
    )
    p.add_argument("table", choices=TABLES, help="which table")
    p.add_argument("--episodes", required=True, type=Path, help="episode CSV (darepro aggregate)")
    p.add_argument("--config", required=True, type=Path, help="workflow config YAML")
    p.add_argument(
        "--out-prefix", required=True, type=Path, help="output path without suffix, e.g. t/table1"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compute the table and write its three files."""
    from darepro.analysis.episodes import ResultFileError, read_episodes
    from darepro.analysis.experiments import in_config, load_analysis_config
    from darepro.analysis.paper import load_paper_values
    from darepro.analysis.table_text import (
        baselines_latex,
        baselines_markdown,
        comparisons_latex,
        comparisons_markdown,
        frame_csv,
        table1_latex,
        table1_markdown,
        table2_latex,
        table2_markdown,
    )
    from darepro.analysis.tables import baselines, comparisons, table1, table2
    from darepro.output_paths import Output, check_outputs
    from darepro.outputs import write_files

    prefix = args.out_prefix
    suffixes = (".csv", ".md") if args.table == "fig4_peaks" else (".csv", ".md", ".tex")
    targets = [prefix.parent / (prefix.name + suffix) for suffix in suffixes]
    check_outputs([Output("--out-prefix", t) for t in targets], [args.episodes, args.config])
    cfg = load_analysis_config(args.config)
    frame = in_config(read_episodes(args.episodes), cfg)
    paper = load_paper_values()
    texts: dict[str, str]
    if args.table == "fig4_peaks":
        from darepro.analysis.curves import frontier_peaks, peaks_markdown
        from darepro.analysis.experiments import required

        t = frontier_peaks(frame, cfg)
        found = int(t["runs"].sum() + t["unfinished"].sum())
        texts = {
            ".csv": frame_csv(t),
            ".md": peaks_markdown(t, required(cfg.fig4_env, cfg, "fig4")),
        }
    elif args.table == "comparisons":
        t = comparisons(frame, cfg)
        found = len(t)
        md, tex = comparisons_markdown(t, cfg), comparisons_latex(t, cfg)
    else:
        compute, render = {
            "table1": (table1, (table1_markdown, table1_latex)),
            "table2": (table2, (table2_markdown, table2_latex)),
            "baselines": (baselines, (baselines_markdown, baselines_latex)),
        }[args.table]
        t = compute(frame, cfg, paper)
        found = int(t["found"].sum())
        md, tex = render[0](t, cfg), render[1](t, cfg)
        for r in t[t["flag"] != ""].itertuples():
            print(f"darepro: warning: {args.table} {r.label}: {r.flag}", file=sys.stderr)
    if found == 0:
        raise ResultFileError(
            f"{args.episodes}: no episode matches {args.table} under {args.config}; expected "
            "the runs the config defines"
        )
    if args.table != "fig4_peaks":
        texts = {".csv": frame_csv(t), ".md": md, ".tex": tex}
    files = [(prefix.parent / (prefix.name + s), text.encode("utf-8")) for s, text in texts.items()]
    write_files(files)  # all of them, or none
    for target, _ in files:
        print(target)
    return 0
