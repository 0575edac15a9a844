"""``darepro write-config``: save the workflow's effective configuration as YAML."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import yaml

from darepro.config import MAX_NESTING, check_nesting
from darepro.errors import ConfigError
from darepro.output_paths import Output, check_outputs
from darepro.outputs import write_text_atomic


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``write-config`` subcommand."""
    p = sub.add_parser(
        "write-config",
        help="write a configuration given as JSON to a YAML file (used by the workflow)",
        description="Write the workflow configuration (JSON text, as Snakemake holds it after "
        "merging --configfile and --config) to a YAML file that the analysis commands read.",
    )
    p.add_argument("config", help="the configuration as a JSON object")
    p.add_argument("--out", required=True, type=Path, help="YAML file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the file."""
    check_outputs([Output("--out", args.out)])
    try:
        data = json.loads(args.config)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"write-config: the configuration is not valid JSON: {exc}") from None
    except RecursionError:  # nested past the parser's stack
        raise ConfigError(
            f"write-config: the configuration is nested more than {MAX_NESTING} levels deep; "
            "expected a configuration of a few levels"
        ) from None
    check_nesting(data, "write-config: the configuration")
    if not isinstance(data, dict):
        raise ConfigError(f"write-config: expected a JSON object, got {type(data).__name__}")
    write_text_atomic(args.out, yaml.safe_dump(data, sort_keys=True))
    return 0
