"""``darepro user-report``: table, curves and REPORT section of a user's own experiment."""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from darepro.config import safe_load_text
from darepro.errors import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``user-report`` subcommand."""
    p = sub.add_parser(
        "user-report",
        help="tables, curves and report of a user experiment (workflow/rules/user.smk)",
        description=(
            "Read the episodes of a user experiment (EPISODES/MAP/LABEL/sK/result.json) and "
            "write table.csv, table.md (d_T, ratio and paired difference to the baseline "
            "with bootstrap interval and Wilcoxon p), curves_MAP.png (Fig. 4 style) and "
            "REPORT.md to OUT."
        ),
    )
    p.add_argument(
        "--config",
        required=True,
        type=Path,
        help="the workflow's effective config (YAML) holding user_experiment and stats",
    )
    p.add_argument("--episodes", required=True, type=Path, help="the experiment's episodes/")
    p.add_argument("--out", required=True, type=Path, help="folder to write into")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the outputs."""
    from darepro.analysis.user_experiment import user_experiment, write_user_outputs
    from darepro.output_paths import Output, check_outputs

    check_outputs([Output("--out", args.out, "dir")], [args.config])
    try:
        doc = safe_load_text(args.config.read_text(encoding="utf-8"), str(args.config))
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{args.config}: cannot read the config: {exc}") from None
    if not isinstance(doc, dict) or "user_experiment" not in doc:
        raise ConfigError(f"{args.config}: no user_experiment section")
    exp = user_experiment(doc["user_experiment"], doc.get("stats") or {})
    for path in write_user_outputs(args.episodes, args.out, exp):
        print(path)
    return 0
