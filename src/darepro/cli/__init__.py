"""The ``darepro`` command line: one subcommand per pipeline stage.

Each subcommand lives in its own module with a ``register(subparsers)`` function; a bad
input ends with a one-line ``darepro: error: ...`` message and exit status 2, and nothing
half-written is left behind.

Subcommand modules are imported lazily: :data:`COMMANDS` names each one by its module
path, and only the module of the command being run is imported (``darepro --help`` and
``darepro --version`` import none), so that a quick command does not wait for NumPy,
numba, Rerun or the simulator. ``benchmarks/bench_cli_imports.py`` measures it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
from collections.abc import Sequence
from typing import NoReturn

from darepro import __version__
from darepro.errors import (
    DareproError,
    memory_failure,
    too_little_memory,
    traceback_wanted,
)

COMMANDS: list[tuple[str, str, str]] = [
    # (subcommand, module with register(subparsers) and run(args), one-line help)
    ("episode", "darepro.cli.episode", "run one exploration episode"),
    ("planners", "darepro.cli.planners", "list the registered planners and their parameters"),
    (
        "make-map",
        "darepro.cli.make_map",
        "generate an environment (office, cave, maze) and its start locations",
    ),
    (
        "map-info",
        "darepro.cli.map_info",
        "print a map's bounding box, interior, free area, loops, dead ends, passages and pockets",
    ),
    (
        "import-map",
        "darepro.cli.import_map",
        "convert an occupancy image (map_server .yaml, .pgm, .png) to a segment CSV",
    ),
    (
        "export-map",
        "darepro.cli.export_map",
        "write a segment map as a map_server YAML with its PGM/PNG image",
    ),
    (
        "show-map",
        "darepro.cli.show_map",
        "draw a map (any format) as the simulator sees it, to a PNG",
    ),
    (
        "make-clutter",
        "darepro.cli.make_clutter",
        "write a cluttered copy of a map for one start location and role",
    ),
    (
        "fig-maps",
        "darepro.cli.fig_maps",
        "draw Fig. 3: the maps, their starts, a scan and the local window",
    ),
    ("view", "darepro.cli.view", "open an episode recording (.rrd) in the Rerun viewer"),
    (
        "snapshot",
        "darepro.cli.snapshot",
        "save the distance-advantage state at one planning step of an episode (Fig. 2)",
    ),
    (
        "write-config",
        "darepro.cli.write_config",
        "write a configuration given as JSON to a YAML file (used by the workflow)",
    ),
    (
        "aggregate",
        "darepro.cli.aggregate",
        "collect episode result files into one CSV table (one row per episode)",
    ),
    (
        "make-table",
        "darepro.cli.make_table",
        "write Table I, Table II, the paired comparisons or the baselines table (CSV, Markdown, "
        "LaTeX), or Fig. 4's frontier peaks",
    ),
    (
        "make-figure",
        "darepro.cli.make_figure",
        "draw Fig. 1, 2, 4 or 5, or the figure of Table I (PNG and PDF)",
    ),
    ("report", "darepro.cli.report", "write the Markdown report of a results directory"),
    ("check", "darepro.cli.check", "check a run against the paper's claims (exit 1 if one fails)"),
    (
        "init-experiment",
        "darepro.cli.init_experiment",
        "start a lab's own experiment folder (config, maps, planners, results) that runs "
        "darepro's workflow",
    ),
    (
        "user-report",
        "darepro.cli.user_report",
        "tables, curves and report of a user experiment (workflow/rules/user.smk)",
    ),
    (
        "ablation",
        "darepro.cli.ablation",
        "tabulate the protocol ablation (paper vs public-code protocol, switch by switch)",
    ),
    (
        "conformance",
        "darepro.cli.conformance",
        "run reference traces of the authors' public code and report where darepro departs",
    ),
    (
        "study-maps",
        "darepro.cli.study_maps",
        "make or import the maps of one chunk of a study family (workflow/rules/study.smk)",
    ),
    (
        "study-episodes",
        "darepro.cli.study_episodes",
        "run one planner from every start of several maps, in one process "
        "(workflow/rules/study.smk)",
    ),
    (
        "study-report",
        "darepro.cli.study_report",
        "tables, figures and STUDY.md of the map study (workflow/rules/study.smk)",
    ),
    (
        "check-planner",
        "darepro.cli.check_planner",
        "run the planner contract checks (reachable frontier goals, valid paths, "
        "determinism) on a planner",
    ),
]
"""Every subcommand: ``(name, module, help)``, in the order ``darepro --help`` lists them.

