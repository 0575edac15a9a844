"""``darepro check``: compare a run with the paper, claim by claim."""

from __future__ import annotations

import argparse
from pathlib import Path

DEFAULT_CONFIG = Path("workflow/config.yaml")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``check`` subcommand."""
    p = sub.add_parser(
        "check",
        help="check a run against the paper's claims (exit 1 if one fails)",
        description="Evaluate every registered claim of the paper on RESULTS_DIR/summary/"
        "episodes.csv, or, where that is absent (a fresh clone), on the published "
        "RESULTS_DIR/tables/episodes.csv (and, for Fig. 4, on the result files it names, or "
        "where they are absent on the published RESULTS_DIR/tables/fig4_peaks.csv), "
        "and print a table of verdicts (PASS, FAIL, DIFFERS: the sign agrees but a size the "
        "paper states is off by a factor of two or more, SKIP); with --out, also write it as "
        "Markdown (the workflow writes RESULTS_DIR/check.md so). Nothing is written without "
        "--out, so checking the committed results leaves a clone's files as they are. A claim "
        "whose experiment or files are not in the run is skipped. Exit status 1 if a claim "
        "fails (unless --exit-zero), 0 otherwise.",
    )
    p.add_argument("results", type=Path, metavar="RESULTS_DIR", help="results directory")
    p.add_argument(
        "--config",
        type=Path,
        help="workflow config YAML (default: RESULTS_DIR/summary/config.yaml, the run's own, "
        f"when it exists, else {DEFAULT_CONFIG})",
    )
    p.add_argument(
        "--claim", action="append", metavar="NAME", help="check only this claim (repeatable)"
    )
    p.add_argument(
        "--out",
        type=Path,
        metavar="FILE.md",
        help="also write the verdicts as Markdown to this file (default: write nothing)",
    )
    p.add_argument(
        "--exit-zero",
        action="store_true",
        help="exit 0 even if a claim fails (the verdict is still printed, and written to --out)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check the claims."""
    from darepro.analysis.claims import (
        CLAIMS,
        check_claims,
        claims_markdown,
        claims_text,
        episode_table,
        load_run,
    )
    from darepro.analysis.experiments import load_analysis_config
    from darepro.analysis.paper import load_paper_values
    from darepro.errors import UnknownNameError
    from darepro.outputs import write_text_atomic

    for name in args.claim or ():
        if name not in CLAIMS:
            raise UnknownNameError("claim", name, CLAIMS)
    if args.out is not None:
        from darepro.output_paths import Output, check_outputs

        check_outputs([Output("--out", args.out)])
    config = args.config
    if config is None:
        own = args.results / "summary" / "config.yaml"
        config = own if own.is_file() else DEFAULT_CONFIG
    paper = load_paper_values()
    run_ = load_run(args.results, load_analysis_config(config), paper)
    results = check_claims(run_, args.claim)
    text = claims_text(results)
    print(text, end="")
    table = episode_table(args.results)
    source = f"episodes `{table}`"
    if table.parent.name == "tables":
        source += " (the published table: this directory holds no summary/ of a run)"
    head = f"# Claim check\n\nRun `{args.results}`, config `{config}`, {source}.\n\n"
    from darepro.analysis.claims import open_questions_markdown, open_questions_text

    print(open_questions_text(run_), end="")
    questions = "\n".join(open_questions_markdown(run_))
    if args.out is not None:
        body = head + claims_markdown(results, paper) + "\n" + questions
        write_text_atomic(args.out, body)
    failed = any(o.status == "fail" for _, o in results)
    return 1 if failed and not args.exit_zero else 0
