"""``darepro episode``: run one exploration episode and write ``result.json``."""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from darepro.cli.map_options import add_map_options, raster_options, say_notes
from darepro.config import EpisodeConfig, apply_sets, load_episode_config, parse_pairs
from darepro.errors import ConfigError
from darepro.output_paths import Output, check_outputs
from darepro.outputs import Staged, claim, commit_together
from darepro.results import result_document, result_json
from darepro.sim.episode import EXPLORED_THRESHOLD, EpisodeResult, StepRecord
from darepro.sim.planners import get_planner
from darepro.sim.setup import Setup
from darepro.world.mapfile import parse_number
from darepro.world.truth import World

if TYPE_CHECKING:  # Rerun and pyarrow are imported only for --record (see run_job)
    from darepro.recording import RecordingConfig

RECORD_DEFAULTS = {"grid_every": 16, "ray_stride": 8, "prediction_every": 8}
"""Defaults of ``--record-grid-every``, ``--record-ray-stride`` and
``--record-prediction-every``: those of :class:`darepro.recording.RecordingConfig`, repeated
here so that an episode without ``--record`` never imports Rerun or pyarrow (about 1.5 GB
of address space; a test keeps the two equal)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``episode`` subcommand."""
    p = sub.add_parser(
        "episode",
        help="run one exploration episode",
        description="Run one episode of a planner on a map; write OUT/result.json.",
        epilog=rules_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--map",
        required=True,
        type=Path,
        help="map: wall-segment CSV (x0,y0,x1,y1 per line), map_server .yaml, or .pgm/.png",
    )
    p.add_argument(
        "--planner",
        help="planner name (see 'darepro planners'), package.module:function, or "
        "path/to/file.py:NAME (a function of the file or a name it registers); default: the "
        "config's, else nf",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--start",
        type=_parse_starts,
        default=None,
        metavar="K[,K...]",
        help="index of the start location (from NAME.starts.csv beside the map, else "
        "farthest-point sampled); default 0. Several, comma-separated, run one after "
        "another in this process; then --out (and --map, --prediction-map, --record, --tag "
        "values where they differ per start) contain {start}",
    )
    where.add_argument(
        "--start-at",
        metavar="X,Y",
        help="start in the cell containing this point, metres (map coordinates); "
        "write --start-at=X,Y when X is negative",
    )
    p.add_argument(
        "--seed", type=int, default=None, help="episode seed (first lidar ray angle); default 0"
    )
    p.add_argument(
        "--prediction-map",
        type=Path,
        help="map the oracle predictions are drawn from (default: the true map itself)",
    )
    p.add_argument(
        "--config", type=Path, help="episode config YAML (docs: The simulator, Configuration)"
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="sets",
        help="set one config value by its dotted key, e.g. planner.params.lambda_m=2 or "
        "prediction.c_p_cells=inf (applied last; repeatable)",
    )
    p.add_argument(
        "--tag",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="tags",
        help="a label stored in result.json under 'tags' (repeatable)",
    )
    p.add_argument("--max-steps", type=int, default=None, help="step budget")
    p.add_argument("--out", required=True, help="output directory for result.json")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    rec = p.add_argument_group("recording (docs: Recordings)")
    rec.add_argument(
        "--record",
        type=Path,
        metavar="FILE.rrd",
        help="also write a Rerun recording of the episode (view it with 'darepro view')",
    )
    rec.add_argument(
        "--record-grid-every",
        type=int,
        metavar="K",
        help="log the occupancy grid at every K-th step that changed the map "
        f"(default {RECORD_DEFAULTS['grid_every']}); larger K, smaller file",
    )
    rec.add_argument(
        "--record-ray-stride",
        type=int,
        metavar="K",
        help=f"log every K-th lidar beam (default {RECORD_DEFAULTS['ray_stride']})",
    )
    rec.add_argument(
        "--record-prediction-every",
        type=int,
        metavar="K",
        help="log the predicted cells of every K-th plan "
        f"(default {RECORD_DEFAULTS['prediction_every']})",
    )
    add_map_options(p)
    p.set_defaults(func=run)


def rules_epilog() -> str:
    """Return the protocol's rules and their keys, for ``--help`` (from the rules' registry)."""
    from darepro.sim.rules import RULES

    lines = [
        "the protocol's rules (paper protocol by default; --config protocols/public_code.yaml "
        "for the authors' public code; docs: Configuration reference):"
    ]
    lines += [f"  {r.name:<13} {r.title}: {', '.join(r.keys)}" for r in RULES]
    return "\n".join(lines)


