"""``darepro init-experiment``: a lab's own folder for its configs, maps, planners, results.

The folder gets a ``Snakefile`` of three statements that includes darepro's workflow, a
``config.yaml`` with a ``user_experiment`` section (docs, "Your own experiment") and, unless
maps are named, a copy of darepro's maze and an example planner file, so that
``snakemake --cores 2`` in the folder runs at once. Every path in the config is relative
to the folder, and the results land in it (``results/user/NAME/``), as do Snakemake's
``.snakemake/`` and logs: nothing of the lab is written into darepro's repository.
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

from darepro.errors import ConfigError, short_repr

SNAKEFILE = '''\
"""{name}: darepro's workflow on this folder's config, maps and planners.

    snakemake --cores 2        # here: results/user/{name}/ (table.md, REPORT.md, curves)

Made by darepro init-experiment; the workflow is darepro's, at the path included below.
"""

LAB_CONFIG = "config.yaml"  # merged over darepro's defaults (workflow/config.yaml)


include: {snakefile!r}


rule lab:
    default_target: True
    input:
        rules.user_all.input,
'''

CONFIG = """\
# {name}: a darepro experiment (docs: "Your own experiment"). Run `snakemake --cores 2`
# in this folder. Paths are relative to it: maps, planner files, results/user/{name}/.
user_experiment:
  name: {name}
  maps:                 # label -> any map darepro reads (.csv, map_server .yaml, .pgm/.png)
{maps}
  planners:             # label -> a planner name, or path/to/file.py:NAME
{planners}
  baseline: {baseline}
  starts: {starts}      # start locations 0 .. {last} of every map (the paper's tables use 10)
  seed: 0
  settings: {{max_steps: 200000}}  # any episode setting by dotted key (as darepro episode --set)
stats: {{bootstrap_samples: 1000, bootstrap_seed: 0}}
"""

PLANNER = '''\
"""An example planner of this folder: the reachable frontier nearest in a straight line.

Named in config.yaml as planners/straight.py:straight (the name it registers); edit it, or
add files beside it (docs: Planners, "Add a planner").
"""

import numpy as np

from darepro.sim.planners import register_planner


@register_planner("straight", label="Straight-line NF", colour="#dd8452", uses_predictions=False)
def straight_line_frontier(ctx):
    """The reachable frontier cell nearest in a straight line; the shorter path breaks ties."""
    res = ctx.search_from_robot()
    if len(res.targets_found) == 0:
        return None
    rows, cols = np.divmod(res.targets_found, ctx.frame.shape[1])
    d2 = (rows - ctx.robot[0]) ** 2 + (cols - ctx.robot[1]) ** 2
    goal = int(res.targets_found[np.argmin(d2)])
    return ctx.decision_to(res, goal, score=-float(np.sqrt(d2.min())) * ctx.frame.cell_size)
'''

_LABEL = re.compile(r"[a-z][a-z0-9_]*")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``init-experiment`` subcommand."""
    p = sub.add_parser(
        "init-experiment",
        help="start a lab's own experiment folder (config, maps, planners, results) that "
        "runs darepro's workflow",
        description="Write DIR/Snakefile (it includes darepro's workflow) and "
        "DIR/config.yaml (a user_experiment section), so that 'snakemake --cores 2' in DIR "
        "runs the paper's comparison on the lab's maps and planners and writes the results "
        "into DIR. Without --map, darepro's maze and an example planner file are copied in.",
    )
    p.add_argument("dir", metavar="DIR", type=Path, help="the folder (new, or without these files)")
    p.add_argument("--name", help="experiment name (default: from DIR)")
    p.add_argument(
        "--map",
        action="append",
        default=[],
        type=Path,
        metavar="FILE",
        help="a map to compare on (any format; repeatable), named in the config by its path "
        "relative to DIR",
    )
    p.add_argument(
        "--planner",
        action="append",
        default=[],
        metavar="NAME",
        help="a planner (name, module:function, or path/to/file.py:NAME: a path from here, "
        "or from DIR; repeatable), named in the config relative to DIR; default: nf, da "
        "and, without --map, an example planner file",
    )
    p.add_argument("--starts", type=int, default=3, help="start locations per map (1 to 10)")
    p.add_argument(
        "--workflow",
        type=Path,
        metavar="SNAKEFILE",
        help="darepro's Snakefile (default: the one beside the installed package)",
    )
    p.set_defaults(func=run)


def darepro_snakefile(given: Path | None = None) -> Path:
    """Return darepro's Snakefile: ``given``, else the repository's the package runs from."""
    import darepro

    path = given if given is not None else Path(darepro.__file__).resolve().parents[2] / "Snakefile"
    if not path.is_file() or not (path.parent / "workflow" / "rules" / "user.smk").is_file():
        raise ConfigError(
            f"--workflow: {str(path)!r} is not darepro's Snakefile (with workflow/rules/ beside "
            "it); expected the Snakefile of a darepro repository (pip install -e it, or pass "
            "--workflow PATH/TO/darepro/Snakefile)"
        )
    return path.resolve()


