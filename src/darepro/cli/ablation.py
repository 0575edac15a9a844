"""``darepro ablation``: the protocol ablation's table, figure and report section."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from darepro.errors import ConfigError
from darepro.output_paths import Output, check_outputs
from darepro.outputs import write_files, write_text_atomic


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``ablation`` subcommand."""
    p = sub.add_parser(
        "ablation",
        help="tabulate the protocol ablation (paper vs public-code protocol, switch by switch)",
        description="Read the ablation's episodes (EPISODES/ENV/PLANNER/PROTOCOL/sK/result.json, "
        "as the workflow's ablation target writes them) and write its table (.csv, .md), "
        "its figure (.png, .pdf) and its report section (docs/protocols.md).",
    )
    p.add_argument("--episodes", required=True, type=Path, help="root of the ablation episodes")
    p.add_argument("--envs", required=True, help="environments, comma-separated")
    p.add_argument("--starts", required=True, type=int, help="start locations per run")
    p.add_argument("--out-prefix", required=True, type=Path, help="table path without suffix")
    p.add_argument("--figure", required=True, type=Path, help="figure file (.png)")
    p.add_argument("--report", required=True, type=Path, help="Markdown report section")
    p.add_argument(
        "--allow-missing",
        action="store_true",
        help="report a (protocol, planner) run with an episode missing as 'not run' "
        "instead of failing (a partial ablation)",
    )
    p.add_argument("--bootstrap-samples", type=int, default=10000)
    p.add_argument("--bootstrap-seed", type=int, default=0)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the table, the figure and the report section."""
    import pandas as pd

    from darepro.analysis.ablation import (
        ablation_figure,
        ablation_table,
        report_section,
        table_markdown,
    )

    if args.starts < 1:
        raise ConfigError(f"--starts: {args.starts} is out of range; expected >= 1")
    prefix = args.out_prefix
    check_outputs(
        [
            Output("--out-prefix", prefix.with_suffix(".csv")),
            Output("--out-prefix", prefix.with_suffix(".md")),
            Output("--figure", args.figure),
            *[Output("--figure", args.figure.with_suffix(".pdf"))] * (args.figure.suffix != ".pdf"),
            Output("--report", args.report),
        ]
    )
    envs = [e for e in args.envs.split(",") if e]
    if not envs:
        raise ConfigError(f"--envs: expected at least one environment, got {args.envs!r}")
    table = pd.concat(
        [
            ablation_table(
                args.episodes,
                e,
                args.starts,
                args.bootstrap_samples,
                args.bootstrap_seed,
                allow_missing=args.allow_missing,
            )
            for e in envs
        ],
        ignore_index=True,
    )
    write_files(
        [
            (prefix.with_suffix(".csv"), table.to_csv(index=False).encode("utf-8")),
            (prefix.with_suffix(".md"), table_markdown(table).encode("utf-8")),
        ]
    )
    ablation_figure(table, args.figure)
    rel = os.path.relpath(args.figure, args.report.parent)
    write_text_atomic(args.report, report_section(table, rel))
    return 0