To add a subcommand, write ``darepro/cli/NAME.py`` with ``register(sub)`` (which calls
``sub.add_parser(name, help=help, ...)`` with the same name and help as here) and
``run(args)``, and add one entry here; ``tests/test_cli_lazy.py`` checks that every entry
matches its module.
"""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, as every other darepro error is.

    argparse prints the whole usage (a dozen lines for ``episode``) before its message;
    here the message names the command and where its options are listed.
    """

    def error(self, message: str) -> NoReturn:
        """Print ``darepro: error: COMMAND: MESSAGE (...--help ...)`` and exit with 2."""
        command = self.prog.removeprefix("darepro").strip()
        where, listed = (f"{command}: ", "options") if command else ("", "commands")
        self.exit(2, f"darepro: error: {where}{message} ({self.prog} --help lists the {listed})\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the argument parser.

    Parameters
    ----------
    command : str or None
        The subcommand to be run: only its module is imported and registered in full; the
        others get a placeholder (name and help) that is enough for ``darepro --help``.
        None registers every subcommand in full (imports every module).

    """
    parser = Parser(
        prog="darepro",
        description=(
            "Reproduce 'Information Gain Is Not All You Need' (Ericson, Pedro, Jensfelt, 2025)."
        ),
    )
    parser.add_argument("--version", action="version", version=f"darepro {__version__}")
    parser.add_argument(
        "--traceback",
        action="store_true",
        help="on an error, print the whole Python traceback of its cause first (as "
        "DAREPRO_TRACEBACK=1 does), for example of a plugin planner's exception",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module, help_text in COMMANDS:
        if command is None or name == command:
            importlib.import_module(module).register(sub)
        else:
            sub.add_parser(name, help=help_text)
    return parser


def command_of(argv: Sequence[str]) -> str | None:
    """Return the subcommand named in ``argv``, or None (top-level options take no value).

    >>> command_of(["--version"]) is None
    True
    >>> command_of(["map-info", "maps/maze.csv"])
    'map-info'
    """
    for arg in argv:
        if not arg.startswith("-"):
            return arg if any(arg == name for name, _, _ in COMMANDS) else None
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    command = command_of(argv)
    if "--traceback" not in argv[: argv.index(command) if command in argv else len(argv)]:
        return _main(argv, command)
    before = os.environ.get("DAREPRO_TRACEBACK")
    os.environ["DAREPRO_TRACEBACK"] = "1"  # read by the plugin guard's messages too
    try:
        return _main(argv, command)
    finally:
        if before is None:
            del os.environ["DAREPRO_TRACEBACK"]
        else:
            os.environ["DAREPRO_TRACEBACK"] = before


def _main(argv: list[str], command: str | None) -> int:
    from darepro.address_space import limit_reservations

    if limit_reservations():  # a cluster job's limit (ulimit -v, -d): darepro.address_space
        short = too_little_memory()
        if short is not None and command is not None and not {"-h", "--help"} & set(argv):
            print(f"darepro: error: {short}", file=sys.stderr)
            return 2
    from darepro.cli.map_options import forget_notes

    forget_notes()  # each command says a map's notes once (several may run in one process)
    from darepro.cli.exit_guard import HardExit, refusing_hard_exit

    try:
        with refusing_hard_exit():
            parser = build_parser(command or "")  # imports the command's module
            args = parser.parse_args(argv)
            status: int = args.func(args)
    except HardExit as exc:  # outside a planner (the guard names the planner inside one)
        print(f"darepro: error: {exc}", file=sys.stderr)
        return 2
    except DareproError as exc:
        if exc.__cause__ is not None and traceback_wanted():
            traceback.print_exception(exc.__cause__, file=sys.stderr)
        for line in exc.lines():
            print(f"darepro: error: {line}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("darepro: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`darepro map-info FILE | head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no error at exit
        return 141  # 128 + SIGPIPE, as a shell tool killed by it
    except (MemoryError, OSError, ImportError, SystemError, RuntimeError) as exc:
        oom = memory_failure(exc)
        if oom is None:
            raise
        print(f"darepro: error: {oom}", file=sys.stderr, flush=True)
        return 2
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