def _label(text: str, where: str) -> str:
    label = re.sub(r"[^a-z0-9_]+", "_", text.lower()).strip("_")
    if label and label[0].isdigit():
        label = f"m{label}"
    if not _LABEL.fullmatch(label):
        raise ConfigError(f"{where}: {short_repr(text)} gives no name; expected letters in it")
    return label


def run(args: argparse.Namespace) -> int:
    """Write the folder's files; refuse to overwrite any."""
    from darepro.output_paths import Output, check_outputs
    from darepro.outputs import write_files
    from darepro.sim.planners import get_planner
    from darepro.world.maps import MAP_SUFFIXES

    if not 1 <= args.starts <= 10:
        raise ConfigError(f"--starts: {args.starts}; expected 1 to 10")
    snakefile = darepro_snakefile(args.workflow)
    folder: Path = args.dir
    check_outputs([Output("DIR", folder, "dir")])  # before the folder is looked at
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"{folder}: not a folder")
    name = _label(args.name or folder.resolve().name, "--name" if args.name else str(folder))
    for existing in ("Snakefile", "config.yaml"):
        if (folder / existing).exists():
            raise ConfigError(
                f"{folder / existing} exists; expected a folder without a Snakefile or "
                "config.yaml (nothing is overwritten)"
            )
    copies: dict[Path, Path] = {}
    maps: dict[str, str] = {}
    for m in args.map:
        if not m.is_file():
            what = "a folder" if m.is_dir() else "no such file"
            raise ConfigError(
                f"--map: {str(m)!r}: {what} (relative to {Path.cwd()}); expected a map file"
            )
        if m.suffix.lower() not in MAP_SUFFIXES:
            raise ConfigError(f"--map: {str(m)!r}; expected a map file ({', '.join(MAP_SUFFIXES)})")
        label = _label(m.stem, f"--map {m}")
        if label in maps:
            raise ConfigError(f"--map: two maps would both be labelled {label!r}; rename one")
        maps[label] = Path(os.path.relpath(m.resolve(), folder.resolve())).as_posix()
    planners = list(args.planner) or ["nf", "da"]
    if not args.map:
        maze = snakefile.parent / "maps" / "maze.csv"
        copies[maze] = folder / "maps" / "maze.csv"
        copies[maze.with_name("maze.starts.csv")] = folder / "maps" / "maze.starts.csv"
        maps["maze"] = "maps/maze.csv"
        if not args.planner:
            planners.append("planners/straight.py:straight")
    for i, p in enumerate(args.planner):  # named from the folder, as the workflow reads them
        file, _, fn = p.rpartition(":")
        if file.endswith(".py"):
            if Path(file).is_file():  # as every command reads a path: from here
                rel = Path(os.path.relpath(Path(file).resolve(), folder.resolve())).as_posix()
                planners[i] = f"{rel}:{fn}"
            elif not (folder / file).is_file():  # or already in the folder
                raise ConfigError(
                    f"--planner: {p!r}: no file {file} (relative to {Path.cwd()}) nor "
                    f"{folder / file}; expected path/to/file.py:NAME"
                )
        else:
            get_planner(p)  # an unknown name stops here, with the valid ones
    labels: dict[str, str] = {}
    for p in planners:
        label = _label(p.rsplit(":", 1)[-1], f"--planner {p}")
        if label in labels:
            raise ConfigError(f"--planner: two planners would both be labelled {label!r}")
        labels[label] = p
    text = CONFIG.format(
        name=name,
        maps="\n".join(f"    {k}: {{path: {_yaml(v)}}}" for k, v in maps.items()),
        planners="\n".join(f"    {k}: {{name: {_yaml(v)}}}" for k, v in labels.items()),
        baseline=next(iter(labels)),
        starts=args.starts,
        last=args.starts - 1,
    )
    files = [(dst, src.read_bytes()) for src, dst in copies.items()]
    if not args.map and not args.planner:
        files.append((folder / "planners" / "straight.py", PLANNER.encode("utf-8")))
    files.append((folder / "config.yaml", text.encode("utf-8")))
    snake = SNAKEFILE.format(name=name, snakefile=str(snakefile))
    files.append((folder / "Snakefile", snake.encode("utf-8")))
    check_outputs([Output("DIR", path) for path, _ in files], args.map)
    write_files(files)  # every file of the folder, or none
    written = [path for path, _ in files]
    for path in written:
        print(f"wrote {path}")
    print(f"next: cd {folder} && snakemake --cores 2   (results in {folder}/results/user/{name}/)")
    return 0


def _yaml(text: str) -> str:
    """Quote a string for a YAML flow mapping where it needs it."""
    import json

    return text if re.fullmatch(r"[\w./:@+-]+", text) and ": " not in text else json.dumps(text)