def recording_settings(args: argparse.Namespace) -> RecordingConfig | None:
    """Return the validated recording settings of ``--record*``, or None without ``--record``."""
    extra = {
        "grid_every": args.record_grid_every,
        "ray_stride": args.record_ray_stride,
        "prediction_every": args.record_prediction_every,
    }
    if args.record is None:
        given = [f"--record-{k.replace('_', '-')}" for k, v in extra.items() if v is not None]
        if given:
            raise ConfigError(f"{', '.join(given)}: only used with --record FILE.rrd")
        return None
    from darepro.address_space import check_record_start

    check_record_start()  # before Rerun loads, which would abort under too tight a limit
    from darepro.recording import recording_config

    for key, value in extra.items():
        try:
            recording_config({key: value})
        except ConfigError as exc:
            flag = f"--record-{key.replace('_', '-')}"
            raise ConfigError(str(exc).replace(f"recording.{key}", flag)) from None
    return recording_config(extra)


def _parse_starts(text: str) -> tuple[int, ...]:
    """Parse ``--start K[,K...]``: distinct non-negative integers."""
    try:
        starts = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a start index or a comma-separated list of them (0 or 0,1,2), got {text!r}"
        ) from None
    if any(k < 0 for k in starts) or len(set(starts)) != len(starts):
        raise argparse.ArgumentTypeError(
            f"expected distinct non-negative start indices, got {text!r}"
        )
    return starts


START = "{start}"


def for_start(template: str, k: int | None) -> str:
    """Put start index ``k`` into ``template`` wherever it says ``{start}``.

    >>> for_start("out/s{start}/recording.rrd", 3)
    'out/s3/recording.rrd'
    """
    return template if k is None else template.replace(START, str(k))


