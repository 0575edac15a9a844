"""``darepro report``: REPORT.md, every table and figure beside the paper's, and the claims."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``report`` subcommand."""
    p = sub.add_parser(
        "report",
        help="write the Markdown report of a results directory",
        description="Assemble RESULTS/summary/episodes.csv, RESULTS/tables/*.md and "
        "RESULTS/figures/fig<N>_*.png into one Markdown report with the paper's numbers, "
        "ratios to NF, bootstrap intervals, p-values, the claim table and the unfinished "
        "episodes.",
    )
    p.add_argument("--results", required=True, type=Path, help="results directory")
    p.add_argument("--config", required=True, type=Path, help="workflow config YAML")
    p.add_argument("--out", required=True, type=Path, help="output Markdown file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the report."""
    from darepro.analysis.claims import load_run
    from darepro.analysis.episodes import run_episodes
    from darepro.analysis.experiments import load_analysis_config
    from darepro.analysis.paper import load_paper_values
    from darepro.analysis.report import build_report
    from darepro.output_paths import Output, check_outputs
    from darepro.outputs import write_text_atomic

    check_outputs([Output("--out", args.out)], [args.config])
    cfg = load_analysis_config(args.config)
    run_ = load_run(args.results, cfg, load_paper_values())
    everything = run_episodes(args.results)
    write_text_atomic(args.out, build_report(args.results, run_, everything, args.out))
    print(args.out)
    return 0
