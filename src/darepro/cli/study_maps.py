"""``darepro study-maps``: make (or import) the maps of one chunk of a study family.

For each map, writes ``OUT/NAME.csv`` (the segment map), ``OUT/NAME.starts.csv`` (its start
locations) and ``OUT/NAME.info.json`` (the figures of ``darepro map-info --json``, with the
family, the map's name and its seed or source file). A generated map is exactly what
``darepro make-map GENERATOR --seed S`` writes; a folder's segment CSV is copied, an image
imported as ``darepro import-map`` does, and start locations are copied from
``NAME.starts.csv`` beside the source or sampled (farthest point, seed 0). Used by the
study's rules (workflow/rules/study.smk; darepro.study).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from darepro.cli.map_options import add_map_options
from darepro.errors import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``study-maps`` subcommand."""
    p = sub.add_parser(
        "study-maps",
        help="make or import the maps of one chunk of a study family (workflow/rules/study.smk)",
        description=(
            "Write NAME.csv, NAME.starts.csv and NAME.info.json (darepro map-info's figures) "
            "for each map: generated from seeds (--generator, --seeds) or read from files "
            "(--files)."
        ),
    )
    p.add_argument("--family", required=True, help="the family's name (stored in the info)")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--generator", help="generate the maps with this environment generator")
    src.add_argument(
        "--files", nargs="+", type=Path, metavar="FILE", help="map files of a folder family"
    )
    p.add_argument(
        "--seeds",
        metavar="S[,S...]",
        help="generator seeds, one map each (with --generator)",
    )
    p.add_argument(
        "--starts",
        type=int,
        default=1,
        help="start locations the study uses per map; a map with fewer is an error",
    )
    p.add_argument("--out-dir", required=True, type=Path, help="directory receiving the maps")
    add_map_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check every output, then make each map and write its info."""
    from darepro.output_paths import Output, check_outputs
    from darepro.study import generated_name, map_name
    from darepro.world.starts import starts_path_for

    jobs: list[tuple[Path, dict[str, Any], Path | None]] = []
    if args.generator is not None:
        if not args.seeds:
            raise ConfigError("--seeds: required with --generator; expected S[,S...]")
        try:
            seeds = [int(s) for s in args.seeds.split(",")]
        except ValueError:
            raise ConfigError(
                f"--seeds: {args.seeds!r}; expected comma-separated integers"
            ) from None
        for seed in seeds:
            out = args.out_dir / f"{generated_name(args.family, seed)}.csv"
            jobs.append((out, {"seed": seed, "generator": args.generator}, None))
    else:
        if args.seeds:
            raise ConfigError("--seeds: only used with --generator")
        for f in args.files:
            jobs.append((args.out_dir / f"{map_name(f.stem)}.csv", {"source": str(f)}, f))
    outputs = []
    for out, _, _ in jobs:
        outputs += [Output("--out-dir", out), Output("--out-dir", starts_path_for(out))]
        outputs.append(Output("--out-dir", out.with_suffix(".info.json")))
    check_outputs(outputs, [f for _, _, f in jobs if f is not None])
    for out, origin, source in jobs:
        if source is None:
            _generate(args.generator, origin["seed"], out)
        else:
            _import(source, out, args)
        _write_info(out, args, origin)
    return 0


def _generate(generator: str, seed: int, out: Path) -> None:
    from darepro.cli import make_map

    make_map.run(argparse.Namespace(environment=generator, seed=seed, out=out))


def _import(source: Path, out: Path, args: argparse.Namespace) -> None:
    """Copy a segment CSV (and its starts), or import an image; sample starts where none."""
    from darepro.cli import import_map
    from darepro.outputs import write_files
    from darepro.world import load_world
    from darepro.world.mapserver import is_raster_path
    from darepro.world.starts import farthest_point_starts, starts_path_for, starts_text

    if not source.is_file():
        raise ConfigError(f"{source}: no such map file")
    starts_in = starts_path_for(source)
    if is_raster_path(source):
        ns = argparse.Namespace(**vars(args))
        ns.map, ns.out, ns.new_starts = source, out, not starts_in.exists()
        import_map.run(ns)
        return
    if source.suffix.lower() != ".csv":
        raise ConfigError(f"{source}: expected a segment .csv, a .yaml, .yml, .pgm or .png map")
    out.parent.mkdir(parents=True, exist_ok=True)
    if starts_in.exists():  # the map and its starts together, or neither
        write_files([(out, source.read_bytes()), (starts_path_for(out), starts_in.read_bytes())])
    else:
        world = load_world(source)
        starts = starts_text(world, farthest_point_starts(world)).encode("utf-8")
        write_files([(out, source.read_bytes()), (starts_path_for(out), starts)])
        print(f"{source}: no start locations beside it; sampled -> {starts_path_for(out)}")


def _write_info(out: Path, args: argparse.Namespace, origin: dict[str, Any]) -> None:
    """Write ``NAME.info.json``: map-info's figures, checked to have enough starts."""
    from darepro.outputs import write_text_atomic
    from darepro.world import load_world
    from darepro.world.mapinfo import map_info
    from darepro.world.starts import start_cells

    world = load_world(out)  # as darepro map-info reads it
    starts = start_cells(world, out)  # read and checked: every start a free interior cell
    if len(starts) < args.starts:
        raise ConfigError(
            f"{out}: {len(starts)} start locations; the study uses {args.starts} per map "
            "(add more to its starts file, or lower study.starts)"
        )
    info = map_info(world, starts).to_mapping()
    info.update(name=out.stem, path=str(out), family=args.family, **origin)
    write_text_atomic(out.with_suffix(".info.json"), json.dumps(info, indent=1) + "\n")
    print(
        f"{out.stem}: {info['interior_area_m2']:.1f} m², {info['loops']} loops, "
        f"{info['dead_ends']} dead ends -> {out.with_suffix('.info.json')}"
    )