def _parse_xy(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        xs, ys = parse_number(parts[0]), parse_number(parts[1])
        if xs is None or ys is None:
            raise ValueError
        x, y = xs, ys
    except ValueError:
        raise ConfigError(
            f"--start-at: expected X,Y in metres (for example 3.5,2.0), got {text!r}"
        ) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConfigError(f"--start-at: expected finite X,Y in metres, got {text!r}")
    return x, y


class Progress:
    """Progress bar over the interior area known (an observer of the episode).

    Redrawn at most twice a second on a terminal and every 30 s into a log file. With
    ``compiling`` (the time the compile notice was printed, :mod:`darepro.cli.compile_notice`)
    the bar starts after the first step, in which numba compiles the kernels, and a line
    says how long that took: the bar's time and rate are the episode's own.
    """

    def __init__(self, world: World, disable: bool, compiling: float | None = None) -> None:
        self.total = round(world.interior_area_m2)
        self.disable = disable
        self.compiling = compiling
        self._bar: tqdm[Any] | None = None if compiling is not None else self._open()

    def _open(self) -> tqdm[Any]:
        return tqdm(
            total=self.total,
            unit="m²",
            desc="exploring",
            disable=self.disable,
            mininterval=0.5 if sys.stderr.isatty() else 30.0,
            dynamic_ncols=True,
        )

    @property
    def bar(self) -> tqdm[Any]:
        """The bar (opened at the first step when the kernels are compiling)."""
        if self._bar is None:
            if self.compiling is not None:
                took = time.perf_counter() - self.compiling
                print(f"darepro: compiled in {took:.1f} s", file=sys.stderr, flush=True)
            self._bar = self._open()
        return self._bar

    def __call__(self, rec: StepRecord) -> None:
        """Advance the bar to the coverage of ``rec``."""
        total = self.bar.total or 0
        done = min(round(rec.coverage_m2), total)
        if rec.decision is not None or rec.termination:
            self.bar.set_postfix_str(f"step={rec.step} d={rec.distance_m:.0f}m", refresh=False)
        self.bar.update(done - self.bar.n)
        if rec.termination:
            self.bar.close()


def summary(res: EpisodeResult, config: EpisodeConfig) -> str:
    """Say what matters of an episode in one line: d_T, how much is explored, how it ended.

    The explored fraction is of the whole interior (``known_whole_interior_fraction``);
    fallbacks are plans that went to the nearest frontier outside the local window.

    >>> import numpy as np
    >>> res = EpisodeResult(1014.4, 3583, 2031, "no_reachable_frontier", np.zeros((1, 2), int),
    ...     np.zeros(1), np.zeros(1), np.zeros(1, int), {}, 1.0, 9,
    ...     known_whole_interior_fraction=1.0)
    >>> summary(res, EpisodeConfig())
    'd_T = 1014.4 m, explored 100.00% of the interior, 3583 steps, 2031 plans, 9 fallbacks; done: no reachable frontier is left'
    """  # noqa: E501
    if res.termination == "budget_exhausted":
        ending = f"stopped: the step budget ran out (max_steps {config.max_steps})"
    elif res.explored:
        ending = "done: no reachable frontier is left"
    else:
        ending = "ended: no reachable frontier is left, but the map is not explored"
    return (
        f"d_T = {res.d_T_m:.1f} m, explored {res.known_whole_interior_fraction:.2%} of the "
        f"interior, {res.steps} steps, {res.plans} plans, {res.fallbacks} fallbacks; {ending}"
    )


@dataclass(frozen=True)
class EpisodeJob:
    """One episode of a ``darepro episode`` call, with its paths filled in for its start."""

    start: tuple[int, int]
    index: int | None
    map_path: Path
    world: World
    prediction_map: Path | None
    prediction_world: World | None
    out: Path
    record: Path | None
    tags: dict[str, str]


def output_paths(args: argparse.Namespace) -> list[tuple[int | None, Path, Path | None]]:
    """Return ``(start, out, record)`` of every episode asked for, all checked before any work.

    With several ``--start`` values the paths are templates: ``--out`` (and ``--record``)
    must contain ``{start}`` so that no two episodes write the same file. Every output is
    checked at once (:func:`darepro.output_paths.check_outputs`): a folder or file in the way, a
    folder that cannot be written, a name too long, ``--out`` and ``--record`` on one path,
    an output that is an input.
    """
    starts: tuple[int | None, ...] = (None,) if args.start_at is not None else args.start or (0,)
    if len(starts) > 1:
        for flag, value in (("--out", args.out), ("--record", args.record)):
            if value is not None and START not in str(value):
                raise ConfigError(
                    f"{flag}: {str(value)!r} must contain {START} when several starts are "
                    f"given (--start {','.join(map(str, starts))}), so that each episode "
                    "writes its own files"
                )
    paths = []
    outputs = []
    for k in starts:
        out_text = for_start(str(args.out), k)
        out = Path(out_text)
        record = None
        if args.record is not None:
            from darepro.recording import check_record_path

            record = check_record_path(for_start(str(args.record), k))
        paths.append((k, out, record))
        outputs.append(Output("--out", out_text, "dir", holds=("result.json",)))
        if record is not None:
            outputs.append(Output("--record", record))
    inputs = [for_start(str(p), k) for k in starts for p in (args.map, args.prediction_map) if p]
    check_outputs(outputs, inputs + ([str(args.config)] if args.config else []))
    return paths


def plan_jobs(
    args: argparse.Namespace,
    setup: Setup,
    paths: list[tuple[int | None, Path, Path | None]] | None = None,
) -> list[EpisodeJob]:
    """Return the episodes that ``args`` asks for, every input read and checked up front.

    Worlds and start cells come from ``setup`` (:mod:`darepro.sim.setup`), as for every
    other way to run an episode.

    ``paths`` are :func:`output_paths` (computed here when None); ``{start}`` in
    ``--map``, ``--prediction-map`` and ``--tag`` values is replaced too. Nothing runs, and
    nothing is written, until every start is valid and every map has been read.
    """
    tags = parse_pairs(args.tags, "--tag")
    worlds: dict[tuple[str, str | None], World] = {}

    def world_of(path: Path, like: World | None = None, like_path: str | None = None) -> World:
        key = (str(path), like_path)
        if key not in worlds:
            worlds[key] = setup.world(path, like=like, raster=raster_options(args))
            say_notes(worlds[key].walls.notes)
        return worlds[key]

    jobs = []
    for k, out, record in paths if paths is not None else output_paths(args):
        map_path = Path(for_start(str(args.map), k))
        world = world_of(map_path)
        if args.start_at is not None:
            cell, index = setup.start(world, map_path, _parse_xy(args.start_at), "--start-at")
        else:
            cell, index = setup.start(world, map_path, 0 if k is None else k, "--start")
        pred_path = pred_world = None
        if args.prediction_map is not None:
            pred_path = Path(for_start(str(args.prediction_map), k))
            pred_world = world_of(pred_path, world, str(map_path))
        jobs.append(
            EpisodeJob(
                start=cell,
                index=index,
                map_path=map_path,
                world=world,
                prediction_map=pred_path,
                prediction_world=pred_world,
                out=out,
                record=record,
                tags={key: for_start(value, k) for key, value in tags.items()},
            )
        )
    return jobs


@dataclass(frozen=True)
class Claims:
    """An episode's outputs, staged when the command starts (:func:`darepro.outputs.claim`)."""

    result: Staged
    record: Staged | None


def claim_outputs(paths: list[tuple[int | None, Path, Path | None]]) -> list[Claims]:
    """Stage every episode's ``result.json`` and recording; refuse if a live run writes one.

    A temporary file left by a killed run of the same output is removed (and said so);
    one whose owner still runs makes this run stop at once, with one line naming it.
    """
    claims: list[Claims] = []
    try:
        for _, out, record in paths:
            result, removed = claim(out / "result.json", "--out")
            claims.append(Claims(result, None))
            if record is not None:
                rec, more = claim(record, "--record", ".part")
                claims[-1] = Claims(result, rec)
                removed += more
            for f in removed:
                print(f"darepro: removed {f}, left by a killed run", file=sys.stderr)
    except BaseException:
        release(claims)
        raise
    return claims


def release(claims: list[Claims]) -> None:
    """Remove the staged files of claims not committed (an error, an interrupt)."""
    for c in reversed(claims):  # the last made first: a directory made for several goes last
        if c.record is not None:
            c.record.discard()
        c.result.discard()


def run(args: argparse.Namespace) -> int:
    """Run the episode, or the episodes of several starts (and record them with ``--record``)."""
    if args.planner is not None:
        get_planner(args.planner)  # an unknown name fails here, listing the valid ones
    record = recording_settings(args)
    paths = output_paths(args)
    config = load_episode_config(
        args.config,
        seed=args.seed,
        max_steps=args.max_steps,
        planner={"name": args.planner} if args.planner is not None else None,
    )
    if args.sets:
        config = apply_sets(config, args.sets)
    setup = Setup(config, str(args.config or "config"))
    claims = claim_outputs(paths)
    try:
        jobs = plan_jobs(args, setup, paths)
        from darepro.cli.compile_notice import first_compile, say_if_compiling

        if args.record is not None:  # the maps and Rerun are loaded: what remains is the run
            from darepro.address_space import check_record_room

            cells = max(job.world.frame.shape[0] * job.world.frame.shape[1] for job in jobs)
            interior = max(int(job.world.interior.sum()) for job in jobs)
            check_record_room(cells, interior, len(jobs), first_compile())
        compiling = time.perf_counter() if say_if_compiling() else None
        for job, staged in zip(jobs, claims, strict=True):
            run_job(job, setup, record, args.quiet, args.start_at, compiling, staged)
            compiling = None  # the first episode compiled every kernel
    finally:
        release(claims)
    return 0


def run_job(
    job: EpisodeJob,
    setup: Setup,
    record: RecordingConfig | None,
    quiet: bool,
    start_at: str | None = None,
    compiling: float | None = None,
    claims: Claims | None = None,
) -> None:
    """Run one planned episode, write its ``result.json`` (and recording) and report it.

    ``claims`` are the episode's staged outputs (:func:`claim_outputs`; staged here when
    None); ``result.json`` and the recording are renamed into place together at the end.
    """
    if claims is None:
        claims = claim_outputs([(job.index, job.out, job.record)])[0]
    config = setup.config
    episode = setup.episode(job.world, job.start, job.prediction_world)
    progress = Progress(job.world, disable=quiet, compiling=compiling)
    pred = str(job.prediction_map) if job.prediction_map is not None else None
    if job.record is not None:
        from darepro.recording import record_episode

        record_episode(
            job.record, episode, record, [progress], job.index, pred, staged=claims.record
        )
    else:
        for rec in episode.run():
            progress(rec)
    assert episode.result is not None
    res = episode.result
    claims.result.write_bytes(
        result_json(
            result_document(
                res, job.world, job.start, config, job.index, prediction_map=pred, tags=job.tags
            )
        )
    )
    commit_together([claims.record, claims.result])
    where = f"start {job.index}" if job.index is not None else f"{start_at}"
    line = f"{config.planner.name} on {job.map_path} from {where}: {summary(res, config)}"
    print(line, flush=True)
    if not res.explored:
        hint = (
            "raise --max-steps to let it finish"
            if res.termination == "budget_exhausted"
            else "see 'darepro map-info' for unreachable pockets and narrow passages"
        )
        print(
            f"darepro: warning: the episode ended knowing {res.known_interior_fraction:.1%} of "
            f"the start's interior component and {res.known_whole_interior_fraction:.1%} of "
            f"the whole interior of {job.map_path}, below {EXPLORED_THRESHOLD:.0%}: it did not "
            f"explore the map ({hint})",
            file=sys.stderr,
            flush=True,
        )
    # the last lines name what was written and how to open it
    print(f"wrote {job.out / 'result.json'}", flush=True)
    if job.record is not None:
        from shlex import quote

        view = f"darepro view {quote(str(job.record))}"
        print(f"recording: {job.record} (open it with: {view})", flush=True)
