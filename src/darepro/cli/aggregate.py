"""``darepro aggregate``: one row per episode result file, the input of every table."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``aggregate`` subcommand."""
    p = sub.add_parser(
        "aggregate",
        help="collect episode result files into one CSV table (one row per episode)",
        description="Read result.json files (or directories searched recursively for them) "
        "and write one CSV row per episode: truth, prediction, planner, gain, lambda_m, c_p, "
        "start, d_T_m, steps, plans, termination, finished, known_interior_fraction, "
        "fallbacks, result. Every file is first validated (darepro.results.validate_result); "
        "one that fails stops the command, naming it. Episodes that did not finish (or "
        "explored less than 99%% of the interior) are listed on stderr.",
    )
    p.add_argument("paths", nargs="+", type=Path, metavar="PATH", help="result files or folders")
    p.add_argument("--out", required=True, help="output CSV file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Aggregate the result files."""
    from darepro.analysis.episodes import (
        episodes_frame,
        find_result_files,
        unfinished,
        write_episodes,
    )
    from darepro.results import ResultError, read_result, validate_result

    check_output_file(args.out)
    files = find_result_files(args.paths)
    for f in files:
        try:
            doc = read_result(f)
        except (OSError, ValueError) as exc:
            raise ResultError(f"{f}: cannot read a result document ({exc})") from None
        validate_result(doc, f)
    frame = episodes_frame(files)
    write_episodes(args.out, frame)
    bad = unfinished(frame)
    if len(bad):
        print(
            f"darepro: warning: {len(bad)} of {len(frame)} episodes did not finish "
            "(termination is not no_reachable_frontier, or less than 99% of the interior "
            "known); tables exclude and flag them:",
            file=sys.stderr,
        )
        for r in bad.itertuples():
            print(
                f"  {r.result}: {r.termination} after {r.steps} steps, "
                f"{r.known_interior_fraction:.1%} of the start's component known",
                file=sys.stderr,
            )
    print(f"{len(frame)} episodes ({len(bad)} unfinished): {args.out}")
    return 0


def check_output_file(path: str) -> None:
    """Refuse an empty ``--out``, a folder, or a place where no file can be created."""
    from darepro.output_paths import Output, check_outputs

    check_outputs([Output("--out", path)])
